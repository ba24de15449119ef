"""Every measuring point of each vehicle model says what it is (`PointRole`): its part,
where it is along the vehicle, its bogie and unit numbers and its directions, checked
against the model's own geometry and maps; consumers select points by these roles."""

from __future__ import annotations

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, DEFAULT_SCENARIO, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import Part, Vehicle, select_points, shown_units, spread


def vehicle(path: str, damped: bool) -> Vehicle:
    scenario, _ = load_scenario(CONFIG_DIR / path, [f"vehicle.damped={str(damped).lower()}"])
    return build_vehicle(scenario, load_tables(scenario.electromagnetics))


@pytest.mark.parametrize("damped", [True, False])
def test_every_point_of_the_car_has_its_role(damped: bool) -> None:
    car = vehicle("vehicle.yaml", damped)
    points = car.measuring_points
    assert select_points(points, Part.CAR_BODY) == ["body_front", "body_centre", "body_rear"]
    assert [points[p].role.place for p in select_points(points, Part.CAR_BODY)] == ["front", "centre", "rear"]
    assert [points[p].role.x for p in select_points(points, Part.CAR_BODY)] == [10.5, 0.0, -10.5]
    bogies = select_points(points, Part.BOGIE)
    assert bogies == [f"bogie{b}" for b in range(1, 9)]
    assert [points[b].role.bogie for b in bogies] == list(range(1, 9))
    assert [points[b].role.x for b in bogies] == [10.5 - 3.0 * b for b in range(8)]  # front first, 3 m apart
    units = select_points(points, Part.MAGNET_UNIT)
    assert len(units) == 48
    for name in units:
        role = points[name].role
        assert role.unit is not None and car.unit_names[role.unit] == name
        assert name.startswith(f"b{role.bogie}_")
        assert role.x == car.unit_positions[role.unit] and role.y == car.unit_lateral_positions[role.unit]
        assert np.array_equal(points[name].vertical, car.height_map[role.unit])  # the unit's own height row
    assert len(points) == 3 + 8 + 48
    for p in points.values():  # every point of the car measures both directions: its lateral row moves
        assert p.role.directions == ("vertical", "lateral") and np.any(p.lateral != 0)
    assert spread([b for b in range(1, 9)]) == (1, 4, 8)
    assert shown_units(points) == ["b1_fl", "b4_fl", "b8_fl"]


@pytest.mark.parametrize("path", [DEFAULT_SCENARIO.name, "unit_share.yaml"])
@pytest.mark.parametrize("damped", [True, False])
def test_every_point_of_the_small_rigs_has_its_role(path: str, damped: bool) -> None:
    rig = vehicle(path, damped)
    points = rig.measuring_points
    expected = {"body": Part.CAR_BODY, "magnet": Part.MAGNET_UNIT}
    if path == "unit_share.yaml":
        expected["bogie"] = Part.BOGIE
    assert {name: p.role.part for name, p in points.items()} == expected
    assert points["body"].role.place == "centre"
    assert points["magnet"].role.unit == 0 and rig.unit_names == ("unit",)
    for p in points.values():  # heave only: vertical, no bogie number (there is one of each)
        assert p.role.directions == ("vertical",) and not np.any(p.lateral)
        assert p.role.bogie is None and p.role.x == 0.0
    assert np.array_equal(points["magnet"].vertical, rig.height_map[0])
    assert select_points(points, Part.BOGIE, bogies=spread([])) == (["bogie"] if "bogie" in points else [])
