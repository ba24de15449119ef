"""Long runs of the full car through the node graph (`pmeds-ros bench long`): whether the
rig's memory and speed stay flat as the simulated duration grows.

Each run is `config/vehicle.yaml` at 110 m/s through the orchestrator's `run`, like
`bench car`. Measured per run: the peak resident memory of every process (each node
reports its own at exit, `status.PeakRss`; this process, the orchestrator, reads its own
after resetting it before the run), the wall time per simulated second while stepping
(the dynamics' final real-time factor, from the bag's last run_status) and for the whole
run (checks, start-up, stepping, closing and reading back the bag), and the bag's size
per simulated second. Then the goals, as ratios within this one invocation.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pmeds_ros.bagio import read_messages
from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, Verdict, goal_lines
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.status import peak_rss
from pmeds_ros.interface.topics import RUN_STATUS
from pmeds_ros.orchestrator import RunError, RunOptions, run_files
from pmeds_ros.orchestrator import run as run_graph
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.scenario import Scenario

MB = 1e6  # bytes; every MB here is 10^6 bytes
SPEED = 110.0  # m/s, as `bench car`
DEFAULT_DURATIONS = (60.0, 600.0, 3600.0)  # s simulated
ORCHESTRATOR = "orchestrator"  # this process: the bench, which is the run's orchestrator

# the goals' bounds (GOALS)
RSS_LIMIT = 400 * MB  # every process, every run
RSS_GROWTH = 0.20  # peak RSS at the second duration within this of the first's, per process
WALL_SPREAD = 0.15  # wall time per simulated s while stepping: max / min - 1 over the durations

# disk: a bag's expected size is the previous run's bytes per simulated s times the
# duration (for the first run, this rate: the car at 110 m/s, measured on 2026-12-15 with
# `bench long --durations 10 30`, docs/benchmarks.md); a run starts only if that times the
# margin, plus the reserve, is free
PRIOR_BAG_RATE = 4.84 * MB  # bytes per simulated s
DISK_MARGIN = 1.2
DISK_RESERVE = 1e9  # bytes left free for everyone else on the disk


@dataclass(frozen=True)
class LongRun:
    duration: float  # s simulated
    steps: int
    # process -> peak RSS in bytes, None where it was not reported: the nodes in start
    # order, then ORCHESTRATOR
    peak_rss: dict[str, int | None]
    orchestrator_reset: bool  # False: the orchestrator's figure is its peak since it started
    stepping: float  # wall s per simulated s while stepping
    total: float  # wall s per simulated s for the whole run
    bag_bytes: int
    bag: Path

    @property
    def bag_rate(self) -> float:
        """Bag bytes per simulated s."""
        return self.bag_bytes / self.duration


def car_scenario(duration: float) -> tuple[Scenario, dict[str, Any]]:
    """The full car at SPEED for `duration` simulated s (the settle time as `bench car`'s)."""
    overrides = [f"run.duration={duration:g}", f"run.speed={SPEED:g}", f"run.settle_time={min(1.0, duration / 2):g}"]
    return load_scenario(CONFIG_DIR / "vehicle.yaml", overrides)


def reset_peak_rss() -> bool:
    """Reset this process's peak RSS (VmHWM) to its present RSS (Linux >= 4.0:
    /proc/self/clear_refs, 5); False where that is not possible."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    return True


def bag_size(bag: Path) -> int:
    """Bytes of the bag's files (the bag folder only: not the run folder beside it)."""
    return sum(p.stat().st_size for p in bag.rglob("*") if p.is_file())


def final_real_time_factor(bag: Path) -> float:
    """The dynamics' real-time factor over the whole stepping, from the bag's last
    run_status (the DONE status; start-up excluded)."""
    last = None
    for _, _, msg in read_messages(bag, [RUN_STATUS.path]):
        last = msg
    if last is None or not float(last.real_time_factor) > 0:
        raise RunError(f"{bag}: no run status with a real-time factor recorded")
    return float(last.real_time_factor)


def disk_problem(folder: Path, duration: float, previous: LongRun | None) -> str | None:
    """Why the bag of a `duration` s run may not fit in `folder`, or None if it will."""
    if previous is not None:
        rate, source = previous.bag_rate, f"as measured in the {previous.duration:g} s run"
    else:
        rate, source = PRIOR_BAG_RATE, "the rate measured for the car at 110 m/s before"
    estimate = rate * duration
    need = DISK_MARGIN * estimate + DISK_RESERVE
    free = shutil.disk_usage(folder).free
    if free >= need:
        return None
    return (
        f"refusing the {duration:g} s run: its bag would take about {estimate / 1e9:.1f} GB "
        f"({rate / MB:.2f} MB per simulated s, {source}); with a {DISK_MARGIN - 1:.0%} margin and "
        f"{DISK_RESERVE / 1e9:g} GB left for others, {need / 1e9:.1f} GB must be free in {folder}, and only "
        f"{free / 1e9:.1f} GB are. Free space there, or give --keep DIR on a disk with room "
        "(without --keep each bag is deleted once measured, so only one is on disk at a time)"
    )


def measure(duration: float, bag_dir: Path, name: str) -> LongRun:
    """Run the car for `duration` simulated s through the graph and measure it."""
    scenario, resolved = car_scenario(duration)
    reset = reset_peak_rss()
    started = time.perf_counter()
    report = run_graph(scenario, resolved, RunOptions(bag_dir=bag_dir, name=name, quiet=True))
    total = time.perf_counter() - started
    stepping = 1.0 / final_real_time_factor(report.bag)
    rss = {**report.peak_rss, ORCHESTRATOR: peak_rss()}
    return LongRun(
        duration=scenario.run.duration,
        steps=scenario.run.n_steps,
        peak_rss=rss,
        orchestrator_reset=reset,
        stepping=stepping,
        total=total / scenario.run.duration,
        bag_bytes=bag_size(report.bag),
        bag=report.bag,
    )


def megabytes(value: int | None) -> str:
    return "not reported" if value is None else f"{value / MB:.1f} MB"


def run_lines(run: LongRun, kept: bool) -> list[str]:
    """What is printed for one run."""
    lines = [
        f"{run.duration:g} s simulated ({run.steps:,} steps): wall time per simulated s {run.stepping:.3f} s "
        f"stepping (real-time factor {1 / run.stepping:.2f}), {run.total:.3f} s total ({run.total * run.duration:.1f} "
        f"s wall); bag {run.bag_bytes / MB:,.1f} MB = {run.bag_rate / MB:.2f} MB per simulated s"
        + (f" ({run.bag})" if kept else "")
    ]
    width = max(len(name) for name in run.peak_rss)
    for name, value in run.peak_rss.items():
        text = megabytes(value)
        if name == ORCHESTRATOR:
            text += " (this process)" if run.orchestrator_reset else " (this process, peak since it started)"
        elif value is None:
            text += " (the node exited without its peak-RSS status line)"
        lines.append(f"  peak RSS {name:<{width}} {text}")
    return lines


def table(runs: Sequence[LongRun]) -> list[str]:
    """Every run in one table."""
    names = list(dict.fromkeys(name for r in runs for name in r.peak_rss))
    head = f"{'duration s':>10} {'stepping':>9} {'total':>7} {'bag MB/s':>8}  " + " ".join(
        f"{n:>{max(len(n), 7)}}" for n in names
    )
    lines = ["wall s per simulated s (stepping, total), bag MB per simulated s, peak RSS MB per process:", head]
    for r in runs:
        cells = []
        for n in names:
            value = r.peak_rss.get(n)
            cells.append(f"{'-' if value is None else f'{value / MB:.1f}':>{max(len(n), 7)}}")
        lines.append(
            f"{r.duration:>10g} {r.stepping:>9.3f} {r.total:>7.3f} {r.bag_rate / MB:>8.2f}  " + " ".join(cells)
        )
    return lines


GOALS = (
    Goal(
        label=f"every process <= {RSS_LIMIT / MB:g} MB",
        figure="largest_peak_rss",
        bound=RSS_LIMIT / MB,
        direction=Direction.AT_MOST,
        unit="MB",
        if_missing=Verdict.FAIL,
    ),
    Goal(
        label=f"peak RSS at {{second}} within {RSS_GROWTH:.0%} of that at {{first}}, per process",
        figure="peak_rss_growth",
        bound=RSS_GROWTH,
        direction=Direction.AT_MOST,
        ratio_of="|peak RSS at the second duration / that at the first - 1|, the largest over the processes",
        placeholders={"second": "the second duration", "first": "the first"},
    ),
    Goal(
        label=f"wall time per simulated s within {WALL_SPREAD:.0%} across durations (max/min)",
        figure="stepping_spread",
        bound=1 + WALL_SPREAD,
        direction=Direction.AT_MOST,
        ratio_of="the largest wall time per simulated s while stepping / the smallest, over the durations",
    ),
)


def figures(runs: Sequence[LongRun]) -> dict[str, Figure]:
    """The figures GOALS read, from the runs in this invocation (shortest first)."""
    found: dict[str, Figure] = {}
    # every process of every run: the largest peak RSS, MB
    missing = [f"{n} in the {r.duration:g} s run" for r in runs for n, v in r.peak_rss.items() if v is None]
    measured = [(v, n, r.duration) for r in runs for n, v in r.peak_rss.items() if v is not None]
    if not measured:
        found["largest_peak_rss"] = Figure(None, "no peak RSS was reported", incomplete=True)
    else:
        worst, who, at = max(measured)
        note = f"largest: {who} {worst / MB:.1f} MB in the {at:g} s run"
        found["largest_peak_rss"] = Figure(
            worst / MB, note + (f"; not reported: {', '.join(missing)}" if missing else ""), incomplete=bool(missing)
        )
    # the peak RSS of each process from the first duration to the second
    if len(runs) < 2:
        found["peak_rss_growth"] = Figure(None, "needs two durations")
    else:
        first, second = runs[0], runs[1]
        fields = {"second": f"{second.duration:g} s", "first": f"{first.duration:g} s"}
        ratios = rss_ratios(first, second)
        unmeasured = [name for name in first.peak_rss if name not in ratios]
        if not ratios:
            note = f"not reported: {', '.join(unmeasured)}"
            found["peak_rss_growth"] = Figure(None, note, incomplete=True, label_fields=fields)
        else:
            worst_name = max(ratios, key=lambda n: abs(ratios[n] - 1.0))
            every = ", ".join(f"{n} {r:.2f}" for n, r in ratios.items())
            note = f"worst ratio: {worst_name} {ratios[worst_name]:.2f}; {every}"
            found["peak_rss_growth"] = Figure(
                abs(ratios[worst_name] - 1.0),
                note + (f"; not reported: {', '.join(unmeasured)}" if unmeasured else ""),
                incomplete=bool(unmeasured),
                label_fields=fields,
            )
    # wall time per simulated s while stepping, across the durations
    if len(runs) < 2:
        found["stepping_spread"] = Figure(None, "needs two durations")
    else:
        stepping = [r.stepping for r in runs]
        total = [r.total for r in runs]
        spread = max(stepping) / min(stepping)
        found["stepping_spread"] = Figure(
            spread,
            f"stepping {spread:.3f} over {', '.join(f'{r.duration:g}' for r in runs)} s; total "
            f"{max(total) / min(total):.3f}, for information: it includes a fixed start-up, "
            "so it falls as the runs grow",
        )
    return found


def rss_ratios(first: LongRun, later: LongRun) -> dict[str, float]:
    """Peak RSS in `later` / in `first`, per process of `first` reported in both."""
    return {
        n: b / a
        for n in first.peak_rss
        if (a := first.peak_rss.get(n)) is not None and (b := later.peak_rss.get(n)) is not None
    }


def goals(runs: Sequence[LongRun]) -> list[str]:
    """The goals (GOALS), each PASS or FAIL (n/a when this invocation cannot decide it),
    then the longer runs' peak RSS against the first's, for information."""
    lines = goal_lines(GOALS, figures(runs), "goals (ratios measured in this invocation):")
    for later in runs[2:]:
        every = ", ".join(f"{n} {r:.2f}" for n, r in rss_ratios(runs[0], later).items())
        lines.append(f"    (for information, {later.duration:g} s against {runs[0].duration:g} s: {every})")
    return lines


def bench_long(durations: Sequence[float], keep: Path | None, machine: str) -> int:
    """Run the car at each duration (shortest first), print each run's figures, a table and
    the goals. Exit status 0 whatever the goals say; 1 if a run failed, 2 if a run was
    refused for want of disk space."""
    plan = sorted(set(durations))
    names = [f"long-{d:g}s" for d in plan]
    if keep is not None:
        taken = [str(keep / n) for n in names if (keep / n).exists() or run_files(keep / n).exists()]
        if taken:
            print(f"pmeds-ros bench long: {', '.join(taken)} exist already; --keep another folder", file=sys.stderr)
            return int(ExitCode.CONFIGURATION)
    scenario, _ = car_scenario(plan[0])
    load_tables(scenario.electromagnetics)  # built (once, about a minute) before any run is timed
    run_ = scenario.run
    print(f"machine: {machine}")
    print(
        f"full car (config/vehicle.yaml) through the node graph with recording, {run_.speed:g} m/s, "
        f"{run_.time_step * 1e3:g} ms steps, forces exchanged every {run_.coupling_steps} steps; "
        f"runs of {', '.join(f'{d:g}' for d in plan)} s simulated; MB = 10^6 bytes"
    )
    runs: list[LongRun] = []
    code = int(ExitCode.OK)
    with tempfile.TemporaryDirectory(prefix="pmeds-bench-long-") as tmp:
        bag_dir = keep if keep is not None else Path(tmp)
        bag_dir.mkdir(parents=True, exist_ok=True)
        for duration, name in zip(plan, names, strict=True):
            problem = disk_problem(bag_dir, duration, runs[-1] if runs else None)
            if problem is not None:
                print(f"pmeds-ros bench long: {problem}", file=sys.stderr)
                code = int(ExitCode.CONFIGURATION)
                break
            try:
                measured = measure(duration, bag_dir, name)
            except RunError as exc:
                print(f"pmeds-ros bench long: the {duration:g} s run failed: {exc}", file=sys.stderr)
                code = int(ExitCode.FAILED)
                break
            finally:
                if keep is None:  # one bag on disk at a time
                    for folder in (bag_dir / name, run_files(bag_dir / name)):
                        shutil.rmtree(folder, ignore_errors=True)
            runs.append(measured)
            print("\n".join(run_lines(measured, keep is not None)), flush=True)
    if runs:
        print("\n".join(table(runs)))
        print("\n".join(goals(runs)))
    return code
