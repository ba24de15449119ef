"""`pmeds-ros bench sweep`: the sweep (`pmeds-ros sweep`, config/sweep.yaml) of this tree
against that of a baseline commit, back to back in one invocation, and against the CPU
its cases spend stepping.

The baseline is checked out with `git worktree` into a temporary folder and run with this
interpreter and PYTHONPATH set to that folder (nothing is installed: the message package
pmeds_msgs is the one built into this environment), so both sweeps see the same
interpreter, dependencies, force-table cache and machine. Each sweep runs as a
`pmeds-ros sweep` command of its own tree, into a temporary folder; its wall time is that
of the whole command (start of the cluster, the runs, the figures, tables and report).

The second goal holds the sweep's wall against the CPU its cases spend stepping (every
node process of a case, from the dynamics' start to its last step: `RunReport.stepping_cpu`,
summed by `pmeds-ros sweep` in its `stepping CPU` line) divided by the workers: a sweep
that ran at the speed of its physics would spend no wall time on anything else.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

import pmeds_ros
from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, goal_lines
from pmeds_ros.commands.argument_types import at_least
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.process_cpu import STEPPING_CPU

BASELINE = "d59c892"  # main before the warm graph
OVER_BASELINE = 0.5  # this tree's sweep wall / the baseline's, at most
OVER_STEPPING_CPU = 1.3  # sweep wall / (stepping CPU of its cases / workers), at most
SWEEP_FILE = Path("config") / "sweep.yaml"  # in each tree
SWEEP_TIMEOUT = 3600.0  # s one sweep may take before it is stopped as hung

GOALS = (
    Goal(
        label=f"full sweep wall <= {OVER_BASELINE:g} x that of {{baseline}}",
        figure="over_baseline",
        bound=OVER_BASELINE,
        direction=Direction.AT_MOST,
        ratio_of="this tree's sweep wall / the baseline's, back to back",
        placeholders={"baseline": BASELINE},
        value_format=".2f",
    ),
    Goal(
        label=f"full sweep wall <= {OVER_STEPPING_CPU:g} x (stepping CPU of its cases / workers)",
        figure="over_stepping_cpu",
        bound=OVER_STEPPING_CPU,
        direction=Direction.AT_MOST,
        ratio_of="this tree's sweep wall / (its cases' stepping CPU s / workers)",
        value_format=".2f",
    ),
)


@dataclass(frozen=True)
class SweepTiming:
    """One `pmeds-ros sweep` command of one tree."""

    label: str  # "baseline d59c892", "this tree"
    wall: float  # s, the whole command
    cases: int  # runs it made
    stepping_cpu: float | None  # CPU s of its cases while stepping, summed; None where the tree does not say
    load: tuple[float, float]  # 1-minute load average before and after
    # CPU s of the whole command (every process it started, reaped: cluster, workers, nodes);
    # less moved than the wall by what else loads the machine, but not unmoved (waits that poll)
    cpu: float | None = None


def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--baseline",
        default=BASELINE,
        metavar="COMMIT",
        help="sweep: the commit whose sweep this tree's is measured against (default: %(default)s)",
    )
    parser.add_argument(
        "--cases",
        type=at_least(1),
        default=None,
        metavar="N",
        help="sweep: run about N cases of the sweep (the smallest cut of its speeds, loads and designs that holds N), "
        "a quick check; the goals are for the full sweep (default: every case)",
    )
    parser.add_argument(
        "--workers",
        type=at_least(1),
        default=os.cpu_count() or 1,
        help="sweep: worker processes of each sweep's embedded cluster (default: the machine's cores, %(default)s)",
    )


def sweep_lists(sweep_file: Path) -> tuple[dict[str, list[object]], int]:
    """(the lists the cases are the product of: speeds, loads, designs; the realisations)."""
    data = yaml.safe_load(sweep_file.read_text())
    return {key: list(data[key]) for key in ("speeds", "loads", "designs")}, int(data.get("realisations", 1))


def cut(sweep_file: Path, wanted: int | None) -> tuple[list[str], int]:
    """(KEY=VALUE overrides of `pmeds-ros sweep` that cut the sweep to the smallest product of
    leading speeds, loads and designs with at least `wanted` cases, how many cases that is);
    no overrides and every case for None or a number at least the sweep's."""
    lists, realisations = sweep_lists(sweep_file)
    sizes = [len(v) for v in lists.values()]
    full = sizes[0] * sizes[1] * sizes[2] * realisations
    if wanted is None or wanted >= full:
        return [], full
    best = min(
        (
            (a * b * c * realisations, -a, (a, b, c))
            for a in range(1, sizes[0] + 1)
            for b in range(1, sizes[1] + 1)
            for c in range(1, sizes[2] + 1)
            if a * b * c * realisations >= wanted
        ),
    )
    counts = best[2]
    overrides = [f"{key}={json.dumps(values[:n])}" for (key, values), n in zip(lists.items(), counts, strict=True)]
    return overrides, best[0]


def figures(here: SweepTiming, baseline: SweepTiming, workers: int, full: int) -> dict[str, Figure]:
    """The figures GOALS read; with fewer cases than the full sweep's `full` each is n/a,
    its value in the note."""
    part = here.cases < full
    why = f" for {here.cases} cases; the goal is for the full {full}" if part else ""
    ratio = here.wall / baseline.wall
    found = {
        "over_baseline": Figure(None, f"{ratio:.2f}{why}") if part else Figure(ratio),
    }
    if here.stepping_cpu is None or here.stepping_cpu <= 0.0:
        found["over_stepping_cpu"] = Figure(None, "this tree's sweep did not say its stepping CPU", incomplete=True)
    else:
        over = here.wall / (here.stepping_cpu / workers)
        found["over_stepping_cpu"] = Figure(None, f"{over:.2f}{why}") if part else Figure(over)
    return found


@contextlib.contextmanager
def checkout(repo: Path, commit: str, into: Path) -> Iterator[Path]:
    """A detached `git worktree` of `commit` of the repository at `repo`, removed on exit.
    Raises RuntimeError with git's message if it cannot be made."""
    made = subprocess.run(
        ["git", "-C", str(repo), "worktree", "add", "--detach", str(into), commit],
        capture_output=True,
        text=True,
        check=False,
    )
    if made.returncode != 0:
        raise RuntimeError(f"git worktree add {commit}: {made.stderr.strip().splitlines()[-1:] or made.returncode}")
    try:
        yield into
    finally:
        subprocess.run(
            ["git", "-C", str(repo), "worktree", "remove", "--force", str(into)], capture_output=True, check=False
        )


def tree_environment(tree: Path) -> dict[str, str]:
    """The environment that runs `tree`'s code with this interpreter (its node processes and
    Dask workers inherit it)."""
    return {**os.environ, "PYTHONPATH": str(tree), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


def check_runs_tree(tree: Path, env: dict[str, str]) -> None:
    """Raise RuntimeError unless this interpreter with `env` imports pmeds_ros from `tree`."""
    found = subprocess.run(
        [sys.executable, "-c", "import pmeds_ros, pmeds_msgs.msg; print(pmeds_ros.__file__)"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tree,
        check=False,
    )
    where = Path(found.stdout.strip()).resolve() if found.returncode == 0 else None
    if where is None or not where.is_relative_to(tree.resolve()):
        raise RuntimeError(f"{tree} does not run with PYTHONPATH: {found.stderr.strip()[-300:] or where}")


def time_sweep(label: str, tree: Path, out: Path, wanted: int | None, workers: int) -> SweepTiming:
    """Run `tree`'s `pmeds-ros sweep` (cut to `wanted` cases) into `out`; raises RuntimeError
    with the end of its output if it fails."""
    env = tree_environment(tree)
    check_runs_tree(tree, env)
    overrides, _ = cut(tree / SWEEP_FILE, wanted)
    command = [sys.executable, "-m", "pmeds_ros.cli", "sweep", *overrides, "--out", str(out), "--quiet"]
    command += ["--workers", str(workers)]
    load = os.getloadavg()[0]
    before = _children_cpu()
    started = time.perf_counter()
    done = subprocess.run(
        command, capture_output=True, text=True, env=env, cwd=out.parent, timeout=SWEEP_TIMEOUT, check=False
    )
    wall = time.perf_counter() - started
    cpu_all = _children_cpu() - before
    if done.returncode != 0:
        tail = " | ".join((done.stdout + done.stderr).strip().splitlines()[-3:])
        raise RuntimeError(f"the sweep of {label} failed (exit status {done.returncode}): {tail}")
    made = re.search(r"^([0-9]+) runs made on", done.stdout, re.MULTILINE)
    cpu = STEPPING_CPU.search(done.stdout)
    return SweepTiming(
        label,
        wall,
        int(made.group(1)) if made else 0,
        float(cpu.group(1)) if cpu else None,
        (load, os.getloadavg()[0]),
        cpu_all,
    )


def _children_cpu() -> float:
    """User + system CPU s of this process's reaped descendants so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timing_line(t: SweepTiming, workers: int) -> str:
    cpu = (
        f"stepping CPU {t.stepping_cpu:.1f} s ({t.stepping_cpu / max(t.cases, 1):.2f} s a case; "
        f"/ {workers} workers = {t.stepping_cpu / workers:.1f} s)"
        if t.stepping_cpu is not None
        else "stepping CPU not reported by that tree"
    )
    whole = ""
    if t.cpu is not None:
        whole = f"; CPU of the whole command {t.cpu:.1f} s ({t.cpu / max(t.cases, 1):.2f} s a case"
        whole += f", of which stepping {t.stepping_cpu / t.cpu:.0%})" if t.stepping_cpu is not None else ")"
    return (
        f"  {t.label}: {t.cases} runs, {t.wall:.1f} s wall ({t.wall / max(t.cases, 1):.2f} s a case), {cpu}{whole}; "
        f"load average {t.load[0]:.2f} before, {t.load[1]:.2f} after"
    )


def bench_sweep(baseline: str, wanted: int | None, workers: int, machine: str) -> int:
    """Both sweeps back to back (the baseline first), their walls, the ratio and the goals."""
    here = Path(pmeds_ros.__file__).resolve().parents[1]
    overrides, cases = cut(here / SWEEP_FILE, wanted)
    _, full = cut(here / SWEEP_FILE, None)
    print(f"machine: {machine}")
    print(
        f"the sweep ({SWEEP_FILE}, {cases} of its {full} cases{': ' + ' '.join(overrides) if overrides else ''}), "
        f"embedded cluster of {workers} workers, `pmeds-ros sweep` of {baseline} (a git worktree, run with this "
        f"interpreter and PYTHONPATH) then of this tree ({here}), back to back; wall: the whole command"
    )
    try:
        with tempfile.TemporaryDirectory(prefix="pmeds-bench-sweep-") as tmp:
            with checkout(here, baseline, Path(tmp) / "baseline") as old:
                first = time_sweep(f"baseline {baseline}", old, Path(tmp) / "out-baseline", wanted, workers)
                print(timing_line(first, workers), flush=True)
            second = time_sweep("this tree", here, Path(tmp) / "out-here", wanted, workers)
            print(timing_line(second, workers), flush=True)
    except (RuntimeError, subprocess.TimeoutExpired, OSError) as exc:
        print(f"pmeds-ros bench sweep: {exc}")
        return ExitCode.FAILED
    if first.cases != second.cases:
        print(f"pmeds-ros bench sweep: the baseline made {first.cases} runs, this tree {second.cases}")
        return ExitCode.FAILED
    print(f"this tree / baseline, sweep wall: {second.wall / first.wall:.2f}", end="")
    if first.cpu and second.cpu:
        print(f"; CPU of the whole command: {second.cpu / first.cpu:.2f} (for information)")
    else:
        print()
    print(
        "\n".join(
            goal_lines(GOALS, figures(second, first, workers, full), "goals (ratios measured in this invocation):")
        )
    )
    return ExitCode.OK
