"""Magnet force node: a thin wrapper of the electromagnetics core.

At each coupling step k it takes /pmeds/unit_kinematics of step k and the row of step k
of /pmeds/track_excitation (received ahead), and publishes /pmeds/magnet_forces
(pmeds_msgs/MagnetForces): lift, drag, lateral and end-field damping forces per unit with
their local derivatives, from the cached tables.
"""

from __future__ import annotations

import sys
from typing import Any

from pmeds_msgs.msg import MagnetForces, TrackExcitation, UnitKinematics
from rclpy.node import Node

from pmeds_ros.nodes.common import (
    DATA_QOS,
    MAGNET_FORCES,
    TRACK_EXCITATION,
    UNIT_KINEMATICS,
    TrackBuffer,
    announce_when_connected,
    declare_common,
    load_context,
    pack,
    run_node,
    values,
)
from pmeds_ros.physics.electromagnetics.magnet_forces import TouchdownError, unit_forces


class ForceNode(Node):
    def __init__(self) -> None:
        super().__init__("pmeds_forces")
        declare_common(self)
        self.ctx = load_context(self)
        self.speed = float(self.ctx.scenario.run.speed)
        self.n_units = self.ctx.vehicle.n_units
        self.pub = self.create_publisher(MagnetForces, MAGNET_FORCES, DATA_QOS)
        self.sub_kin = self.create_subscription(UnitKinematics, UNIT_KINEMATICS, self.on_kinematics, DATA_QOS)
        self.sub_track = self.create_subscription(TrackExcitation, TRACK_EXCITATION, self.on_track, DATA_QOS)
        self.kinematics: dict[int, UnitKinematics] = {}
        self.track = TrackBuffer(self.n_units)
        minimum = int(self.get_parameter("expected_subscribers").value)
        announce_when_connected(self, [self.pub], [self.sub_kin, self.sub_track], minimum)
        self.failed: str | None = None
        self.out = MagnetForces()

    def data_subscriptions(self) -> list[Any]:
        return [self.sub_kin, self.sub_track]

    def on_kinematics(self, msg: UnitKinematics) -> None:
        self.kinematics[msg.step] = msg
        self.try_step(msg.step)

    def on_track(self, msg: TrackExcitation) -> None:
        self.track.add(msg)
        for k in sorted(self.kinematics):
            self.try_step(k)

    def try_step(self, k: int) -> None:
        track = self.track.rows(k, 1) if k in self.kinematics else None
        if track is None:
            return
        kin = self.kinematics.pop(k)
        try:
            f = unit_forces(
                self.ctx.tables,
                self.speed,
                values(kin.height),
                values(kin.vertical_velocity),
                values(kin.lateral_velocity),
                values(kin.relative_velocity),
                track["vertical"][0],
                track["vertical_velocity"][0],
                track["lateral_velocity"][0],
            )
        except (TouchdownError, ValueError) as exc:
            self.failed = f"step {k}: {exc}"
            self.get_logger().fatal(self.failed)
            raise SystemExit(3) from exc
        out = self.out
        out.header = kin.header
        out.step = k
        out.speed = self.speed
        out.gap, out.gap_rate = pack(f.gap), pack(f.gap_rate)
        out.lift, out.lift_dgap = pack(f.lift), pack(f.lift_dgap)
        out.drag, out.drag_dgap = pack(f.drag), pack(f.drag_dgap)
        out.lateral, out.lateral_damping = pack(f.lateral), pack(f.lateral_damping)
        out.damping, out.damping_drelative_speed = pack(f.damping), pack(f.damping_drelative_speed)
        out.track_vertical_velocity = pack(f.track_vertical_velocity)
        self.pub.publish(out)


def main(argv: list[str] | None = None) -> int:
    return run_node(ForceNode, argv)


if __name__ == "__main__":
    sys.exit(main())
