"""The benchmarks' goals as data: the one evaluator (a figure at, below and above its
bound; a figure not measured, or measured in part) and each benchmark's table against the
figures that benchmark computes."""

from __future__ import annotations

from pathlib import Path

import pytest

from pmeds_ros.benchmarks import endurance, long_runs, teardown
from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, Verdict, evaluate, goal_lines
from pmeds_ros.benchmarks.long_runs import ORCHESTRATOR, LongRun
from pmeds_ros.commands import bench

AT_MOST = Goal("process <= 400 MB", "rss", 400.0, Direction.AT_MOST, unit="MB")
AT_LEAST = Goal("graph / bare chain >= 0.80", "ratio", 0.8, Direction.AT_LEAST, ratio_of="graph / bare chain")


# ---- the evaluator ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("goal", "value", "verdict"),
    [
        (AT_MOST, 399.9, Verdict.PASS),
        (AT_MOST, 400.0, Verdict.PASS),  # the bound itself meets the goal
        (AT_MOST, 400.1, Verdict.FAIL),
        (AT_LEAST, 0.79, Verdict.FAIL),
        (AT_LEAST, 0.8, Verdict.PASS),
        (AT_LEAST, 0.81, Verdict.PASS),
    ],
)
def test_a_figure_below_at_and_above_its_bound(goal: Goal, value: float, verdict: Verdict) -> None:
    result = evaluate(goal, {goal.figure: Figure(value)})
    assert result.verdict is verdict
    assert result.line.startswith(f"  {goal.label}: {verdict.value} (")


def test_the_printed_line_says_the_figure_with_its_unit_or_what_it_is_a_ratio_of() -> None:
    assert evaluate(AT_MOST, {"rss": Figure(251.94)}).line == "  process <= 400 MB: PASS (252 MB)"
    assert evaluate(AT_LEAST, {"ratio": Figure(0.409)}).line == (
        "  graph / bare chain >= 0.80: FAIL (0.409: graph / bare chain)"
    )
    noted = evaluate(AT_MOST, {"rss": Figure(251.9, "largest: track 251.9 MB in the 30 s run")})
    assert noted.line == "  process <= 400 MB: PASS (largest: track 251.9 MB in the 30 s run)"
    assert AT_MOST.bound_text == "<= 400 MB" and AT_LEAST.bound_text == ">= 0.8"


def test_a_figure_not_measured_is_what_its_goal_says() -> None:
    fails = Goal("every run finishes", "ended", 0, Direction.AT_MOST, if_missing=Verdict.FAIL)
    assert AT_MOST.if_missing is Verdict.NOT_APPLICABLE  # the default
    absent = evaluate(AT_MOST, {"other": Figure(1.0)})
    assert absent.verdict is Verdict.NOT_APPLICABLE and absent.line == "  process <= 400 MB: n/a (not measured)"
    assert evaluate(fails, {}).line == "  every run finishes: FAIL (not measured)"
    reason = evaluate(AT_MOST, {"rss": Figure(None, "needs two durations")})
    assert reason.verdict is Verdict.NOT_APPLICABLE and reason.line.endswith(": n/a (needs two durations)")
    assert evaluate(fails, {"ended": Figure(None, "no runs")}).line == "  every run finishes: FAIL (no runs)"


def test_a_figure_measured_in_part_fails_whatever_its_value() -> None:
    part = evaluate(AT_MOST, {"rss": Figure(100.0, "not reported: forces", incomplete=True)})
    assert part.verdict is Verdict.FAIL and part.line == "  process <= 400 MB: FAIL (not reported: forces)"
    nothing = evaluate(AT_MOST, {"rss": Figure(None, "not reported: forces", incomplete=True)})
    assert nothing.verdict is Verdict.FAIL  # not n/a, though that is the goal's verdict for a missing figure


def test_the_label_is_filled_from_the_figure_else_from_the_goal() -> None:
    goal = Goal(
        "at {second} within 20% of {first}",
        "growth",
        0.2,
        Direction.AT_MOST,
        placeholders={"second": "B", "first": "A"},
    )
    filled = evaluate(goal, {"growth": Figure(0.1, label_fields={"second": "600 s", "first": "60 s"})})
    assert filled.line.startswith("  at 600 s within 20% of 60 s: PASS")
    assert evaluate(goal, {}).line == "  at B within 20% of A: n/a (not measured)"
    assert goal_lines([goal, AT_MOST], {"rss": Figure(500.0)}, "goals here:") == [
        "goals here:",
        "  at B within 20% of A: n/a (not measured)",
        "  process <= 400 MB: FAIL (500 MB)",
    ]


# ---- each benchmark's table names figures that benchmark computes --------------------------


def _run(duration: float, rss: dict[str, int | None], stepping: float = 0.2) -> LongRun:
    return LongRun(duration, int(duration * 1000), rss, True, stepping, stepping + 5 / duration, 0, Path("bag"))


def _figures_of(table: tuple[Goal, ...]) -> set[str]:
    return {g.figure for g in table}


def test_long_runs_compute_every_figure_their_goals_read() -> None:
    rss: dict[str, int | None] = {"metrics": 150_000_000, ORCHESTRATOR: 160_000_000}
    one = long_runs.figures([_run(60, rss)])
    two = long_runs.figures([_run(60, rss), _run(600, rss, 0.22)])
    assert set(one) == set(two) == _figures_of(long_runs.GOALS)
    assert two["largest_peak_rss"].value == 160.0  # MB, the goal's unit
    assert two["peak_rss_growth"].value == 0.0
    assert two["stepping_spread"].value == pytest.approx(1.1)
    assert one["peak_rss_growth"].value is None and one["stepping_spread"].value is None


def test_long_runs_memory_goal_at_its_bound() -> None:
    at, above = (long_runs.goals([_run(60, {"track": v})])[1] for v in (400_000_000, 400_000_001))
    assert "every process <= 400 MB: PASS" in at and "every process <= 400 MB: FAIL" in above


def _endured(name: str, finished: bool) -> endurance.Endurance:
    event = "" if finished else "touchdown at 3.2 s"
    return endurance.Endurance(name, finished, event, 0.01, 0.03, "body", 1.0, 0.1, 5.0)


def test_endurance_computes_the_figure_its_goal_reads() -> None:
    ok = endurance.figures([_endured("a", True), _endured("b", True)], 600.0)
    assert set(ok) == _figures_of(endurance.GOALS)
    (goal,) = endurance.GOALS
    assert evaluate(goal, ok).line == "  every run finishes (no gap event ends it): PASS (2 of 2 runs finished 600 s)"
    ended = evaluate(goal, endurance.figures([_endured("a", True), _endured("b", False)], 600.0))
    assert ended.verdict is Verdict.FAIL and ended.line.endswith("FAIL (1 of 2 runs finished 600 s)")


def test_bench_forces_car_and_graph_compute_every_figure_their_goals_read() -> None:
    forces = bench.forces_figures(bench.FORCES_UNITS, 21.4e-6)
    assert set(forces) == _figures_of(bench.FORCES_GOALS)
    assert evaluate(bench.FORCES_GOALS[0], forces).line == (
        "  table call for 48 units at one forward speed <= 30 us: PASS (21.4 us per call)"
    )
    other = evaluate(bench.FORCES_GOALS[0], bench.forces_figures(10, 5e-6))
    assert other.verdict is Verdict.NOT_APPLICABLE  # the bound is for 48 units

    car = bench.car_figures([27.4, 27.7, 12.2], [7.21, 7.03, 7.20], [17.63, 17.82, 16.79])
    assert set(car) == _figures_of(bench.CAR_GOALS)
    assert car["monolithic_real_time_factor"].value == 27.4
    assert [evaluate(g, car).verdict for g in bench.CAR_GOALS] == [Verdict.FAIL, Verdict.FAIL, Verdict.FAIL]
    assert car["graph_over_monolithic"].value == pytest.approx(7.21 / 27.4)  # the median of each run's ratio

    runs = {"blocks": [9.22, 8.70, 9.85], "per step": [1.04, 1.07, 1.10]}
    bare = {"blocks": [16.7, 17.9, 20.2], "per step": [1.96, 2.06, 2.14]}
    graph = bench.graph_figures(runs, bare, [30.1, 28.0, 31.5])
    assert set(graph) == _figures_of(bench.GRAPH_GOALS)
    assert graph["blocks_over_monolithic"].value == pytest.approx(8.70 / 28.0)  # the median of each run's ratio
    without = bench.graph_figures(runs, bare)  # no monolithic runs: that goal is n/a
    assert evaluate(bench.GRAPH_GOALS[-1], without).verdict is Verdict.NOT_APPLICABLE
    assert graph["blocks_over_per_step"].value == 9.22 / 1.04  # the median of the ratios of each pair of runs


def test_teardown_computes_the_figure_its_goal_reads() -> None:
    (goal,) = teardown.GOALS
    quick = teardown.figures([{"metrics": 0.3, "recorder": 0.2}, {"metrics": 0.5, "recorder": 0.1}])
    assert set(quick) == _figures_of(teardown.GOALS) and quick["slowest_teardown"].value == 0.5
    assert evaluate(goal, quick).verdict is Verdict.PASS
    assert evaluate(goal, teardown.figures([{"metrics": 2.4}])).verdict is Verdict.FAIL
    assert evaluate(goal, teardown.figures([{"metrics": None, "recorder": 0.1}])).verdict is Verdict.FAIL
