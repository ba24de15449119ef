"""What every node shares: topic names, QoS, the run context built from the scenario
parameter, simulated-time stamps, the readiness handshake and array packing."""

from __future__ import annotations

import sys
from array import array
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.timer import Timer

from pmeds_ros.config import validate
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.monolithic import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import Vehicle

CLOCK = "/clock"
UNIT_KINEMATICS = "/pmeds/unit_kinematics"
TRACK_EXCITATION = "/pmeds/track_excitation"
MAGNET_FORCES = "/pmeds/magnet_forces"
VEHICLE_STATE = "/pmeds/vehicle_state"
CONTROL_COMMAND = "/pmeds/control_command"
RIDE_METRICS = "/pmeds/ride_metrics"
RUN_CONFIG = "/pmeds/run_config"
RUN_STATUS = "/pmeds/run_status"

# data topics: reliable, volatile, keep-last; deep enough that the recorder never drops
DATA_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
)
# values a late joiner must still get (run configuration, final metrics)
LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
)

READY = "PMEDS_READY"


def default_track_blocks(coupling_steps: int, time_step: float) -> int:
    """Blocks per TrackExcitation message by default: 0.1 s of simulated time."""
    return max(1, round(0.1 / (coupling_steps * time_step)))


@dataclass
class RunContext:
    """The scenario a node runs, with the force tables and the trimmed vehicle."""

    scenario: Scenario
    resolved: dict[str, Any]
    tables: ForceTables
    vehicle: Vehicle

    @property
    def time_step_ns(self) -> int:
        return round(self.scenario.run.time_step * 1e9)


def declare_common(node: Node) -> None:
    node.declare_parameter("scenario", "")
    node.declare_parameter("expected_subscribers", 1)


def load_context(node: Node) -> RunContext:
    """The run context from the node's `scenario` parameter: a resolved scenario YAML."""
    path = Path(str(node.get_parameter("scenario").value))
    if not path.is_file():
        raise SystemExit(f"{node.get_name()}: parameter scenario must name a resolved scenario YAML, got {str(path)!r}")
    resolved = yaml.safe_load(path.read_text())
    scenario = validate(Scenario, resolved, str(path))
    tables = load_tables(scenario.electromagnetics)
    return RunContext(scenario, resolved, tables, build_vehicle(scenario, tables))


def stamp(step: int, time_step_ns: int) -> Time:
    """Simulated time of step k as a ROS time."""
    t = step * time_step_ns
    return Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)


def step_of(t: Time, time_step_ns: int) -> int:
    """The step index of a simulated time."""
    return round((int(t.sec) * 1_000_000_000 + int(t.nanosec)) / time_step_ns)


def values(field: Sequence[float]) -> FloatArray:
    """A float64[] message field as a numpy array (no copy for array('d'))."""
    if isinstance(field, array):
        return np.frombuffer(field, dtype=np.float64)
    return np.asarray(field, dtype=np.float64)


def pack(x: FloatArray) -> array[float]:
    """A numpy array as the array('d') a float64[] message field takes."""
    out = array("d")
    out.frombytes(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    return out


def announce_ready(node: Node) -> None:
    """Tell the orchestrator this node is connected (a line on stdout)."""
    print(f"{READY} {node.get_name()}", flush=True)
    sys.stdout.flush()


def steady_timer(node: Node, period: float, callback: Any) -> Timer:
    """A wall-clock timer: simulated time stands still until the dynamics steps."""
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))


def announce_when_connected(node: Node, publishers: Sequence[Any], subscriptions: Sequence[Any], minimum: int) -> None:
    """Poll on the wall clock until `connected`, then announce readiness once."""

    def check() -> None:
        if connected(node, publishers, subscriptions, minimum):
            node.destroy_timer(timer)
            announce_ready(node)

    timer = steady_timer(node, 0.02, check)


def connected(node: Node, publishers: Sequence[Any], subscriptions: Sequence[Any], minimum: int) -> bool:
    """True once every publisher has >= `minimum` matched subscriptions and every
    subscription >= 1 matched publisher."""
    return all(p.get_subscription_count() >= minimum for p in publishers) and all(
        s.get_publisher_count() >= 1 for s in subscriptions
    )


class FastLoop:
    """Spin a node with the lockstep's data subscriptions served from a dedicated wait set.

    rclpy's executors rebuild their wait set in Python on every callback, which costs a few
    hundred microseconds per message; the lockstep exchanges several messages per step.
    This loop waits on the data subscriptions (and SIGINT) directly and takes their
    messages, the way rclpy's own `wait_for_message` does, and gives the node's executor a
    turn at least every `service_period` s for everything else (parameter services,
    timers). Callbacks are the subscriptions' own, whichever path takes the message.
    """

    def __init__(self, node: Node, subscriptions: Sequence[Any], service_period: float = 0.05):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.impl.implementation_singleton import rclpy_implementation
        from rclpy.signals import SignalHandlerGuardCondition

        self.node = node
        self.subs = list(subscriptions)
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self.wait_set = rclpy_implementation.WaitSet(len(self.subs), 1, 0, 0, 0, 0, node.context.handle)
        self.guard = SignalHandlerGuardCondition(context=node.context)
        self.service_period = service_period
        self.last_service = 0.0

    def spin_once(self, timeout: float = 0.05) -> bool:
        """Wait up to `timeout` s for data and handle it; False once SIGINT arrived."""
        import time as _time

        now = _time.monotonic()
        if now - self.last_service >= self.service_period:
            self.executor.spin_once(timeout_sec=0.0)
            self.last_service = now
        ws = self.wait_set
        ws.clear_entities()
        for sub in self.subs:
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self.guard.handle)
        ws.wait(int(timeout * 1e9))
        if self.guard.handle.pointer in ws.get_ready_entities("guard_condition"):
            return False
        ready = ws.get_ready_entities("subscription")
        for sub in self.subs:
            if sub.handle.pointer in ready:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is not None:
                    sub.callback(taken[0])
        return True

    def destroy(self) -> None:
        self.guard.destroy()
        self.executor.remove_node(self.node)
        self.executor.shutdown(timeout_sec=0.0)


def spin(node: Node, subscriptions: Sequence[Any], finished: Any = None) -> bool:
    """Run `node` with a FastLoop until SIGINT, shutdown or `finished()` is true; False
    when SIGINT ended it."""
    import rclpy

    loop = FastLoop(node, subscriptions)
    try:
        while rclpy.ok() and not (finished and finished()):
            if not loop.spin_once(0.05):
                return False
        return True
    finally:
        loop.destroy()


def run_node(factory: Any, argv: list[str] | None = None) -> int:
    """A node process's main: init rclpy, build the node, spin its `data_subscriptions()`
    until its optional `finished()` or SIGINT, and return the exit status from its optional
    `on_exit(interrupted)` (0 by default; a SystemExit's code when it raised one)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=argv if argv is not None else sys.argv)
    node = None
    interrupted = False
    code = 0
    try:
        node = factory()
        interrupted = not spin(node, node.data_subscriptions(), getattr(node, "finished", None))
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    except SystemExit as exc:
        if isinstance(exc.code, int):
            code = exc.code
        else:
            print(exc.code, file=sys.stderr)
            code = 1
    finally:
        if node is not None:
            on_exit = getattr(node, "on_exit", None)
            if on_exit is not None and code == 0:
                code = int(on_exit(interrupted))
            node.destroy_node()
        rclpy.try_shutdown()
    return code


class TrackBuffer:
    """TrackExcitation messages received ahead of use; hands out the rows of any steps
    that one message covers, as arrays (rows, n_units)."""

    FIELDS = ("vertical", "vertical_velocity", "lateral", "lateral_velocity")

    def __init__(self, n_units: int) -> None:
        self.n_units = n_units
        self.chunks: dict[int, tuple[int, dict[str, FloatArray]]] = {}  # first step -> (rows, fields)

    def add(self, msg: Any) -> None:
        rows = int(msg.rows)
        self.chunks[int(msg.step)] = (
            rows,
            {f: values(getattr(msg, f)).reshape(rows, self.n_units) for f in self.FIELDS},
        )

    def rows(self, k: int, count: int) -> dict[str, FloatArray] | None:
        """Rows of steps k .. k + count - 1 from one message, or None if not received yet.
        Messages that end before k are dropped: steps only move forward."""
        for start in list(self.chunks):
            rows, fields = self.chunks[start]
            if start + rows - 1 < k:
                del self.chunks[start]
            elif start <= k and k + count <= start + rows:
                return {f: a[k - start : k - start + count] for f, a in fields.items()}
        return None
