"""Bag recorder node: writes every recorded topic of the run to a rosbag2 bag (MCAP
storage, metadata version 9) with rosbags' Writer on the rig's MCAP storage (`bag_writer`:
CRCs, rosbag2 Jazzy's channel metadata, a reserve for a full disk), as serialised bytes
straight from DDS. The run's topics are the run plan's (`interface.plan`, parameter
`run_plan`); without a plan, the recorded topics of the rig's own nodes (interface.topics).
Each topic's metadata holds the QoS its publisher offers (`bagio.offered_qos`, so that
`ros2 bag play` keeps the transient-local topics transient local), its type description
hash (RIHS01) and `ros_distro: jazzy`.

Log times are the messages' simulated-time stamps, so reruns give identical bags; an
outside controller's control_command is logged at the step it is for in lockstep (the
same bag again) and, free-running (`latest`), at the simulated time the recorder had
reached when it came (its header may be empty), never before an earlier one: what the
dynamics applied is on applied_command, stamped with its block. Topics
are recorded under their resolved names (remapping applies). Every topic with a
`sequence` (one message per block, one per step, or rows like the track excitation) is
checked for step continuity as it arrives; the recorder reports its progress (flow
control) and stops by itself once it has the last step of each, the final metrics and
the DONE status. Every recorded topic's publishers are checked against the run plan
(`base.PublisherCheck`): a publisher of another run or any other stranger (control_command
aside) makes the recorder stop recording, naming the topic and the node, and exit 1. The
bag's metadata says whether it is complete
(custom_data `pmeds_ros.complete`, with `pmeds_ros.problem` when not): a gap, a missing
step or an interrupt leaves it marked incomplete. On SIGINT or SIGTERM the recorder closes
the bag, which stays readable; so it does when its disk is full (it stops recording, the
bag is marked incomplete with `the disk of the bag is full: ...`, exit status 1). With
`state_every` N > 1 only the first vehicle_state block of every N is written (every block
is still checked for continuity), and custom_data `pmeds_ros.thinned` says so.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pmeds_msgs.msg import ControlCommand, RideMetrics, RunStatus
from rclpy.serialization import deserialize_message

from pmeds_ros.bag_writer import BagDiskFullError, BagWriter
from pmeds_ros.bagio import (
    COMPLETE_KEY,
    PROBLEM_KEY,
    THINNED_KEY,
    offered_qos,
    stamp_ns,
    stamp_offset,
    typestore,
)
from pmeds_ros.config import validate
from pmeds_ros.errors import UsageError
from pmeds_ros.interface.continuity import DataLossError, StepSequence
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.matching import ForeignPublisherError
from pmeds_ros.interface.topics import (
    CONTROL_COMMAND,
    RECORDED,
    RIDE_METRICS,
    RUN_CONFIG,
    RUN_STATUS,
    VEHICLE_STATE,
    Topic,
)
from pmeds_ros.nodes.base import ProgressReporter, RigNode, message_class
from pmeds_ros.nodes.runtime import run_node
from pmeds_ros.physics.scenario import Scenario

OPTIONAL = (CONTROL_COMMAND,)  # without a run plan: recorded when someone publishes it


@dataclass(frozen=True)
class Route:
    """What a recorded topic's messages go through, resolved once (not per message)."""

    topic: Topic
    connection: Any  # the bag's connection
    stamp_offset: int | None  # byte offset of the header stamp; None: no header (run_config)
    sequence: StepSequence | None  # its continuity check, if it has a sequence
    row_type: Any  # the message class of a rows topic (its `step` and `rows` are read), else None


class RecorderNode(RigNode):
    def __init__(self) -> None:
        super().__init__("recorder")

    def setup(self) -> None:
        bag = Path(str(self.parameter("bag", "", "the bag folder to write (must not exist yet)")))
        if not str(bag) or bag.exists():
            raise UsageError(f"recorder: parameter bag must name a folder that does not exist yet, got {bag}")
        run = validate(Scenario, yaml.safe_load(Path(self.scenario_path).read_text()), self.scenario_path).run
        self.n_steps, self.coupling = run.n_steps, run.coupling_steps
        self.lockstep = run.controller == "lockstep"
        self.h_ns = round(run.time_step * 1e9)
        self.state_every = int(
            self.parameter("state_every", 1, "record the first vehicle_state block of every N", lo=1, hi=1_000_000)
        )
        store = typestore()
        self.writer = BagWriter(bag)
        self.writer.open()
        self.connections: dict[Topic, Any] = {}
        if self.plan is not None:  # the run's recorded topics; those of its nodes must connect
            self.recorded = self.plan.recorded
            required = [t for t in self.recorded if t.publisher in self.plan.names]
        else:  # started without a plan: the topics of the rig's own nodes
            self.recorded = tuple(t for t in RECORDED if t.publisher != "scene")
            required = [t for t in self.recorded if t not in OPTIONAL]
        self.named = {t.name: t for t in self.recorded}
        # continuity (topics.Topic.sequence): one message per block, stamped with its first
        # step; one per step; rows that share the boundary step with the next message
        self.blocks = {t: StepSequence(t.path) for t in self.recorded if t.sequence == "block"}
        self.steps = {t: StepSequence(t.path) for t in self.recorded if t.sequence == "step"}
        self.rows = {t: StepSequence(t.path) for t in self.recorded if t.sequence == "rows"}
        checked = {**self.blocks, **self.steps, **self.rows}
        self.routes: dict[str, Route] = {}  # topic name -> what a message of it goes through
        subscriptions = {}
        for topic in self.recorded:
            subscriptions[topic] = sub = self.subscribe(topic, self.writer_for(topic.name), raw=True)
            self.connections[topic] = self.writer.add_connection(
                sub.topic_name, topic.type, typestore=store, offered_qos_profiles=[offered_qos(topic)]
            )
            self.routes[topic.name] = Route(
                topic,
                self.connections[topic],
                stamp_offset(store, topic.type),  # None: run_config
                checked.get(topic),
                message_class(topic.type) if topic in self.rows else None,
            )
        self.progress = ProgressReporter(self, self.coupling, self.n_steps, self.h_ns)
        self.final_metrics = self.done_status = False
        self.problem: str | None = None
        self.lost = False  # the problem is lost data (not an interrupt)
        self.disk_full = False  # the problem is the bag's disk, full
        self.foreign = False  # the problem is a stranger's publisher
        self.reached = 0  # ns: the latest stamp of a per-block or per-step topic recorded
        self.command_time = 0  # ns: the log time of the latest control_command
        self.configs = 0  # run_config messages: one per run
        self.count = 0
        self.ready_when_connected([], [subscriptions[t] for t in required])

    def writer_for(self, name: str) -> Callable[[bytes], None]:
        def write(data: bytes) -> None:
            self.on_message(self.routes[name], data)

        return write

    def on_message(self, route: Route, data: bytes) -> None:
        if self.problem is not None:
            return
        topic, sequence = route.topic, route.sequence
        stamp = 0 if route.stamp_offset is None else stamp_ns(data, route.stamp_offset)
        if sequence is not None and route.row_type is None:
            self.reached = max(self.reached, stamp)
        elif topic.name == CONTROL_COMMAND.name:
            stamp = self.command_log_time(data)
        if topic.name != VEHICLE_STATE.name or (stamp // self.h_ns // self.coupling) % self.state_every == 0:
            try:
                self.writer.write(route.connection, stamp, data)
            except BagDiskFullError as exc:  # what was written stays; close() writes the rest
                self.problem, self.disk_full = str(exc), True
                self.get_logger().fatal(f"{exc}: recording stops, the bag is closed and marked incomplete")
                return
            self.count += 1
        try:
            if topic.name == RUN_CONFIG.name:
                self.configs += 1
                if self.configs > 1:
                    self.refuse("a second run_config arrived")
            elif sequence is not None and topic.sequence == "block":
                sequence.add(round(stamp / self.h_ns), self.coupling)
                self.progress.processed(self.recorded_up_to())
            elif sequence is not None and topic.sequence == "step":
                step = round(stamp / self.h_ns)
                sequence.add(step, 1)
                # every step of every point: the minimum over all topics only where a report
                # can be due (the recorded step is at most this one)
                if step >= self.progress.next or step >= self.n_steps:
                    self.progress.processed(self.recorded_up_to())
            elif sequence is not None and route.row_type is not None:
                message = deserialize_message(data, route.row_type)
                sequence.add(int(message.step), int(message.rows) - 1)
            elif topic.name == RIDE_METRICS.name:
                metrics = deserialize_message(data, RideMetrics)
                if metrics.final and int(metrics.step) != self.n_steps:
                    raise DataLossError(
                        f"a final {RIDE_METRICS.path} for step {metrics.step}; the run's last step is {self.n_steps}"
                    )
                self.final_metrics |= bool(metrics.final)
            elif topic.name == RUN_STATUS.name:
                self.done_status |= deserialize_message(data, RunStatus).state in (RunStatus.DONE, RunStatus.FAILED)
        except DataLossError as exc:
            self.problem, self.lost = str(exc), True
            self.get_logger().fatal(f"{exc}: the bag is marked incomplete")

    def command_log_time(self, data: bytes) -> int:
        """The log time (ns) of a control_command: in lockstep the step it is for, free-running
        the simulated time recorded so far (what rosbag2's receive time is on the wall
        clock); never before the previous command's, nor after the run's last step."""
        if self.lockstep:
            at = min(int(deserialize_message(data, ControlCommand).step), self.n_steps) * self.h_ns
        else:
            at = self.reached
        self.command_time = max(self.command_time, at)
        return self.command_time

    def on_foreign(self, error: ForeignPublisherError) -> None:
        """A stranger publishes a recorded topic: record nothing more (the bag is marked
        incomplete with the reason) and exit 1."""
        if self.problem is None:
            self.problem, self.foreign = str(error), True
            self.get_logger().fatal(f"refusing to record: {self.problem}")

    def refuse(self, seen: str) -> None:
        """Another run publishes in this domain (its dynamics' run_config): record nothing more."""
        topic = self.connections[self.named[RUN_CONFIG.name]].topic
        self.problem, self.foreign = f"another run publishes {topic} in this ROS domain ({seen})", True
        self.get_logger().fatal(f"refusing to record: {self.problem}")

    def recorded_up_to(self) -> int:
        """The last step every per-block topic (its block's steps included) and every per-step
        topic has recorded. The per-step topics count too: they bring coupling_steps messages
        a block, and the loop takes one message per topic a turn, so they fall behind the
        others; reported by the per-block topics alone, they overflowed their queue."""
        last = min(s.next for s in self.blocks.values()) - 1
        return min([last, *(s.next - 1 for s in self.steps.values())])

    def complete(self) -> bool:
        """Every per-block and per-step topic has its last step, the rows cover it, and the
        final metrics and the run's end status are in."""
        last = all(s.next == self.n_steps + self.coupling for s in self.blocks.values())
        last = last and all(s.next == self.n_steps + 1 for s in self.steps.values())
        last = last and all(s.next == self.n_steps for s in self.rows.values())
        return last and self.final_metrics and self.done_status

    def lacking(self) -> str:
        """What the bag still lacks, in words."""
        lacks = [f"{t.path} after step {s.next - 1}" for t, s in self.blocks.items() if s.next <= self.n_steps]
        lacks += [f"{t.path} after step {s.next - 1}" for t, s in self.steps.items() if s.next <= self.n_steps]
        lacks += [f"{t.path} after step {s.next}" for t, s in self.rows.items() if s.next < self.n_steps]
        if not self.final_metrics:
            lacks.append(f"final {RIDE_METRICS.path}")
        if not self.done_status:
            lacks.append(f"end status on {RUN_STATUS.path}")
        return "no " + ", no ".join(lacks) + f" (the run has {self.n_steps} steps)"

    def finished(self) -> bool:
        return self.problem is not None or self.complete()

    def on_exit(self, interrupted: bool) -> int:
        if self.problem is None and not self.complete():
            self.problem = ("interrupted" if interrupted else "stopped") + ": " + self.lacking()
        self.writer.set_custom_data(COMPLETE_KEY, "false" if self.problem else "true")
        if self.state_every > 1:
            self.writer.set_custom_data(
                THINNED_KEY,
                f"{VEHICLE_STATE.path}: the first block of every {self.state_every} "
                f"({self.state_every * self.coupling} steps); the live metrics used every step",
            )
        if self.problem:
            self.writer.set_custom_data(PROBLEM_KEY, self.problem)
        state = f"incomplete: {self.problem}" if self.problem else "complete"
        try:
            self.writer.close()  # on an interrupt too: the bag stays readable
        except (OSError, BagDiskFullError) as exc:  # not even the footer or metadata.yaml fit
            self.disk_full, state = True, f"not closed: {exc} ({state})"
        with contextlib.suppress(BrokenPipeError):  # the orchestrator may be gone
            print(f"recorder: wrote {self.count} messages, bag {state}", flush=True)
        if self.disk_full:
            return int(ExitCode.FAILED)
        if self.lost:
            return int(ExitCode.DATA_LOSS)
        if self.foreign:
            return int(ExitCode.FAILED)
        return int(ExitCode.INTERRUPTED if self.problem else ExitCode.OK)


def main(argv: list[str] | None = None) -> int:
    # SIGTERM (also what a node gets when its orchestrator dies) is rclpy's: it ends the
    # spin like SIGINT, and on_exit closes the bag. A Python handler of our own here would
    # raise a second time, inside the close, and leave the bag without its metadata.
    return run_node(RecorderNode, argv)


if __name__ == "__main__":
    sys.exit(main())
