"""A node of the tests' own, added to a run by a row of the node table alone
(test_node_table.py): on every /clock (a block's first step) it publishes PROBE, a
geometry_msgs/PointStamped stamped with that time, one message per block. Parameter
`skip_message` N >= 0 leaves out the N-th message (from 0), a gap the recorder must name.
"""

from __future__ import annotations

import sys

from geometry_msgs.msg import PointStamped
from rosgraph_msgs.msg import Clock

from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import CLOCK, DATA, FRAME, Topic
from pmeds_ros.nodes.base import RigNode
from pmeds_ros.nodes.runtime import run_node

PROBE = Topic(
    "probe",
    "geometry_msgs/msg/PointStamped",
    DATA,
    "every block",
    "probe",
    "x: how many /clock messages came before this one",
    sequence="block",
)


class ProbeNode(RigNode):
    def __init__(self) -> None:
        super().__init__("probe")
        self.skip = int(
            self.parameter("skip_message", -1, "leave out this message (from 0); -1: none", lo=-1, hi=10**9)
        )
        self.pub = self.advertise(PROBE)
        self.sub = self.subscribe(CLOCK, self.on_clock)
        self.count = 0
        self.out = PointStamped()
        self.out.header.frame_id = FRAME
        self.ready_when_connected([self.pub], [self.sub])

    def on_clock(self, clock: Clock) -> None:
        if self.count != self.skip:
            self.out.header.stamp = clock.clock
            self.out.point.x = float(self.count)
            self.pub.publish(self.out)
        self.count += 1

    def on_exit(self, interrupted: bool) -> int:
        return int(ExitCode.OK)  # stopped with SIGINT after the run, like the controller


def main(argv: list[str] | None = None) -> int:
    return run_node(ProbeNode, argv)


if __name__ == "__main__":
    sys.exit(main())
