"""How fast a run's nodes go when their orchestrator is killed (`pmeds-ros bench teardown`).

Each run is `pmeds-ros run` of a scenario in a process of its own, at real time (`--rate
1`) so that it is stepping, not finishing, when it is killed: once its progress line
shows `TEARDOWN_AT` s of simulated time, its node processes (its children) are listed,
the orchestrator is SIGKILLed, and each node's process is polled until it has exited
(gone from /proc, or a zombie). The figure per node is the seconds from the SIGKILL to
that exit; the goal is every node of every run gone within `TEARDOWN_LIMIT` s (on a quiet
machine: the nodes get SIGTERM from the kernel, `nodes.supervision`).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, Verdict, goal_lines
from pmeds_ros.interface.nodes import NODES
from pmeds_ros.orchestrator import RunError

TEARDOWN_AT = 1.0  # s of simulated time the run has stepped when its orchestrator is killed
TEARDOWN_LIMIT = 2.0  # s from the orchestrator's SIGKILL until its last node exited, at most
START_TIMEOUT = 180.0  # s wall for a run to reach TEARDOWN_AT
GONE_TIMEOUT = 60.0  # s wall a node may take to exit before the benchmark gives up on it
POLL = 0.002  # s between looks at the node processes

GOALS = (
    Goal(
        label=f"every node gone within {TEARDOWN_LIMIT:g} s of the orchestrator's SIGKILL",
        figure="slowest_teardown",
        bound=TEARDOWN_LIMIT,
        direction=Direction.AT_MOST,
        unit="s",
        if_missing=Verdict.FAIL,
        value_format=".2f",
    ),
)

_PROGRESS = re.compile(r"t = +([0-9.]+) /")


def children(pid: int) -> dict[int, str]:
    """The processes whose parent is `pid` -> the node each runs (its name in
    `interface.nodes`, else the module of `python -m MODULE`, else its command's first word)."""
    names = {spec.module: spec.name for spec in NODES}
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            args = Path(f"/proc/{entry}/cmdline").read_bytes().decode(errors="replace").split("\0")
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) != pid:
            continue
        module = args[args.index("-m") + 1] if "-m" in args[:-1] else args[0]
        found[int(entry)] = names.get(module, module)
    return found


def exited(pid: int) -> bool:
    """Whether process `pid` has exited (gone, or a zombie not yet reaped)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def wait_until_stepping(run: subprocess.Popen[bytes], at: float, timeout: float) -> None:
    """Read the run's stdout until its progress line shows `at` s of simulated time."""
    assert run.stdout is not None
    seen = b""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        chunk = os.read(run.stdout.fileno(), 4096)
        if not chunk:
            raise RunError(f"the run ended before it stepped: {seen.decode(errors='replace')[-500:]}")
        seen = (seen + chunk)[-4096:]
        times = [float(t) for t in _PROGRESS.findall(seen.decode(errors="replace"))]
        if times and times[-1] >= at:
            return
    raise RunError(f"the run did not reach t = {at:g} s within {timeout:g} s")


def teardown_once(scenario: str, bag_dir: Path, name: str) -> dict[str, float | None]:
    """One run killed while stepping: node -> seconds from the orchestrator's SIGKILL until
    the node's process exited (None: still there after GONE_TIMEOUT s, then killed)."""
    command = [sys.executable, "-m", "pmeds_ros.cli", "run", scenario, "run.duration=600", "--rate", "1"]
    run = subprocess.Popen(
        [*command, "--bag-dir", str(bag_dir), "--name", name],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        wait_until_stepping(run, TEARDOWN_AT, START_TIMEOUT)
        nodes = children(run.pid)
        killed = time.monotonic()
        run.kill()
        gone: dict[int, float | None] = {}
        while len(gone) < len(nodes) and time.monotonic() - killed < GONE_TIMEOUT:
            now = time.monotonic()
            for pid in nodes:
                if pid not in gone and exited(pid):
                    gone[pid] = now - killed
            time.sleep(POLL)
        for pid in nodes:
            if pid not in gone:
                gone[pid] = None
                os.kill(pid, signal.SIGKILL)
        return {nodes[pid]: gone[pid] for pid in nodes}
    finally:
        if run.poll() is None:
            run.kill()
        run.wait()


def figures(runs: Sequence[dict[str, float | None]]) -> dict[str, Figure]:
    """The figure GOALS read: the slowest node's seconds over every run."""
    times = [t for r in runs for t in r.values()]
    if not times:
        return {"slowest_teardown": Figure(None, "no node measured", incomplete=True)}
    if any(t is None for t in times):
        return {"slowest_teardown": Figure(None, f"a node was still there after {GONE_TIMEOUT:g} s", incomplete=True)}
    slowest = max(t for t in times if t is not None)
    return {"slowest_teardown": Figure(slowest, f"slowest {slowest:.2f} s over {len(runs)} run(s)")}


def bench_teardown(scenario: str, runs: int, machine: str) -> int:
    """Print each node's seconds to go after the orchestrator's SIGKILL, per run, and the goal."""
    print(f"machine: {machine}")
    print(
        f"{scenario}: the orchestrator SIGKILLed at t = {TEARDOWN_AT:g} s of a run at real time; seconds until "
        "each node's process exited"
    )
    measured = []
    with tempfile.TemporaryDirectory(prefix="pmeds-bench-") as tmp:
        for i in range(runs):
            result = teardown_once(scenario, Path(tmp), f"teardown-{i}")
            measured.append(result)
            cells = [f"{node} {'still there' if t is None else f'{t:.2f} s'}" for node, t in result.items()]
            print(f"  run {i + 1}: " + ", ".join(cells))
    print("\n".join(goal_lines(GOALS, figures(measured))))
    return 0
