"""Example controller node: skyhook damping of every magnet unit, a starting point to copy.

Subscribes unit_kinematics (the dynamics publishes it at the first step k of every block)
and answers with control_command for the same step: one force per unit,
F = -gain * (the magnet's absolute vertical velocity), acting between the magnet and its
damping-plate carrier. With `run.controller: lockstep` the dynamics waits for this answer
every block, so runs stay deterministic; with `latest` it holds whatever came last.

Parameters: gain (N s/m, default 2000), graph or expected_subscribers (readiness, see
nodes/base.py). Started by `pmeds-ros run ... --start-skyhook GAIN`, or by hand in the
run's domain:  python -m pmeds_ros.nodes.skyhook_node --ros-args -p gain:=3000
"""

from __future__ import annotations

import sys

from pmeds_msgs.msg import ControlCommand, UnitKinematics

from pmeds_ros.interface.convert import pack, values
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import CONTROL_COMMAND, UNIT_KINEMATICS
from pmeds_ros.nodes.base import RigNode
from pmeds_ros.nodes.runtime import run_node
from pmeds_ros.physics.control import skyhook


class SkyhookNode(RigNode):
    def __init__(self) -> None:
        super().__init__("controller")

    def setup(self) -> None:
        self.gain = float(self.parameter("gain", 2000.0, "skyhook gain, N s/m", lo=0.0, hi=1e9))
        self.pub = self.advertise(CONTROL_COMMAND)
        self.sub = self.subscribe(UNIT_KINEMATICS, self.on_kinematics)
        self.ready_when_connected([self.pub], [self.sub])
        self.out = ControlCommand()

    def on_kinematics(self, msg: UnitKinematics) -> None:
        out = self.out
        out.header = msg.header
        out.step = msg.step
        out.force = pack(skyhook(values(msg.vertical_velocity), self.gain))
        self.pub.publish(out)

    def on_exit(self, interrupted: bool) -> int:
        return int(ExitCode.OK)  # the orchestrator stops a controller with SIGINT after the run


def main(argv: list[str] | None = None) -> int:
    return run_node(SkyhookNode, argv)


if __name__ == "__main__":
    sys.exit(main())
