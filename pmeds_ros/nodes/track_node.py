"""Track excitation node: publishes the irregularity under every magnet unit, block by block.

Subscribes /clock (published by the dynamics at the start of every block) and publishes
track_excitation (pmeds_msgs/TrackExcitation) in messages of `blocks_per_message` blocks
of coupling_steps steps (default: 0.1 s of simulated time). The excitation does not depend
on the vehicle's state, so the node stays one message ahead: on the clock of a message's
first step it publishes the next one (at step 0 the first two). The force node and the
dynamics have every block before it begins, which takes this node off the lockstep's
critical path, and few large messages cost less than many small ones. The excitation is
generated as the run reaches it, from the scenario's PSD and seed (physics core,
`ExcitationSource`), so reruns match and memory does not grow with the run.
"""

from __future__ import annotations

import sys

from pmeds_msgs.msg import TrackExcitation
from rosgraph_msgs.msg import Clock

from pmeds_ros.interface.convert import fill
from pmeds_ros.interface.topics import CLOCK, FRAME, TRACK_EXCITATION
from pmeds_ros.nodes.base import RigNode, stamp, step_of
from pmeds_ros.nodes.context import default_track_blocks, load_context
from pmeds_ros.nodes.runtime import run_node
from pmeds_ros.physics.simulation.block_step import block_rows, excitation


class TrackNode(RigNode):
    def __init__(self) -> None:
        super().__init__("track")

    def setup(self) -> None:
        self.ctx = load_context(self.get_name(), self.scenario_path)
        self.excitation = excitation(self.ctx.scenario, self.ctx.vehicle)
        run = self.ctx.scenario.run
        self.n_steps = run.n_steps
        blocks = int(
            self.parameter(
                "blocks_per_message",
                default_track_blocks(run.coupling_steps, run.time_step),
                "blocks of coupling_steps steps per track_excitation message",
                lo=1,
                hi=1_000_000,
            )
        )
        self.span = blocks * run.coupling_steps  # steps per message
        self.pub = self.advertise(TRACK_EXCITATION)
        self.sub = self.subscribe(CLOCK, self.on_clock)
        self.ready_when_connected([self.pub], [self.sub])
        self.msg = TrackExcitation()
        self.msg.header.frame_id = FRAME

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
        rows = block_rows(k, self.span, self.n_steps)
        msg = fill(self.msg, self.excitation.rows(k, rows))
        msg.header.stamp = stamp(k, self.ctx.time_step_ns)
        msg.step = k
        msg.rows = rows
        self.pub.publish(msg)


def main(argv: list[str] | None = None) -> int:
    return run_node(TrackNode, argv)


if __name__ == "__main__":
    sys.exit(main())
