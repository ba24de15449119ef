"""`pmeds-ros bench long`: each node's peak RSS reported at exit on a strict status line and
kept in the RunReport, the figures and goals the benchmark prints, its disk check."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from pmeds_ros.benchmarks import long_runs
from pmeds_ros.benchmarks.long_runs import ORCHESTRATOR, LongRun, disk_problem, goals, run_lines
from pmeds_ros.config import DEFAULT_SCENARIO, load_scenario
from pmeds_ros.interface import status
from pmeds_ros.interface.nodes import NODES
from pmeds_ros.orchestrator import RunOptions, run, run_files
from tests.conftest import cli

CAR_NODES = [n.name for n in NODES if not n.optional]  # the graph `bench long` runs
PLAUSIBLE = (20e6, 2e9)  # bytes: a Python process with rclpy and numpy, and far more than any should take


# ---- the status line ------------------------------------------------------------------


def test_peak_rss_status_line_round_trips() -> None:
    assert status.parse(status.line(status.PeakRss(123_456_789))) == status.PeakRss(123_456_789)


@pytest.mark.parametrize(
    "text",
    [
        'PMEDS {"kind": "peak_rss", "rss": true}',  # bool is not an int here
        'PMEDS {"kind": "peak_rss", "rss": 1.5e8}',
        'PMEDS {"kind": "peak_rss", "rss": "150000000"}',
        'PMEDS {"kind": "peak_rss", "rss": 0}',
        'PMEDS {"kind": "peak_rss", "rss": -5}',
        'PMEDS {"kind": "peak_rss"}',
        'PMEDS {"kind": "peak_rss", "rss": 5, "node": "forces"}',
        'PMEDS {"kind": "progress", "time": NaN, "real_time_factor": 1.0}',
        'PMEDS {"kind": "progress", "time": "1", "real_time_factor": 1.0}',
        'PMEDS {"kind": "waiting", "topic": "/clock", "step": 1.0, "seconds": 2.0}',
        'PMEDS {"kind": "ready", "node": 5}',
        'PMEDS {"kind": ["ready"], "node": "x"}',
        'PMEDS {"kind": "other"}',
        "PMEDS [1, 2]",
        "PMEDS 5",  # not an object: this used to raise (AttributeError) in the orchestrator's reader
        'PMEDS "ready"',
        "PMEDS {",
        'pmeds {"kind": "ready", "node": "x"}',
    ],
)
def test_status_parsing_is_strict(text: str) -> None:
    assert status.parse(text) is None


def test_status_parsing_accepts_each_kind_exactly() -> None:
    assert status.parse('PMEDS {"kind": "ready", "node": "x"}') == status.Ready("x")
    assert status.parse('PMEDS {"kind": "progress", "time": 1, "real_time_factor": 2.5}') == status.Progress(1.0, 2.5)
    assert status.parse(status.line(status.Waiting("/clock", 3, 1.5))) == status.Waiting("/clock", 3, 1.5)


def test_peak_rss_is_the_processs_own_not_its_parents() -> None:
    """A child started by this process (as the orchestrator starts nodes) reports its own
    peak, not this process's: getrusage's ru_maxrss would carry this one's across exec."""
    ballast = bytearray(300_000_000)  # this process: > 300 MB resident
    ballast[::4096] = b"\1" * len(ballast[::4096])
    code = (
        "import resource; from pmeds_ros.interface.status import peak_rss; "
        "print(peak_rss(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60).stdout
    own, inherited = (int(v) for v in out.split())
    del ballast
    assert 5e6 < own < 150e6
    assert inherited > 300e6  # why ru_maxrss is not used (Linux carries it over exec)


# ---- what the benchmark prints and decides -----------------------------------------------


def _run(duration: float, rss: dict[str, int | None], stepping: float = 0.2) -> LongRun:
    return LongRun(duration, int(duration * 1000), rss, True, stepping, stepping + 5 / duration, 0, Path("bag"))


def test_a_node_that_did_not_report_is_said_so_and_fails_the_goals() -> None:
    first = _run(60, {"metrics": 150_000_000, "forces": None, ORCHESTRATOR: 160_000_000})
    second = _run(600, {"metrics": 170_000_000, "forces": 150_000_000, ORCHESTRATOR: 160_000_000})
    lines = run_lines(first, kept=False)
    assert any("forces" in line and "not reported" in line for line in lines)
    assert not any(re.search(r"forces\s+[\d.]+ MB", line) for line in lines)
    text = "\n".join(goals([first, second]))
    assert "every process <= 400 MB: FAIL" in text and "not reported: forces in the 60 s run" in text
    assert "within 20% of that at 60 s, per process: FAIL" in text


def test_goals_are_ratios_within_the_invocation() -> None:
    rss = {"metrics": 150_000_000, ORCHESTRATOR: 160_000_000}
    grown = {"metrics": 190_000_000, ORCHESTRATOR: 160_000_000}
    ok = "\n".join(goals([_run(60, rss, 0.20), _run(600, rss, 0.22), _run(3600, grown, 0.21)]))
    assert "every process <= 400 MB: PASS" in ok
    assert "peak RSS at 600 s within 20% of that at 60 s, per process: PASS" in ok
    assert "across durations (max/min): PASS (stepping 1.100" in ok
    bad = "\n".join(goals([_run(60, rss, 0.20), _run(600, grown, 0.24)]))
    assert "per process: FAIL (worst ratio: metrics 1.27" in bad
    assert "(max/min): FAIL (stepping 1.200" in bad
    big = "\n".join(goals([_run(60, {"track": 401_000_000})])).splitlines()
    assert "every process <= 400 MB: FAIL" in big[1] and "n/a" in big[2] and "n/a" in big[3]


def test_a_run_whose_bag_would_not_fit_is_refused(tmp_path: Path) -> None:
    assert disk_problem(tmp_path, 1.0, None) is None
    problem = disk_problem(tmp_path, 1e9, None)  # a billion seconds: petabytes
    assert problem is not None and problem.startswith("refusing the 1e+09 s run") and str(tmp_path) in problem
    previous = LongRun(10, 10_000, {}, True, 0.2, 0.5, 48_000_000, Path("bag"))  # 4.8 MB per simulated s
    problem = disk_problem(tmp_path, 1e9, previous)
    assert problem is not None and "4.80 MB per simulated s, as measured in the 10 s run" in problem


def test_durations_must_be_positive() -> None:
    result = cli("bench", "long", "--durations", "10", "0")
    assert result.returncode == 2 and "must be > 0 s" in result.stderr


# ---- real runs ------------------------------------------------------------------------------


@pytest.mark.graph
def test_run_report_holds_every_nodes_peak_rss(tmp_path: Path) -> None:
    scenario, resolved = load_scenario(DEFAULT_SCENARIO, ["run.duration=0.3", "run.settle_time=0.1"])
    report = run(scenario, resolved, RunOptions(bag_dir=tmp_path, name="rss", quiet=True))
    assert list(report.peak_rss) == CAR_NODES
    for name, rss in report.peak_rss.items():
        assert rss is not None and PLAUSIBLE[0] < rss < PLAUSIBLE[1], (name, rss)
        log = (run_files(report.bag) / f"{name}.log").read_text()
        assert status.line(status.PeakRss(rss)) in log  # the node's own line, kept in its log


@pytest.mark.graph
def test_bench_long_prints_every_processs_peak_rss_and_the_goals() -> None:
    result = cli("bench", "long", "--durations", "2", "4")
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert out.startswith("machine: ")
    for duration in ("2", "4"):
        block = out.split(f"\n{duration} s simulated (")[1]
        assert re.match(r"[\d,]+ steps\): wall time per simulated s [\d.]+ s stepping", block)
        assert re.search(r"bag [\d,.]+ MB = [\d.]+ MB per simulated s", block.splitlines()[0])
        for name in [*CAR_NODES, ORCHESTRATOR]:
            found = re.search(rf"^  peak RSS {name}\s+([\d.]+) MB", block, re.MULTILINE)
            assert found is not None, f"no peak RSS of {name} in the {duration} s run:\n{out}"
            assert PLAUSIBLE[0] < float(found.group(1)) * long_runs.MB < PLAUSIBLE[1], found.group(0)
    assert "not reported" not in out
    assert re.search(r"every process <= 400 MB: (PASS|FAIL) \(largest: ", out)
    assert re.search(r"peak RSS at 4 s within 20% of that at 2 s, per process: (PASS|FAIL) \(worst ratio: ", out)
    assert re.search(r"wall time per simulated s within 15% across durations \(max/min\): (PASS|FAIL) \(stepping ", out)
