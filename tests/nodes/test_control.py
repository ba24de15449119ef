"""External controllers and a rig that fails safely, in real processes: the example
controller, a controller that does not import pmeds_ros, bad commands, a late command,
killed and hung nodes, isolation of simultaneous runs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.bagio import read_messages, state_history
from pmeds_ros.config import DEFAULT_SCENARIO, load_scenario
from pmeds_ros.physics.control import skyhook
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.monolithic import simulate
from tests.conftest import cli, node_pid, node_pids, start_run, wait_for_step

pytestmark = pytest.mark.graph  # real node processes: the slow tier

EXTERNAL = Path(__file__).parent.parent / "clients" / "external_skyhook.py"
# the controller tests exchange every step: the per-step mode is the one for 1 kHz controllers
SHORT = ["run.duration=0.5", "run.settle_time=0.1", "run.coupling_steps=1"]
GAIN = 2000.0  # N s/m


@contextmanager
def external_controller(domain: int, *extra: str) -> Iterator[subprocess.Popen[str]]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    process = subprocess.Popen(
        [sys.executable, str(EXTERNAL), repr(GAIN), *extra], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        yield process
    finally:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()


def states(bag: Path) -> np.ndarray:
    return state_history(m for _, _, m in read_messages(bag, ["/pmeds/vehicle_state"])).position


@pytest.fixture(scope="module")
def skyhook_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("skyhook")
    result = cli("run", *SHORT, "--start-skyhook", repr(GAIN), "--bag-dir", str(folder), "--name", "sky", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "sky"


def test_example_controller_closes_the_loop_in_lockstep_and_lowers_the_magnet_rms(skyhook_bag: Path) -> None:
    scenario, _ = load_scenario(DEFAULT_SCENARIO, SHORT)
    tables = load_tables(scenario.electromagnetics)
    reference = simulate(
        scenario, tables, command=lambda k, q, qd: skyhook(np.array([qd[1]]), GAIN)
    )  # the magnet's velocity: the unit's height map is [0, 1]
    np.testing.assert_array_equal(states(skyhook_bag), reference.position)  # deterministic lockstep
    config = next(m for _, _, m in read_messages(skyhook_bag, ["/pmeds/run_config"]))
    assert config.controller_lockstep
    commands = [m for _, _, m in read_messages(skyhook_bag, ["/pmeds/control_command"])]
    assert len(commands) == scenario.run.n_steps + 1
    passive = simulate(scenario, tables).metrics()
    controlled = reference.metrics()
    assert controlled["magnet"].rms_vertical_acceleration < 0.9 * passive["magnet"].rms_vertical_acceleration


def run_with_external(
    tmp_path: Path, name: str, *extra: str, overrides: tuple[str, ...] = ()
) -> subprocess.CompletedProcess[str]:
    run, domain = start_run(
        *SHORT, *overrides, "--controller", "lockstep", "--bag-dir", str(tmp_path), "--name", name
    )  # the lockstep run waits for the controller
    with external_controller(domain, *extra):
        out, err = run.communicate(timeout=300)
    return subprocess.CompletedProcess(run.args, run.returncode, out, err)


def test_a_controller_that_does_not_import_pmeds_ros_closes_the_loop(skyhook_bag: Path, tmp_path: Path) -> None:
    source = EXTERNAL.read_text()
    assert "pmeds_ros" not in source.replace("not pmeds_ros", "")  # only the documented topics and messages
    result = run_with_external(tmp_path, "external")
    assert result.returncode == 0, result.stdout + result.stderr
    np.testing.assert_array_equal(states(tmp_path / "external"), states(skyhook_bag))  # the same law, the same run


def test_bad_commands_are_rejected_counted_and_never_integrated(skyhook_bag: Path, tmp_path: Path) -> None:
    result = run_with_external(tmp_path, "bad", "--bad-first")
    assert result.returncode == 0, result.stdout + result.stderr
    bag = tmp_path / "bad"
    status = [m for _, _, m in read_messages(bag, ["/pmeds/run_status"])]
    n_blocks = load_scenario(DEFAULT_SCENARIO, SHORT)[0].run.n_steps + 1
    assert status[-1].rejected_commands == n_blocks  # one NaN, inf, too-large or wrong-sized command per block
    position = states(bag)
    assert np.all(np.isfinite(position))
    np.testing.assert_array_equal(position, states(skyhook_bag))  # only the good commands acted


def test_a_late_command_stops_the_lockstep_run_with_a_clear_error(tmp_path: Path) -> None:
    started = time.monotonic()
    result = run_with_external(tmp_path, "late", "--stop-after", "50", overrides=("run.command_timeout=2.0",))
    assert result.returncode == 1
    assert "node dynamics stopped with exit status 4" in result.stdout
    assert "no valid /pmeds/control_command for step 50 within run.command_timeout (2 s)" in result.stdout
    assert time.monotonic() - started < 300  # the 2 s timeout, and the start, on a loaded machine
    assert len(states(tmp_path / "late")) == 50  # the bag holds every step before the fault


@pytest.mark.parametrize(
    "node,module",
    [
        ("forces", "pmeds_ros.nodes.force_node"),
        ("track", "pmeds_ros.nodes.track_node"),
        ("metrics", "pmeds_ros.nodes.metrics_node"),
        ("dynamics", "pmeds_ros.nodes.dynamics_node"),
        ("recorder", "pmeds_ros.nodes.recorder_node"),
    ],
)
def test_killing_any_node_stops_the_rest_quickly_and_names_it(tmp_path: Path, node: str, module: str) -> None:
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path))
    try:
        wait_for_step(domain, run, 300)
        os.kill(node_pid(domain, module), signal.SIGKILL)
        killed = time.monotonic()
        out, err = run.communicate(timeout=60)
        stopped = time.monotonic() - killed
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 1, out + err
    assert f"node {node} stopped with signal 9" in out
    assert stopped < 15.0, f"took {stopped:.2f} s"  # under 2 s on an idle machine; generous for a loaded one
    assert node_pids(domain, "pmeds_ros.nodes.") == []  # nothing of the run is left
    if node != "recorder":  # the recorder closes the bag; killed with SIGKILL, it cannot
        bag = next(p for p in tmp_path.iterdir() if p.is_dir() and p.suffix != ".run")
        assert len(states(bag)) >= 200  # readable up to the fault (status reached step 300)


def test_a_hung_node_leads_to_a_timeout_that_says_what_is_missing(tmp_path: Path) -> None:
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--stall-timeout", "4", "--bag-dir", str(tmp_path))
    try:
        wait_for_step(domain, run, 300)
        pid = node_pid(domain, "pmeds_ros.nodes.force_node")
        os.kill(pid, signal.SIGSTOP)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 1, out + err
    assert "no progress for 4 s" in out and "waits for /pmeds/magnet_forces" in out and "(from forces)" in out


def test_a_paused_scene_node_holds_the_run_and_the_timeout_names_it(tmp_path: Path) -> None:
    """The scene node is a flow-controlled consumer: paused (SIGSTOP), the dynamics stops
    within its credit and the stall names the scene, not the consumers in general."""
    args = ("--scene", "--stall-timeout", "4", "--bag-dir", str(tmp_path))
    run, domain = start_run("run.duration=9", "--rate", "0.5", *args)
    try:
        wait_for_step(domain, run, 300)
        os.kill(node_pid(domain, "pmeds_ros.nodes.scene_node"), signal.SIGSTOP)
        out, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 1, out + err
    assert "waits for /pmeds/consumer_progress" in out and "(from scene)" in out, out
    assert node_pids(domain, "pmeds_ros.nodes.") == []  # the stopped node too


def test_two_simultaneous_runs_do_not_see_each_other(tmp_path: Path) -> None:
    import rclpy
    from rclpy.node import Node

    started = [
        start_run("run.duration=9", "--rate", "0.2", "--bag-dir", str(tmp_path / key), "--name", key) for key in "ab"
    ]
    runs, domains = [run for run, _ in started], [domain for _, domain in started]
    try:
        assert domains[0] != domains[1]
        for domain in domains:
            context = rclpy.Context()
            rclpy.init(context=context, domain_id=domain)
            probe = Node("isolation_probe", context=context)
            try:
                deadline = time.monotonic() + 60
                while time.monotonic() < deadline and probe.count_publishers("/pmeds/vehicle_state") < 1:
                    time.sleep(0.2)
                time.sleep(1.0)  # discovery settles: a second graph would show up now
                assert probe.count_publishers("/pmeds/vehicle_state") == 1
                assert probe.get_node_names().count("dynamics") == 1
            finally:
                probe.destroy_node()
                rclpy.shutdown(context=context)
    finally:
        for run in runs:
            run.send_signal(signal.SIGINT)
        for run in runs:
            run.communicate(timeout=60)
    assert [r.returncode for r in runs] == [130, 130]
