"""The rig as RViz / Foxglove see it: boxes at the simulated poses in
`world`, whose rotations move the car body's floor points as the model's own point
Jacobians do; and, through the graph, `run --scene` recording markers at 30 Hz and the
car-body accelerations every step, equal to what vehicle_state implies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from scipy.spatial.transform import Rotation

from pmeds_ros.bagio import state_history
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.interface.scene import quaternion, scene_boxes
from pmeds_ros.interface.topics import FRAME
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import Vehicle
from tests.conftest import by_topic, cli

CAR = CONFIG_DIR / "vehicle.yaml"
UNIT_BOX = np.array([0.24, 0.24, 0.07])


@pytest.fixture(scope="module")
def car() -> tuple[Any, Vehicle]:
    scenario, _ = load_scenario(CAR)
    return scenario, build_vehicle(scenario, load_tables(scenario.electromagnetics))


def test_quaternion_is_scipys_roll_pitch_yaw() -> None:
    rng = np.random.default_rng(3)
    for roll, pitch, yaw in rng.uniform(-1.0, 1.0, (20, 3)):
        want = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_quat()  # extrinsic x, y, z: REP 103's rpy
        got = quaternion(roll, pitch, yaw)
        assert np.allclose(got, want) or np.allclose(got, -want)


def test_the_shown_rotation_moves_the_floor_points_as_the_model_does(car: tuple[Any, Vehicle]) -> None:
    """For a small random q, the car body's box turned by its shown rotation carries each
    floor measuring point (r from the body's centre) to centre + e * (its vertical and
    lateral rows @ q): the display's signs are the model's (REP 103)."""
    scenario, vehicle = car
    spec = scenario.vehicle
    e, travel = 20.0, 123.0
    q = np.random.default_rng(1).normal(0.0, 1e-7, vehicle.n_dof)
    boxes = {b.name: b for b in scene_boxes(vehicle, q, travel, e, UNIT_BOX)}
    body = boxes["body"]
    turn = Rotation.from_quat(body.orientation)
    for label, x in zip(("front", "centre", "rear"), spec.body_points, strict=True):
        r = np.array([x, 0.0, spec.floor_height - spec.body.cg_height])
        shown = body.position + turn.apply(r)
        point = vehicle.measuring_points[f"body_{label}"]
        at_trim = np.array([travel + x, 0.0, spec.floor_height])
        want = at_trim + e * np.array([0.0, point.lateral @ q, point.vertical @ q])
        # y and z: the measuring points carry no longitudinal row (x moves by rz * pitch)
        assert np.allclose(shown[1:], want[1:], atol=1e-10, rtol=0.0), label
    # the units: at their positions, standing on their exaggerated heights above the plate
    for u, name in enumerate(vehicle.unit_names):
        z = vehicle.trim_heights[u] + e * (vehicle.height_map[u] @ q) + UNIT_BOX[2] / 2
        assert boxes[name].position == pytest.approx([vehicle.unit_positions[u] + travel, boxes[name].position[1], z])
    assert len(boxes) == 1 + 1 + 8 + 48  # guideway, body, bogies, units


@pytest.mark.graph
def test_run_with_scene_records_markers_and_accelerations(tmp_path: Path, car: tuple[Any, Vehicle]) -> None:
    scenario, vehicle = car
    result = cli(
        "run", str(CAR), "run.duration=0.6", "run.settle_time=0.1", "--scene", "--exaggeration", "50",
        "--bag-dir", str(tmp_path), "--name", "scene", "--quiet",
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    messages = by_topic(tmp_path / "scene")
    with Reader(tmp_path / "scene") as reader:  # log times: the markers' own stamps
        marker_log = [t for c, t, _ in reader.messages() if c.topic == "/pmeds/markers"]
    assert marker_log == [k * 1_000_000 for k in range(0, 601, 33)]
    history = state_history(messages["/pmeds/vehicle_state"])
    h_ns, every = 1_000_000, 33  # 1 ms steps, 30 Hz
    markers = messages["/pmeds/markers"]
    assert [int(m.markers[0].header.stamp.nanosec) // h_ns for m in markers] == list(range(0, 601, every))
    unit_box = np.array([0.24, 0.24, 0.07])
    for array in markers[::5]:
        k = array.markers[0].header.stamp.nanosec // h_ns
        want = scene_boxes(vehicle, history.position[k], scenario.run.speed * k * 1e-3, 50.0, unit_box)
        assert [m.ns for m in array.markers] == [b.name for b in want]
        for m, b in zip(array.markers, want, strict=True):
            assert m.header.frame_id == FRAME and m.type == 1  # CUBE
            p, o = m.pose.position, m.pose.orientation
            assert [p.x, p.y, p.z] == pytest.approx(b.position, abs=1e-12)
            assert [o.x, o.y, o.z, o.w] == pytest.approx(b.orientation, abs=1e-12)
    for label in ("front", "centre", "rear"):
        accel = messages[f"/pmeds/accel/body_{label}"]
        assert [m.header.stamp.nanosec // h_ns for m in accel] == list(range(601))
        point = vehicle.measuring_points[f"body_{label}"]
        assert [m.accel.linear.z for m in accel] == pytest.approx(history.acceleration @ point.vertical, abs=1e-15)
        assert [m.accel.linear.y for m in accel] == pytest.approx(history.acceleration @ point.lateral, abs=1e-15)
        assert all(m.header.frame_id == FRAME and m.accel.linear.x == 0.0 for m in accel)
