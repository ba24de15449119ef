"""`pmeds-ros bench endurance`: every sweep case and both default scenarios for a long
simulated time (600 s by default) in the monolithic runner, which gives the graph's
numbers (tests/nodes/test_graph.py). For each run: whether it finished or which gap event ended
it, the smallest and largest gap against the limits, the body's W and r.m.s., and the
wall time. Then its goal (GOALS): exit status 0 if it passes (every run finished), 1
otherwise."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pmeds_ros.analysis.sweep import load_sweep, sweep_runs
from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, Verdict, evaluate
from pmeds_ros.config import CONFIG_DIR, DEFAULT_SCENARIO, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.ride.streaming import RideAccumulator
from pmeds_ros.physics.simulation.gap_events import GapEventError
from pmeds_ros.physics.simulation.monolithic import prepare, run_blocks
from pmeds_ros.physics.vehicles.vehicle import Part, select_points

DEFAULT_SPEEDS = (50.0, 80.0, 110.0)  # m/s, for the default scenarios

GOALS = (
    Goal(
        label="every run finishes (no gap event ends it)",
        figure="runs_ended",
        bound=0,
        direction=Direction.AT_MOST,
        unit="runs ended",
        if_missing=Verdict.FAIL,
    ),
)


@dataclass(frozen=True)
class Endurance:
    name: str
    finished: bool
    event: str  # the gap event's message, "" if the run finished
    min_gap: float  # m, over every unit and step
    max_gap: float  # m
    body: str  # the measuring point reported
    sperling: float  # W of `body`
    rms: float  # m/s^2 of `body`
    wall: float  # s


def endure(name: str, scenario_path: Path, overrides: list[str]) -> Endurance:
    """One run to its end (or its gap event), streamed: memory does not grow with it. The
    point reported is the car body's centre (by role: `body_centre` of the car, the small
    rigs' `body`)."""
    scenario, _ = load_scenario(scenario_path, overrides)
    tables = load_tables(scenario.electromagnetics)
    started = time.perf_counter()
    prepared = prepare(scenario, tables)
    vehicle, run = prepared[0].vehicle, scenario.run
    n = vehicle.n_dof
    body = select_points(vehicle.measuring_points, Part.CAR_BODY, place="centre")[0]
    ride = RideAccumulator(vehicle.measuring_points, run.time_step, run.settle_time, n)
    low, high, event = np.inf, -np.inf, ""
    try:
        for b in run_blocks(scenario, tables, prepared=prepared):
            ride.add(b.first, b.states[:, :n], b.acceleration)
            low, high = min(low, float(b.gap.min())), max(high, float(b.gap.max()))
    except GapEventError as exc:
        event = str(exc)
    wall = time.perf_counter() - started
    if event:
        return Endurance(name, False, event, low, high, body, float("nan"), float("nan"), wall)
    m = ride.metrics()[body]
    return Endurance(name, True, "", low, high, body, m.sperling_vertical, m.rms_vertical_acceleration, wall)


def figures(runs: Sequence[Endurance], duration: float) -> dict[str, Figure]:
    """The figure GOALS read: how many of `runs` (of `duration` s each) a gap event ended."""
    finished = sum(e.finished for e in runs)
    return {
        "runs_ended": Figure(float(len(runs) - finished), f"{finished} of {len(runs)} runs finished {duration:g} s")
    }


def bench_endurance(duration: float, sweep: Path, machine: str) -> int:
    spec, scenario = load_sweep(sweep)
    cases: list[tuple[str, Path, list[str]]] = []
    for speed in DEFAULT_SPEEDS:
        over = [f"run.duration={duration!r}", f"run.speed={speed!r}"]
        cases.append((f"default single unit v{speed:g}", DEFAULT_SCENARIO, over))
        cases.append((f"unit share v{speed:g}", CONFIG_DIR / "unit_share.yaml", over))
        cases.append((f"default car v{speed:g}", CONFIG_DIR / "vehicle.yaml", over))
    for r in sweep_runs(spec, scenario):
        over = [*r.overrides, f"run.duration={duration!r}"]
        cases.append((f"sweep {r.name}", r.scenario, over))
    limits = load_scenario(DEFAULT_SCENARIO)[0].limits
    print(f"machine: {machine}")
    print(
        f"{len(cases)} runs of {duration:g} s (monolithic): the default scenarios and the unit share at "
        f"{', '.join(f'{v:g}' for v in DEFAULT_SPEEDS)} m/s and every case of {sweep}; gap limits "
        f"{limits.touchdown_gap * 1e3:g} / {limits.liftoff_gap * 1e3:g} mm"
    )
    print(f"{'run':40} {'result':>8} {'gap min mm':>10} {'gap max mm':>10} {'W':>6} {'RMS':>7} {'wall s':>7}")
    runs = []
    for name, path, over in cases:
        e = endure(name, path, over)
        runs.append(e)
        print(
            f"{e.name:40} {'finished' if e.finished else 'ENDED':>8} {e.min_gap * 1e3:10.2f} {e.max_gap * 1e3:10.2f} "
            f"{e.sperling:6.3f} {e.rms:7.4f} {e.wall:7.1f}",
            flush=True,
        )
        if e.event:
            print(f"    {e.event}")
    results = [evaluate(goal, figures(runs, duration)) for goal in GOALS]
    print("\n".join(["goals:", *(r.line for r in results)]))
    return 0 if all(r.verdict is Verdict.PASS for r in results) else 1
