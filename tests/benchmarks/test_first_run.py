"""`pmeds-ros bench first-run`'s goals against the figures it computes."""

from __future__ import annotations

from pmeds_ros.benchmarks import first_run
from pmeds_ros.benchmarks.goals import Verdict, evaluate
from tests.benchmarks.test_goals import _figures_of


def test_first_run_computes_every_figure_its_goals_read() -> None:
    ratio, memory = first_run.GOALS
    shipped = first_run.figures(first=21.0, warm=20.0, build_mb=380.0, build_s=70.0)
    assert set(shipped) == _figures_of(first_run.GOALS)
    assert evaluate(ratio, shipped).line == (
        "  first run (empty table cache) <= 2 x the same run warm: PASS (1.05: 21.0 s / 20.0 s)"
    )
    assert evaluate(memory, shipped).verdict is Verdict.PASS
    built = first_run.figures(first=130.0, warm=20.0, build_mb=2070.0, build_s=110.0)  # a silent 2 GB build
    assert evaluate(ratio, built).verdict is Verdict.FAIL and evaluate(memory, built).verdict is Verdict.FAIL
    assert evaluate(memory, built).line.endswith("(2070 MB, built in 110 s)")
