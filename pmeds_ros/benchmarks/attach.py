"""`pmeds-ros bench attach`: how soon a run attached to a warm graph starts stepping
(`pmeds-ros serve` keeps the nodes up; `pmeds-ros run --attach` hands them a case).

Measured as an upper bound: the wall time of a whole `pmeds-ros run --attach` command of a
short run (ATTACH_DURATION s simulated, the default single unit) less its stepping (the
bag's last run status), so it holds the client's start, the case's configuration and also
the run's end (the recorder closing the bag, the summary). Each of --runs commands on one
server, after its first; the goal reads the slowest (PASS at most ATTACH_START; above it the
bound decides nothing: n/a, the bound in the note). Until `pmeds-ros run` has an
`--attach` option the figure is not measured and the goal reads n/a.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, goal_lines
from pmeds_ros.commands import run
from pmeds_ros.config import DEFAULT_SCENARIO, load_scenario
from pmeds_ros.interface.exit_codes import ExitCode

ATTACH_START = 1.0  # s from the command to the dynamics' first step, at most
ATTACH_DURATION = 0.2  # s simulated per measured run
SERVE_TIMEOUT = 120.0  # s the server has to say it serves

GOALS = (
    Goal(
        label=f"`run --attach` steps within {ATTACH_START:g} s of the command",
        figure="attach_start",
        bound=ATTACH_START,
        direction=Direction.AT_MOST,
        unit="s",
        value_format=".2f",
    ),
)


def has_attach() -> bool:
    """Whether `pmeds-ros run` takes `--attach`."""
    parser = argparse.ArgumentParser()
    run.add_arguments(parser)
    return any("--attach" in action.option_strings for action in parser._actions)


def figures(attach: bool, starts: list[float] | None = None) -> dict[str, Figure]:
    """The figure GOALS read: the slowest of `starts` (s, each an upper bound); not
    measured while the command does not exist."""
    if not attach:
        return {"attach_start": Figure(None, "`pmeds-ros run --attach` does not exist yet")}
    if not starts:
        return {"attach_start": Figure(None, "no attached run was measured")}
    slowest = max(starts)
    note = f"slowest {slowest:.2f} s of {len(starts)}, an upper bound: the whole command less its stepping"
    if slowest > ATTACH_START:  # a bound above the goal decides nothing
        return {"attach_start": Figure(None, f"undecided: {note}, above {ATTACH_START:g} s")}
    return {"attach_start": Figure(slowest, note)}


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "pmeds_ros.cli", *args]


def measure(runs: int, tmp: Path) -> list[float]:
    """Seconds to the first step (upper bounds) of `runs` attached runs on one server, after
    one unmeasured; raises RuntimeError if the server or a run fails."""
    from pmeds_ros.commands.bench import graph_steps_per_second  # the bag's stepping rate

    time_step = load_scenario(DEFAULT_SCENARIO)[0].run.time_step  # `run --attach` without a scenario runs it

    socket = tmp / "rig.sock"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    server = subprocess.Popen(
        _cli("serve", "--socket", str(socket)), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    starts: list[float] = []
    try:
        assert server.stdout is not None
        deadline = time.monotonic() + SERVE_TIMEOUT
        line = server.stdout.readline()
        if "serving the rig on" not in line or time.monotonic() > deadline:
            raise RuntimeError(f"pmeds-ros serve did not start: {line.strip() or server.stderr}")
        overrides = [f"run.duration={ATTACH_DURATION}", f"run.settle_time={ATTACH_DURATION / 2}"]
        for i in range(runs + 1):
            started = time.perf_counter()
            done = subprocess.run(
                _cli("run", "--attach", "--socket", str(socket), *overrides, "--bag-dir", str(tmp), "--name", f"a{i}"),
                capture_output=True,
                text=True,
                env=env,
                timeout=300,
                check=False,
            )
            wall = time.perf_counter() - started
            if done.returncode != 0:
                raise RuntimeError(f"run --attach failed ({done.returncode}): {done.stdout[-300:]}{done.stderr[-300:]}")
            steps_per_s, _ = graph_steps_per_second(tmp / f"a{i}")
            stepping = round(ATTACH_DURATION / time_step) / steps_per_s
            print(
                f"  run {i}: {wall:.2f} s command, {stepping:.2f} s stepping"
                + ("" if i else " (the first: unmeasured)")
            )
            if i:
                starts.append(wall - stepping)
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(60)
        except subprocess.TimeoutExpired:
            server.kill()
    return starts


def bench_attach(runs: int, machine: str) -> int:
    print(f"machine: {machine}")
    print(
        f"`pmeds-ros run --attach` of {ATTACH_DURATION:g} s of the default scenario on one `pmeds-ros serve`: "
        "seconds from the command to the first step, bounded above by the command's wall less its stepping"
    )
    attach = has_attach()
    starts: list[float] = []
    if attach:
        try:
            with tempfile.TemporaryDirectory(prefix="pmeds-bench-attach-") as tmp:
                starts = measure(runs, Path(tmp))
        except (RuntimeError, OSError, subprocess.TimeoutExpired) as exc:
            print(f"pmeds-ros bench attach: {exc}")
            return ExitCode.FAILED
    print("\n".join(goal_lines(GOALS, figures(attach, starts))))
    return ExitCode.OK
