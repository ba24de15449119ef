"""The ride summary `run` prints, chosen by the points' roles: the car's and the single
unit's rows as they have always been, and the unit share's bogie (which name-prefix
matching once hid)."""

from __future__ import annotations

import pytest

from pmeds_ros.analysis.summary import summary
from pmeds_ros.config import CONFIG_DIR, DEFAULT_SCENARIO, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS
from pmeds_ros.physics.simulation.block_step import build_vehicle

CAR_ROWS = ["body_front", "body_centre", "body_rear", "bogie1", "bogie4", "bogie8", "b1_fl", "b4_fl", "b8_fl",
            "units (max of 48)"]  # fmt: skip


def rows(path: str) -> list[str]:
    """The location column of the summary of a run of `path` (every metric 0.5, one unit 2.0)."""
    scenario, _ = load_scenario(CONFIG_DIR / path)
    points = build_vehicle(scenario, load_tables(scenario.electromagnetics)).measuring_points
    metrics = {name: dict.fromkeys(METRIC_FIELDS, 0.5) for name in points}
    lines = summary(metrics, points).splitlines()
    assert lines[0].startswith("location") and lines[-1].startswith("(accelerations in m/s^2")
    return [line[:18].rstrip() for line in lines[1:-1]]


@pytest.mark.parametrize(
    ("path", "expected"),
    [
        ("vehicle.yaml", CAR_ROWS),
        (DEFAULT_SCENARIO.name, ["body", "magnet"]),
        ("unit_share.yaml", ["body", "bogie", "magnet"]),
    ],
)
def test_the_summary_shows_each_models_points_in_order(path: str, expected: list[str]) -> None:
    assert rows(path) == expected


def test_the_car_summary_shows_the_worst_unit() -> None:
    scenario, _ = load_scenario(CONFIG_DIR / "vehicle.yaml")
    points = build_vehicle(scenario, load_tables(scenario.electromagnetics)).measuring_points
    metrics = {name: dict.fromkeys(METRIC_FIELDS, 0.5) for name in points}
    metrics["b6_mr"]["sperling_vertical"] = 2.0  # a unit not shown by itself
    worst = next(line for line in summary(metrics, points).splitlines() if line.startswith("units"))
    assert worst.split()[4] == "2.000"
