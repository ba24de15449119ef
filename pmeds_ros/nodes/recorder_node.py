"""Bag recorder node: writes every topic of the table (interface.topics) to a rosbag2 bag
(MCAP storage, metadata version 9) with rosbags, as serialised bytes straight from DDS.

Log times are the messages' simulated-time stamps, so reruns give identical bags. Topics
are recorded under their resolved names (remapping applies). The recorder stops by itself
once it has the last step's state, the final metrics and the DONE status; on SIGINT or
SIGTERM it closes the bag, which stays readable.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pmeds_msgs.msg import RideMetrics, RunConfig, RunStatus, TrackExcitation
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import StoragePlugin, Writer

from pmeds_ros.bagio import stamp_ns, typestore
from pmeds_ros.interface.topics import (
    CONTROL_COMMAND,
    PER_BLOCK,
    RIDE_METRICS,
    RUN_CONFIG,
    RUN_STATUS,
    TOPICS,
    TRACK_EXCITATION,
    Topic,
)
from pmeds_ros.nodes.base import RigNode
from pmeds_ros.nodes.runtime import run_node

OPTIONAL = (CONTROL_COMMAND,)  # recorded when someone publishes it


class RecorderNode(RigNode):
    def __init__(self) -> None:
        super().__init__("recorder")
        bag = Path(str(self.parameter("bag", "", "the bag folder to write (must not exist yet)")))
        if not str(bag) or bag.exists():
            raise SystemExit(f"recorder: parameter bag must name a folder that does not exist yet, got {bag}")
        store = typestore()
        self.writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections: dict[Topic, Any] = {}
        for topic in TOPICS:
            sub = self.subscribe(topic, self.writer_for(topic), raw=True)
            self.connections[topic] = self.writer.add_connection(sub.topic_name, topic.type, typestore=store)
        self.end_ns: int | None = None  # stamp of the last step
        self.n_steps: int | None = None
        self.track_end = -1  # last step the track messages cover
        self.per_block = {t: -1 for t in PER_BLOCK}  # latest stamp seen on each per-block topic
        self.final_metrics = self.done_status = False
        self.complete = False
        self.count = 0
        required = [s for s, t in zip(self.data, TOPICS, strict=True) if t not in OPTIONAL]
        self.ready_when_connected([], required, 0)

    def writer_for(self, topic: Topic) -> Callable[[bytes], None]:
        def write(data: bytes) -> None:
            self.on_message(topic, data)

        return write

    def on_message(self, topic: Topic, data: bytes) -> None:
        stamp = 0 if topic is RUN_CONFIG else stamp_ns(data)
        self.writer.write(self.connections[topic], stamp, data)
        self.count += 1
        if topic is RUN_CONFIG:
            config = deserialize_message(data, RunConfig)
            self.end_ns = int(config.n_steps) * round(config.time_step * 1e9)
            self.n_steps = int(config.n_steps)
        elif topic is TRACK_EXCITATION:
            track = deserialize_message(data, TrackExcitation)
            self.track_end = max(self.track_end, int(track.step) + int(track.rows) - 1)
        elif topic in self.per_block:
            self.per_block[topic] = max(self.per_block[topic], stamp)
        elif topic is RIDE_METRICS:
            self.final_metrics |= bool(deserialize_message(data, RideMetrics).final)
        elif topic is RUN_STATUS:
            self.done_status |= deserialize_message(data, RunStatus).state in (RunStatus.DONE, RunStatus.FAILED)
        # topics arrive in no fixed order across writers: done when each has its last step
        last_steps = (
            self.end_ns is not None
            and all(t == self.end_ns for t in self.per_block.values())
            and self.track_end == self.n_steps
        )
        self.complete = last_steps and self.final_metrics and self.done_status

    def finished(self) -> bool:
        return self.complete

    def on_exit(self, interrupted: bool) -> int:
        self.writer.close()  # on an interrupt too: the bag stays readable
        print(f"recorder: wrote {self.count} messages", flush=True)
        return 0


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    signal.signal(signal.SIGTERM, _interrupt)
    return run_node(RecorderNode, argv)


if __name__ == "__main__":
    sys.exit(main())
