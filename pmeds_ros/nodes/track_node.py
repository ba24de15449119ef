"""Track excitation node: publishes the irregularity under every magnet unit, block by block.

Subscribes /clock (published by the dynamics at the start of every block) and publishes
/pmeds/track_excitation (pmeds_msgs/TrackExcitation) in messages of `blocks_per_message`
blocks of coupling_steps steps (default: 0.1 s of simulated time). The excitation does not
depend on the vehicle's state, so the node stays one message ahead: on the clock of a
message's first step it publishes the next one (at step 0 the first two). The force node
and the dynamics have every block before it begins, which takes this node off the
lockstep's critical path, and few large messages cost less than many small ones. The whole run's excitation is drawn
once from the scenario's PSD and seed (physics core), so reruns match.
"""

from __future__ import annotations

import sys
from typing import Any

from pmeds_msgs.msg import TrackExcitation
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from pmeds_ros.nodes.common import (
    CLOCK,
    DATA_QOS,
    TRACK_EXCITATION,
    announce_when_connected,
    declare_common,
    default_track_blocks,
    load_context,
    pack,
    run_node,
    stamp,
    step_of,
)
from pmeds_ros.physics.simulation.monolithic import block_rows, excitation


class TrackNode(Node):
    def __init__(self) -> None:
        super().__init__("pmeds_track")
        declare_common(self)
        self.ctx = load_context(self)
        self.excitation = excitation(self.ctx.scenario, self.ctx.vehicle)
        self.n_steps = self.ctx.scenario.run.n_steps
        run = self.ctx.scenario.run
        self.declare_parameter("blocks_per_message", default_track_blocks(run.coupling_steps, run.time_step))
        blocks = int(self.get_parameter("blocks_per_message").value)
        if blocks < 1:
            raise SystemExit(f"pmeds_track: blocks_per_message must be >= 1, got {blocks}")
        self.span = blocks * run.coupling_steps  # steps per message
        self.pub = self.create_publisher(TrackExcitation, TRACK_EXCITATION, DATA_QOS)
        self.sub = self.create_subscription(Clock, CLOCK, self.on_clock, DATA_QOS)
        minimum = int(self.get_parameter("expected_subscribers").value)
        announce_when_connected(self, [self.pub], [self.sub], minimum)
        self.msg = TrackExcitation()

    def data_subscriptions(self) -> list[Any]:
        return [self.sub]

    def on_clock(self, clock: Clock) -> None:
        k = step_of(clock.clock, self.ctx.time_step_ns)
        if not 0 <= k <= self.n_steps:
            self.get_logger().error(f"clock at step {k} outside the run (0..{self.n_steps})")
            return
        if k % self.span:
            return
        if k == 0:
            self.publish_from(0)
        if k + self.span < self.n_steps:
            self.publish_from(k + self.span)

    def publish_from(self, k: int) -> None:
        rows = slice(k, k + block_rows(k, self.span, self.n_steps))
        msg = self.msg
        msg.header.stamp = stamp(k, self.ctx.time_step_ns)
        msg.header.frame_id = "track"
        msg.step = k
        msg.rows = rows.stop - rows.start
        e = self.excitation
        msg.vertical = pack(e.vertical[rows])
        msg.vertical_velocity = pack(e.vertical_velocity[rows])
        msg.lateral = pack(e.lateral[rows])
        msg.lateral_velocity = pack(e.lateral_velocity[rows])
        self.pub.publish(msg)


def main(argv: list[str] | None = None) -> int:
    return run_node(TrackNode, argv)


if __name__ == "__main__":
    sys.exit(main())
