"""The node graph in real processes: the CLI end to end, the bag, lockstep, equality with
the monolithic reference, bit-identical reruns, watching a live run."""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from pmeds_ros.bagio import state_history
from pmeds_ros.config import CONFIG_DIR, DEFAULT_SCENARIO, load_scenario
from pmeds_ros.interface.convert import unpack
from pmeds_ros.interface.lockstep import TrackBuffer
from pmeds_ros.interface.topics import NAMESPACE, RUN_CONFIG
from pmeds_ros.orchestrator import run_files
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.electromagnetics.magnet_forces import ForceSample
from pmeds_ros.physics.simulation.block_step import advance_block, block_rows, build_rig
from pmeds_ros.physics.simulation.monolithic import simulate
from pmeds_ros.physics.track.irregularity import UnitExcitation
from tests.conftest import by_topic, cli, get_parameter, raw_by_topic, set_parameter, start_run, stop

pytestmark = pytest.mark.graph  # real node processes: the slow tier

DURATION = 0.6  # s of simulated time per test run (600 steps)
OVERRIDES = [f"run.duration={DURATION}", "run.settle_time=0.1", "run.coupling_steps=1"]  # the per-step mode
CAR = CONFIG_DIR / "vehicle.yaml"
CAR_OVERRIDES = ["run.duration=1.2", "run.settle_time=0.2"]  # 120 blocks of 10 steps
DATA_TOPICS = [
    "/clock",
    "/pmeds/unit_kinematics",
    "/pmeds/track_excitation",
    "/pmeds/magnet_forces",
    "/pmeds/vehicle_state",
]


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Two runs of the same scenario (same run name, different folders) through the CLI."""
    out: dict[str, Any] = {}
    for key in ("a", "b"):
        folder = tmp_path_factory.mktemp(f"bags-{key}")
        result = cli("run", str(DEFAULT_SCENARIO), *OVERRIDES, "--bag-dir", str(folder), "--name", "same", "--quiet")
        out[key] = {"bag": folder / "same", "result": result}
    return out


@pytest.fixture(scope="module")
def car_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The full car (48 units, 93 DOF, 10 physics steps per exchange) through the CLI."""
    folder = tmp_path_factory.mktemp("bags-car")
    result = cli("run", str(CAR), *CAR_OVERRIDES, "--bag-dir", str(folder), "--name", "car", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    for name in ("body_front", "bogie1", "bogie4", "bogie8", "b1_fl", "units (max of 48)"):
        assert name in result.stdout
    return folder / "car"


def test_cli_run_succeeds_and_prints_the_ride_summary(bags: dict[str, Any]) -> None:
    result = bags["a"]["result"]
    assert result.returncode == 0, result.stdout + result.stderr
    assert "bag:" in result.stdout and "body" in result.stdout and "magnet" in result.stdout
    metadata = yaml.safe_load((bags["a"]["bag"] / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["version"] == 9 and metadata["storage_identifier"] == "mcap"


def test_bag_holds_every_topic_with_types_counts_and_stamps(bags: dict[str, Any]) -> None:
    n = round(DURATION / 0.001)
    with Reader(bags["a"]["bag"]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types["/pmeds/vehicle_state"] == "pmeds_msgs/msg/VehicleState"
    assert types["/clock"] == "rosgraph_msgs/msg/Clock"
    messages = by_topic(bags["a"]["bag"])
    for topic in DATA_TOPICS:
        if topic != "/pmeds/track_excitation":
            assert len(messages[topic]) == n + 1, topic
    for topic in DATA_TOPICS[1:]:
        steps = sorted({int(m.step) + i for m in messages[topic] for i in range(getattr(m, "rows", 1))})
        assert steps == list(range(n + 1)), topic
        for m in messages[topic]:
            assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == m.step * 1_000_000
    config = messages["/pmeds/run_config"][0]
    assert config.n_steps == n and list(config.dof_names) == ["body_z", "magnet_z"]
    resolved = yaml.safe_load(config.scenario)
    assert resolved["run"]["duration"] == DURATION and "array" in resolved["electromagnetics"]
    final = [m for m in messages["/pmeds/ride_metrics"] if m.final]
    assert len(final) == 1 and list(final[0].location) == ["body", "magnet"]
    assert messages["/pmeds/run_status"][-1].state == 2  # DONE


def test_the_scenario_and_node_logs_are_kept_beside_the_bag(bags: dict[str, Any]) -> None:
    files = run_files(bags["a"]["bag"])
    config = by_topic(bags["a"]["bag"], [RUN_CONFIG.path])[RUN_CONFIG.path][0]
    assert yaml.safe_load((files / "scenario.yaml").read_text()) == yaml.safe_load(config.scenario)
    assert {p.name for p in files.glob("*.log")} == {
        f"{n}.log" for n in ("recorder", "metrics", "track", "forces", "dynamics")
    }
    with Reader(bags["a"]["bag"]) as reader:
        count = sum(c.msgcount for c in reader.connections)
    assert f"recorder: wrote {count} messages" in (files / "recorder.log").read_text()


def check_lockstep(bag: Path, scenario_path: Path, overrides: list[str], starts: list[int]) -> None:
    """Forces of block start k come from the kinematics and the track of step k, and the
    states of the block from k are the integrator applied to the state at k, the forces of
    k and the track block of k; the block's last state leads to the next block's first."""
    messages = by_topic(bag)
    kin = {m.step: m for m in messages["/pmeds/unit_kinematics"]}
    track = TrackBuffer()
    for m in messages["/pmeds/track_excitation"]:
        track.add(m.step, unpack(UnitExcitation, m, rows=m.rows))
    forces = {m.step: m for m in messages["/pmeds/magnet_forces"]}
    states = {m.step: m for m in messages["/pmeds/vehicle_state"]}
    scenario, _ = load_scenario(scenario_path, overrides)
    s = build_rig(scenario, load_tables(scenario.electromagnetics))
    n, n_units, block = s.vehicle.n_dof, s.vehicle.n_units, scenario.run.coupling_steps
    assert sorted(states) == list(range(0, scenario.run.n_steps + 1, block))
    for k in starts:
        rows = track.rows(k, block_rows(k, block, scenario.run.n_steps))
        assert rows is not None and rows.vertical.shape[1] == n_units
        np.testing.assert_array_equal(np.array(forces[k].gap), np.array(kin[k].height) - rows.vertical[0])
        f = forces[k]
        sample = ForceSample(*(np.array(getattr(f, name)) for name in ForceSample.__dataclass_fields__))
        inputs = np.hstack([rows.vertical, rows.lateral, rows.lateral_velocity])
        x0 = np.concatenate([np.array(states[k].position)[:n], np.array(states[k].velocity)[:n]])
        got, acc, x_next = advance_block(s, x0, inputs, sample)
        np.testing.assert_array_equal(got[:, :n], np.array(states[k].position).reshape(-1, n))
        np.testing.assert_array_equal(acc, np.array(states[k].acceleration).reshape(-1, n))
        if k < scenario.run.n_steps:
            np.testing.assert_array_equal(x_next[:n], np.array(states[k + block].position)[:n])


def test_lockstep_each_step_uses_its_own_state_track_and_forces(bags: dict[str, Any]) -> None:
    check_lockstep(bags["a"]["bag"], DEFAULT_SCENARIO, OVERRIDES, [0, 1, 77, 99, 100, 300, round(DURATION / 0.001)])


def test_car_lockstep_by_blocks(car_bag: Path) -> None:
    check_lockstep(car_bag, CAR, CAR_OVERRIDES, [0, 10, 90, 100, 500, 1190, 1200])


def check_equals_monolithic(bag: Path, scenario_path: Path, overrides: list[str]) -> None:
    scenario, _ = load_scenario(scenario_path, overrides)
    reference = simulate(scenario, load_tables(scenario.electromagnetics))
    history = state_history(by_topic(bag)["/pmeds/vehicle_state"])
    assert list(history.steps) == list(range(scenario.run.n_steps + 1))
    np.testing.assert_allclose(history.position, reference.position, rtol=1e-9, atol=0)
    np.testing.assert_allclose(history.acceleration, reference.acceleration, rtol=1e-9, atol=0)
    np.testing.assert_allclose(history.gap, reference.gap, rtol=1e-9, atol=0)
    assert np.array_equal(history.position, reference.position)  # in fact bit for bit


def test_graph_equals_the_monolithic_reference(bags: dict[str, Any]) -> None:
    check_equals_monolithic(bags["a"]["bag"], DEFAULT_SCENARIO, OVERRIDES)


def test_car_graph_equals_the_monolithic_reference(car_bag: Path) -> None:
    check_equals_monolithic(car_bag, CAR, CAR_OVERRIDES)
    final = next(m for m in by_topic(car_bag)["/pmeds/ride_metrics"] if m.final)
    assert len(final.location) == 8 + 3 + 48  # bogies, car-body points, units
    assert np.all(np.isfinite(final.sperling_lateral))  # the car moves laterally


def test_rerun_gives_bit_identical_messages(bags: dict[str, Any]) -> None:
    a, b = raw_by_topic(bags["a"]["bag"]), raw_by_topic(bags["b"]["bag"])
    assert bags["b"]["result"].returncode == 0
    # run_status carries the wall-clock real-time factor; everything else must match
    for topic in [*DATA_TOPICS, "/pmeds/ride_metrics", "/pmeds/run_config"]:
        assert a[topic] == b[topic], topic


def test_bad_override_is_one_clear_error_and_starts_nothing(tmp_path: Path) -> None:
    result = cli("run", "run.sped=3", "--bag-dir", str(tmp_path))
    assert result.returncode == 2
    assert "override run.sped: unknown key run.sped" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_watch_a_live_run_with_topic_echo_and_parameters(tmp_path: Path) -> None:
    """A user watches a paced run: `pmeds-ros topic echo` shows live values, the node's
    parameters answer over ROS, and Ctrl-C (SIGINT) stops everything with a readable bag."""
    run, domain = start_run("run.duration=9", "--rate", "0.1", "--bag-dir", str(tmp_path), "--name", "live")
    try:
        echo = cli(
            "topic",
            "echo",
            "/pmeds/vehicle_state",
            "--domain-id",
            str(domain),
            "--count",
            "3",
            "--timeout",
            "60",
            timeout=120,
        )
        assert echo.returncode == 0, echo.stderr
        docs = [d for d in yaml.safe_load_all(echo.stdout) if d]
        rows = docs[0]["rows"]  # a block of steps per message (config/single_unit.yaml coupling_steps)
        assert len(docs) == 3 and rows == 10 and len(docs[0]["position"]) == 2 * rows
        assert docs[1]["step"] == docs[0]["step"] + rows
        listing = cli("topic", "list", "--domain-id", str(domain), timeout=60)
        assert "/pmeds/magnet_forces [pmeds_msgs/msg/MagnetForces]" in listing.stdout
        assert get_parameter(domain, f"{NAMESPACE}/forces", "expected_subscribers") == 2
        refused = set_parameter(domain, f"{NAMESPACE}/forces", "expected_subscribers", 5)
        assert not refused.successful and "read-only" in refused.reason, refused  # as `ros2 param set` sees it
    finally:
        out, err = stop(run)
    assert run.returncode == 130, out + err
    messages = by_topic(tmp_path / "live")  # readable after the interrupt
    assert len(messages["/pmeds/vehicle_state"]) > 3


def test_orchestrator_names_the_node_that_failed(tmp_path: Path) -> None:
    started = time.monotonic()
    bad = tmp_path / "scenario.yaml"
    data = yaml.safe_load(DEFAULT_SCENARIO.read_text())
    data["electromagnetics"] = str(DEFAULT_SCENARIO.parent / "electromagnetics.yaml")
    data["run"]["speed"] = 140.0  # trims; then make the track far too rough to stay levitated
    data["run"]["duration"] = 5.0
    data["track"]["vertical"] = "german_high_vertical"
    data["track"]["scale"] = 1.0
    bad.write_text(yaml.safe_dump(data))
    result = cli(
        "run", str(bad), "track.wavelength_min=0.2", "track.sample_spacing=0.05", "--bag-dir", str(tmp_path),
        "--name", "bad",
    )  # fmt: skip
    assert result.returncode == 1
    # the dynamics checks every step's gap, and the next block's first before its forces
    assert "node dynamics stopped with exit status 3" in result.stdout, result.stdout
    log = run_files(tmp_path / "bad") / "dynamics.log"
    assert f"(whole log: {log})" in result.stdout
    text = log.read_text()  # the node's fatal message, kept after the run
    assert re.search(r"(touchdown|lift-off) of magnet unit unit at step \d+: .* the mode that built up: ", text), text
    assert "outside the force table" not in result.stdout + text
    assert time.monotonic() - started < 600  # generous: a loaded machine
