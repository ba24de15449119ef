"""A run believes only its own graph: a publisher outside the run plan on a topic the run
consumes (another run's replay, a hand-written node) stops the run, naming the topic and
the node, instead of a wrong number with exit status 0; and every command the dynamics
applied is in the bag, at log times that never go backwards, however briefly the
controller that sent it lived."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from pmeds_ros.bagio import bag_problem
from pmeds_ros.interface.plan import RunPlan
from pmeds_ros.interface.topics import (
    APPLIED_COMMAND,
    CONTROL_COMMAND,
    MAGNET_FORCES,
    RIDE_METRICS,
    RUN_STATUS,
    UNIT_KINEMATICS,
    Topic,
)
from pmeds_ros.orchestrator import domain_lock
from tests.conftest import by_topic, cli, raw_by_topic, start_run, wait_for_step

pytestmark = pytest.mark.graph  # real node processes: the slow tier

ROOT = Path(__file__).resolve().parents[2]
# 900 blocks at half real time: still running while a stranger starts after step 300
RUNNING = ["run.duration=9", "run.settle_time=1", "--rate", "0.5"]
FAKE = 0.123  # every metric the impostor publishes


def stranger(kind: str, node_name: str, wait_for: tuple[str, ...] = ()) -> None:
    """A node outside any run plan (run as `python -c` in a process of its own, domain from
    the environment): "final" publishes one latched final RideMetrics for step 999000 with
    every value FAKE and stays; "forces" and "kinematics" publish empty messages of that
    topic at 20 Hz; "commands" waits until the nodes `wait_for` subscribe and as many
    subscriptions have matched, publishes three commands with an empty header (100, 200,
    300 N), 0.3 s apart, and exits, like `ros2 topic pub -t 3`."""
    import rclpy
    from pmeds_msgs.msg import ControlCommand, MagnetForces, RideMetrics, UnitKinematics

    from pmeds_ros.nodes.base import qos_profile
    from pmeds_ros.physics.ride.metrics import METRIC_FIELDS

    rclpy.init()
    node = rclpy.create_node(node_name)
    topics: dict[str, tuple[Topic, type]] = {
        "final": (RIDE_METRICS, RideMetrics),
        "forces": (MAGNET_FORCES, MagnetForces),
        "kinematics": (UNIT_KINEMATICS, UnitKinematics),
        "commands": (CONTROL_COMMAND, ControlCommand),
    }
    topic, cls = topics[kind]
    pub = node.create_publisher(cls, topic.path, qos_profile(topic.qos))
    try:
        if kind == "final":
            msg = RideMetrics(final=True, step=999000, duration=99.0, location=["body", "magnet"])
            for name in METRIC_FIELDS:
                setattr(msg, name, [FAKE, FAKE])
            pub.publish(msg)
            rclpy.spin(node)
        elif kind == "commands":

            def there() -> bool:
                names = {i.node_name for i in node.get_subscriptions_info_by_topic(topic.path)}
                return set(wait_for) <= names and pub.get_subscription_count() >= len(wait_for)

            while not there():
                rclpy.spin_once(node, timeout_sec=0.05)
            time.sleep(0.3)  # the match the graph shows is made by now
            for force in (100.0, 200.0, 300.0):
                pub.publish(ControlCommand(force=[force]))
                time.sleep(0.3)
        else:
            while True:
                pub.publish(cls())
                rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


@contextmanager
def stranger_process(
    domain: int, kind: str, node_name: str, wait_for: tuple[str, ...] = ()
) -> Iterator[subprocess.Popen[str]]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    code = f"from tests.faults.test_foreign_publishers import stranger; stranger({kind!r}, {node_name!r}, {wait_for})"
    process = subprocess.Popen(
        [sys.executable, "-c", code], env=env, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        yield process
    finally:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()


def finish(run: subprocess.Popen[str], timeout: float = 300) -> str:
    try:
        out, err = run.communicate(timeout=timeout)
    finally:
        if run.poll() is None:
            run.kill()
    return out + err


def test_a_latched_final_metrics_impostor_fails_the_run_and_is_named(tmp_path: Path) -> None:
    """The impostor comes while the run goes (paced, so that a short run cannot end before the
    impostor's process is up: seen under load): its latched final report reaches the
    recorder as soon as it matches."""
    run, domain = start_run(*RUNNING, "--bag-dir", str(tmp_path), "--name", "a")
    with stranger_process(domain, "final", "impostor"):
        out = finish(run)
    assert run.returncode == 1, out
    assert f"{RIDE_METRICS.path} has a publisher that is not this run's: node /impostor" in out, out
    assert "0.123" not in out  # never its numbers
    assert bag_problem(tmp_path / "a") is not None  # never counted as a complete bag


SERVED_FIRST = """
import sys, time, rclpy
from pmeds_msgs.msg import RideMetrics
from pmeds_ros.interface.matching import ForeignPublisherError
from pmeds_ros.interface.topics import RIDE_METRICS
from pmeds_ros.nodes.base import RigNode, qos_profile
from pmeds_ros.nodes.runtime import FastLoop
rclpy.init(args=["--ros-args", "-p", f"run_plan:={sys.argv[1]}"])
node = RigNode("recorder")
taken = []
sub = node.subscribe(RIDE_METRICS, taken.append)
impostor = rclpy.create_node("impostor")
impostor.create_publisher(RideMetrics, RIDE_METRICS.path, qos_profile(RIDE_METRICS.qos)).publish(
    RideMetrics(final=True, step=999000)
)
loop = FastLoop(node, node.data_subscriptions(), events=node.data_events)
start = time.monotonic()
while sub.get_publisher_count() < 1 and time.monotonic() - start < 20:
    time.sleep(0.05)
time.sleep(1.0)  # the latched sample has arrived by now
for _ in range(20):
    loop.serve()  # the node's executor: parameters and timers, never the data
print("served", len(taken), flush=True)
try:
    while time.monotonic() - start < 30:
        loop.spin_once(0.05)
except ForeignPublisherError as error:
    print("failed", error, flush=True)
print("taken", len(taken), flush=True)
"""


def test_the_nodes_executor_never_takes_a_sample_before_the_loop_has_seen_its_publishers_match(
    tmp_path: Path,
) -> None:
    """A stranger's latched sample that is waiting when the node's executor serves timers
    and parameters (as during start-up) stays for the fast loop, which serves the match
    first: the node fails naming the stranger and never takes its sample."""
    plan = RunPlan((), (RIDE_METRICS,), (), {RIDE_METRICS.name: ("metrics",)})
    (tmp_path / "plan.yaml").write_text(plan.to_yaml())
    with domain_lock(None) as domain:
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
        result = subprocess.run(
            [sys.executable, "-c", SERVED_FIRST, str(tmp_path / "plan.yaml")],
            capture_output=True,
            text=True,
            env=env,
            timeout=120,
            check=False,
            cwd=ROOT,
        )
    lines = result.stdout.splitlines()
    assert lines[:1] == ["served 0"], result.stdout + result.stderr
    assert any(
        line.startswith("failed")
        and f"{RIDE_METRICS.path} has a publisher that is not this run's: node /impostor" in line
        for line in lines
    ), result.stdout + result.stderr
    assert lines[-1:] == ["taken 0"], result.stdout + result.stderr


@pytest.fixture(scope="module")
def other_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Another run's bag, with its own final ride metrics."""
    folder = tmp_path_factory.mktemp("other")
    result = cli("run", "run.duration=2", "run.settle_time=0.5", "run.seed=7", "--bag-dir", str(folder), "--name", "b")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "b"


def test_a_replay_of_another_runs_metrics_beside_a_run_fails_it_and_is_named(other_bag: Path, tmp_path: Path) -> None:
    run, domain = start_run(*RUNNING, "--bag-dir", str(tmp_path), "--name", "a")
    try:
        wait_for_step(domain, run, 300)
        play = cli(
            "play", str(other_bag), "--topics", RIDE_METRICS.path, "--rate", "0", "--domain-id", str(domain),
            "--wait-for-subscribers", "1",
        )  # it publishes once the run's recorder has matched it: else its messages may reach nobody  # fmt: skip
        assert play.returncode == 0, play.stdout + play.stderr
    finally:
        out = finish(run)
    assert run.returncode == 1, out
    assert f"{RIDE_METRICS.path} has a publisher that is not this run's" in out, out
    assert "/pmeds_play" in out or "left again before the graph named it" in out, out
    assert bag_problem(tmp_path / "a") is not None


@pytest.mark.parametrize("kind,topic", [("forces", MAGNET_FORCES), ("kinematics", UNIT_KINEMATICS)])
def test_a_stranger_on_a_data_topic_fails_the_run_and_is_named(tmp_path: Path, kind: str, topic: Topic) -> None:
    run, domain = start_run(*RUNNING, "--bag-dir", str(tmp_path), "--name", "a")
    try:
        wait_for_step(domain, run, 300)
        with stranger_process(domain, kind, f"stray_{kind}"):
            out = finish(run)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 1, out
    assert f"{topic.path} has a publisher that is not this run's: node /stray_{kind}" in out, out


@pytest.mark.parametrize(
    "wait_for", [("dynamics",), ("dynamics", "recorder")], ids=["dynamics matched", "dynamics and recorder matched"]
)
def test_every_command_a_short_lived_controller_sent_and_the_dynamics_applied_is_in_the_bag(
    tmp_path: Path, wait_for: tuple[str, ...]
) -> None:
    """A publisher that sends three commands and exits (`ros2 topic pub -t 3` with an
    empty header) beside a free-running controlled run: the dynamics records what it held
    over every block; commands as received never log before the run's time then."""
    run, domain = start_run(*RUNNING, "--controller", "latest", "--bag-dir", str(tmp_path), "--name", "a")
    try:
        wait_for_step(domain, run, 300)
        with stranger_process(domain, "commands", "commander", wait_for) as commander:
            assert commander.wait(60) == 0, commander.communicate()
        out = finish(run)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, out
    bag = tmp_path / "a"
    assert bag_problem(bag) is None
    messages = by_topic(bag, [APPLIED_COMMAND.path, RUN_STATUS.path])
    applied = messages[APPLIED_COMMAND.path]
    assert [int(m.step) for m in applied] == list(range(0, 9001, 10))  # one per block, in order
    held = [tuple(float(f) for f in m.force) for m in applied]
    assert held[0] == () and held[-1] == (300.0,)  # none before the first; the last one held to the end
    assert set(held) <= {(), (100.0,), (200.0,), (300.0,)}
    assert messages[RUN_STATUS.path][-1].rejected_commands == 0
    first = next(int(m.step) for m, f in zip(applied, held, strict=True) if f)
    assert first >= 300
    raw = raw_by_topic(bag).get(CONTROL_COMMAND.path, [])
    if "recorder" in wait_for:
        assert len(raw) == 3  # the recorder had matched it before the first
    # received after step 300 (1 ms steps), so logged then, not at t = 0 before the run's messages
    assert all(t >= 300 * 1_000_000 for t, _ in raw), [t for t, _ in raw]


def test_in_lockstep_the_applied_commands_are_the_controllers_and_log_at_their_steps(tmp_path: Path) -> None:
    """The example controller in lockstep: applied_command holds each block's command, and
    the commands log at the step they are for, as a rerun would."""
    short = ["run.duration=0.3", "run.settle_time=0.1", "run.coupling_steps=1"]
    result = cli("run", *short, "--start-skyhook", "2000", "--bag-dir", str(tmp_path), "--name", "sky", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    bag = tmp_path / "sky"
    messages = by_topic(bag, [APPLIED_COMMAND.path, CONTROL_COMMAND.path])
    applied, sent = messages[APPLIED_COMMAND.path], messages[CONTROL_COMMAND.path]
    assert [int(m.step) for m in applied] == [int(m.step) for m in sent] == list(range(301))
    assert all(list(a.force) == list(c.force) for a, c in zip(applied, sent, strict=True))
    logged = [t for t, _ in raw_by_topic(bag)[CONTROL_COMMAND.path]]
    assert logged == [k * 1_000_000 for k in range(301)]
