"""A warm graph (`orchestrator.Graph`) runs case after case through one set of node
processes, and each case is still a complete, separate run: equal, message for message in
canonical CDR, to the same case run cold with `pmeds-ros run`, whatever case came before
(another vehicle, a gap event, a run whose node was killed). Its nodes are ROS 2 managed
nodes, as ROS tools see them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pmeds_ros.bagio import bag_problem
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.interface.topics import RUN_STATUS
from pmeds_ros.orchestrator import Graph, RunError, RunOptions, run_files
from tests.conftest import cli, start_run
from tests.orchestrator.test_faults import canonical_messages

pytestmark = pytest.mark.graph  # real node processes: the slow tier

UNIT = CONFIG_DIR / "single_unit.yaml"
CAR = CONFIG_DIR / "vehicle.yaml"
SHORT = ["run.duration=2", "run.settle_time=0.5"]
CAR_SHORT = ["run.duration=0.5", "run.settle_time=0.1", "run.speed=110"]
GAP_EVENT = [*SHORT, "limits.touchdown_gap=0.0188"]  # a touchdown limit just below the trim gap


def warm_case(graph: Graph, file: Path, overrides: list[str], folder: Path, name: str) -> Path:
    scenario, resolved = load_scenario(file, overrides)
    graph.run(scenario, resolved, RunOptions(bag_dir=folder, name=name, quiet=True))
    return folder / name


def cold_case(file: Path, overrides: list[str], folder: Path, name: str) -> Path:
    result = cli("run", str(file), *overrides, "--bag-dir", str(folder), "--name", name, "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / name


def assert_same_run(bag: Path, reference: Path) -> None:
    """Every topic's messages and log times equal (run_status aside: it carries the
    wall-clock real-time factor), and both bags complete."""
    assert bag_problem(bag) is None and bag_problem(reference) is None
    got, expected = canonical_messages(bag), canonical_messages(reference)
    assert set(got) == set(expected)
    for topic in expected:
        if topic != RUN_STATUS.path:
            assert got[topic] == expected[topic], topic
    assert [t for t, _ in got[RUN_STATUS.path]] == [t for t, _ in expected[RUN_STATUS.path]]


def pids(graph: Graph) -> dict[str, int]:
    return {n.name: n.process.pid for n in graph.nodes}


def test_cases_of_a_warm_graph_equal_the_same_cases_run_cold(tmp_path: Path) -> None:
    """The full car, then the single unit twice (other seeds), through the same five
    processes: each case equals its cold run, and nothing of the car's case is left."""
    with Graph() as graph:
        car = warm_case(graph, CAR, CAR_SHORT, tmp_path / "warm", "car")
        first = pids(graph)
        unit = warm_case(graph, UNIT, [*SHORT, "run.seed=5"], tmp_path / "warm", "unit")
        again = warm_case(graph, UNIT, [*SHORT, "run.seed=6"], tmp_path / "warm", "again")
        assert pids(graph) == first and graph.started == 1  # no process started again
        for name in first:
            assert (run_files(again) / f"{name}.log").exists()  # every case keeps its own logs
    assert_same_run(car, cold_case(CAR, CAR_SHORT, tmp_path / "cold", "car"))
    assert_same_run(unit, cold_case(UNIT, [*SHORT, "run.seed=5"], tmp_path / "cold", "unit"))
    assert_same_run(again, cold_case(UNIT, [*SHORT, "run.seed=6"], tmp_path / "cold", "again"))


def test_after_a_gap_event_or_a_killed_node_the_next_case_equals_its_cold_run(tmp_path: Path) -> None:
    """A case that fails (a gap event; a node SIGKILLed mid-case) fails as a cold run
    does, and the graph starts new processes for the next case, which equals its cold run."""
    with Graph() as graph:
        with pytest.raises(RunError, match="gap"):
            warm_case(graph, UNIT, GAP_EVENT, tmp_path / "warm", "gap")
        after_gap = warm_case(graph, UNIT, SHORT, tmp_path / "warm", "after-gap")
        assert graph.started == 2
        forces = next(n for n in graph.nodes if n.name == "forces").process

        def kill_soon() -> None:
            time.sleep(1.0)
            os.kill(forces.pid, signal.SIGKILL)

        killer = threading.Thread(target=kill_soon)
        killer.start()
        with pytest.raises(RunError, match="forces"):
            warm_case(graph, UNIT, ["run.duration=60", "run.settle_time=0.5"], tmp_path / "warm", "killed")
        killer.join()
        assert bag_problem(tmp_path / "warm" / "killed") is not None  # never counted as complete
        after_kill = warm_case(graph, UNIT, SHORT, tmp_path / "warm", "after-kill")
        assert graph.started == 3
    assert_same_run(after_gap, cold_case(UNIT, SHORT, tmp_path / "cold", "after-gap"))
    assert_same_run(after_kill, cold_case(UNIT, SHORT, tmp_path / "cold", "after-kill"))


LIFECYCLE_PROBE = """
import sys, time, rclpy
from lifecycle_msgs.msg import Transition, TransitionEvent
from lifecycle_msgs.srv import ChangeState, GetState
rclpy.init()
node = rclpy.create_node("lifecycle_probe")
events = []
node.create_subscription(TransitionEvent, "/pmeds/dynamics/transition_event", events.append, 10)
get = node.create_client(GetState, "/pmeds/dynamics/get_state")
change = node.create_client(ChangeState, "/pmeds/dynamics/change_state")

def call(client, request):
    if not client.wait_for_service(timeout_sec=1.0):
        return None
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=5.0)
    return future.result()

deadline = time.monotonic() + 60
state = ""
while time.monotonic() < deadline and state != "active":
    answer = call(get, GetState.Request())
    state = answer.current_state.label if answer is not None else ""
print("state", state, flush=True)
if sys.argv[1] == "deactivate":
    answer = call(change, ChangeState.Request(transition=Transition(id=Transition.TRANSITION_DEACTIVATE)))
    print("answered", answer is not None and answer.success, flush=True)
else:
    while time.monotonic() < deadline and "unconfigured" not in [e.goal_state.label for e in events]:
        rclpy.spin_once(node, timeout_sec=0.1)
    print("events", " ".join(e.goal_state.label for e in events), flush=True)
"""


def probe(domain: int, action: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return subprocess.run(
        [sys.executable, "-c", LIFECYCLE_PROBE, action],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )


def test_the_nodes_are_managed_nodes_as_ros_tools_see_them(tmp_path: Path) -> None:
    """While a paced run steps, the dynamics answers lifecycle_msgs' get_state with
    `active`; as the run ends it deactivates and cleans up, and says so on ~/transition_event."""
    run, domain = start_run(*SHORT, "--rate", "0.25", "--bag-dir", str(tmp_path), "--name", "paced")
    try:
        seen = probe(domain, "watch")
        out, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, out + err
    assert "state active" in seen.stdout.splitlines(), seen.stdout + seen.stderr
    events = next(line for line in seen.stdout.splitlines() if line.startswith("events")).split()[1:]
    assert events[-4:] == ["deactivating", "inactive", "cleaningup", "unconfigured"], seen.stdout


def test_a_lifecycle_transition_another_client_requests_mid_run_fails_the_run_named(tmp_path: Path) -> None:
    """`ros2 lifecycle set /pmeds/dynamics deactivate` during a run: the run fails and says
    why, and its bag is never counted as complete."""
    run, domain = start_run(*SHORT, "--rate", "0.25", "--bag-dir", str(tmp_path), "--name", "paced")
    try:
        seen = probe(domain, "deactivate")
        out, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
    assert "state active" in seen.stdout.splitlines(), seen.stdout + seen.stderr
    assert run.returncode == 1, out + err
    assert "another ROS client requested the lifecycle transition deactivate during the run" in out + err
    assert bag_problem(tmp_path / "paced") is not None
