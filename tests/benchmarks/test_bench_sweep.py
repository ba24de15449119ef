"""`bench sweep` and what it reads: the cut of the sweep to a subset of cases, its goals'
figures, the stepping CPU of a run's node processes (process_cpu) and the line the sweep
prints it in; and the `run --attach` goal's row, n/a while the option does not exist."""

from __future__ import annotations

import resource
import subprocess
import sys
from pathlib import Path

import pytest

from pmeds_ros.analysis.sweep import load_sweep, sweep_runs
from pmeds_ros.benchmarks import attach, sweep
from pmeds_ros.benchmarks.goals import Verdict, evaluate
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.orchestrator import RunOptions, run
from pmeds_ros.process_cpu import STEPPING_CPU, SteppingCpu, process_cpu, stepping_cpu_line

SWEEP = CONFIG_DIR / "sweep.yaml"
SHORT = ["run.duration=0.5", "run.settle_time=0.1"]


@pytest.mark.parametrize("wanted", [1, 2, 5, 7, 13, 41])
def test_a_cut_of_the_sweep_holds_the_cases_it_says_and_the_sweep_reads_it(wanted: int) -> None:
    overrides, cases = sweep.cut(SWEEP, wanted)
    spec, scenario = load_sweep(SWEEP, overrides)
    runs = sweep_runs(spec, scenario)
    assert len(runs) == cases >= wanted
    full, _ = load_sweep(SWEEP)
    assert spec.speeds == full.speeds[: len(spec.speeds)] and spec.loads == full.loads[: len(spec.loads)]
    assert spec.designs == full.designs[: len(spec.designs)]  # leading values: the same cases in both trees
    # no smaller cut of leading values holds `wanted`
    sizes = (len(full.speeds), len(full.loads), len(full.designs))
    products = [
        a * b * c for a in range(1, sizes[0] + 1) for b in range(1, sizes[1] + 1) for c in range(1, sizes[2] + 1)
    ]
    assert cases == min(p for p in products if p >= wanted)


def test_the_full_sweep_is_not_cut() -> None:
    assert sweep.cut(SWEEP, None) == sweep.cut(SWEEP, 42) == sweep.cut(SWEEP, 100) == ([], 42)


def _timing(label: str, wall: float, cases: int, cpu: float | None) -> sweep.SweepTiming:
    return sweep.SweepTiming(label, wall, cases, cpu, (1.0, 1.0))


def test_the_goals_read_the_full_sweep_and_are_n_a_for_a_part() -> None:
    old = _timing("baseline", 150.0, 42, None)
    fast = sweep.figures(_timing("here", 75.0, 42, 100.0), old, 2, 42)
    assert {g.figure for g in sweep.GOALS} == set(fast)
    lines = [evaluate(g, fast).line for g in sweep.GOALS]
    assert lines == [
        "  full sweep wall <= 0.5 x that of d59c892: PASS (0.50: this tree's sweep wall / the baseline's, "
        "back to back)",
        "  full sweep wall <= 1.3 x (stepping CPU of its cases / workers): FAIL (1.50: this tree's sweep wall / "
        "(its cases' stepping CPU s / workers))",
    ]
    part = sweep.figures(_timing("here", 40.0, 4, 20.0), _timing("baseline", 50.0, 4, None), 2, 42)
    assert [evaluate(g, part).line for g in sweep.GOALS] == [
        "  full sweep wall <= 0.5 x that of d59c892: n/a (0.80 for 4 cases; the goal is for the full 42)",
        "  full sweep wall <= 1.3 x (stepping CPU of its cases / workers): n/a (4.00 for 4 cases; the goal is for "
        "the full 42)",
    ]
    unsaid = sweep.figures(_timing("here", 75.0, 42, None), old, 2, 42)
    assert evaluate(sweep.GOALS[1], unsaid).verdict is Verdict.FAIL  # this tree must say its stepping CPU


def test_the_stepping_cpu_line_is_read_back() -> None:
    line = stepping_cpu_line([2.25, 3.5, 0.25])
    found = STEPPING_CPU.search(f"4 runs made\n{line}\nreport: x")
    assert found is not None and (float(found.group(1)), int(found.group(2))) == (6.0, 3)
    assert STEPPING_CPU.search(stepping_cpu_line([2.0, None])) is None
    assert stepping_cpu_line([2.0, None]) == "stepping CPU: not measured for 1 of the 2 runs made"


BURN = "import time\nt = time.process_time()\nwhile time.process_time() - t < {0}: pass\n"


def test_a_process_cpu_is_kept_past_its_exit_until_reaped() -> None:
    child = subprocess.Popen([sys.executable, "-c", BURN.format(0.3)])
    cpu = SteppingCpu()
    cpu.start([child.pid])
    while child.poll() is None:  # poll reaps it once it has exited: sample before, as the orchestrator does
        cpu.sample()
    total = cpu.total()
    assert total is not None and 0.0 < total <= 0.3 + 0.5  # the child's burn, less what it spent before `start`
    assert process_cpu(child.pid) is None  # reaped: gone
    unread = SteppingCpu()
    unread.start([child.pid])
    assert unread.total() is None


def test_the_cpu_of_a_live_process_grows_as_it_works() -> None:
    child = subprocess.Popen([sys.executable, "-c", BURN.format(0.5)])
    first = process_cpu(child.pid)
    child.wait()
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert first is not None and first < usage.ru_utime + usage.ru_stime


@pytest.mark.graph
def test_a_run_reports_the_cpu_its_nodes_spent_stepping(tmp_path: Path) -> None:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    scenario, resolved = load_scenario(overrides=SHORT)
    report = run(scenario, resolved, RunOptions(bag_dir=tmp_path, name="cpu", quiet=True))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    whole_lives = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)  # every node, start-up too
    assert report.stepping_cpu is not None and 0.0 < report.stepping_cpu < whole_lives


def test_the_attach_goal_reads_the_median_of_the_attached_runs_beside_the_cold_ones() -> None:
    (goal,) = attach.GOALS
    within = evaluate(goal, attach.figures([0.4, 0.6, 3.0], [4.0, 5.0]))
    assert within.verdict is Verdict.PASS and "median 0.60 s of 3; cold 4.50 s, attached / cold 0.13" in within.line
    above = evaluate(goal, attach.figures([1.4, 1.6], []))
    assert above.verdict is Verdict.FAIL and "median 1.50 s of 2" in above.line
    assert evaluate(goal, attach.figures([], [])).verdict is Verdict.FAIL  # not measured: it cannot pass


def test_a_sweep_line_gives_the_stepping_share_of_the_whole_command_cpu() -> None:
    timing = sweep.SweepTiming("this tree", 100.0, 4, 10.0, (2.0, 3.0), 40.0)
    assert sweep.timing_line(timing, 2) == (
        "  this tree: 4 runs, 100.0 s wall (25.00 s a case), stepping CPU 10.0 s (2.50 s a case; / 2 workers = "
        "5.0 s); CPU of the whole command 40.0 s (10.00 s a case, of which stepping 25%); load average 2.00 before, "
        "3.00 after"
    )
    old = sweep.SweepTiming("baseline", 100.0, 4, None, (2.0, 3.0), 40.0)
    assert "stepping CPU not reported by that tree; CPU of the whole command 40.0 s (10.00 s a case)" in (
        sweep.timing_line(old, 2)
    )
