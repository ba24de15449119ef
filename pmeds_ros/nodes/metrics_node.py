"""Ride metrics node: Sperling index, RMS and peak acceleration and maximum displacement
at every measuring point (physics core), from /pmeds/vehicle_state.

Publishes /pmeds/ride_metrics (pmeds_msgs/RideMetrics, transient local) every report_period s
of simulated time over the run so far, and a final message (final: true) after the last
step, which a late joiner still receives.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from pmeds_msgs.msg import RideMetrics, VehicleState
from rclpy.node import Node
from rclpy.parameter import Parameter

from pmeds_ros.nodes.common import (
    DATA_QOS,
    LATCHED_QOS,
    RIDE_METRICS,
    VEHICLE_STATE,
    announce_when_connected,
    declare_common,
    load_context,
    pack,
    run_node,
    values,
)
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS, vehicle_metrics


class MetricsNode(Node):
    def __init__(self) -> None:
        super().__init__("pmeds_metrics", parameter_overrides=[Parameter("use_sim_time", value=True)])
        declare_common(self)
        self.ctx = load_context(self)
        run = self.ctx.scenario.run
        self.n_steps, self.h, self.settle = run.n_steps, run.time_step, run.settle_time
        rows, n = run.n_steps + 1, self.ctx.vehicle.n_dof
        self.position = np.zeros((rows, n))
        self.acceleration = np.zeros((rows, n))
        self.received = 0
        # s of simulated time between interim reports over the run so far (each costs a
        # pass over the whole history: the FFTs of every point)
        self.declare_parameter("report_period", 5.0)
        period = float(self.get_parameter("report_period").value)
        if period <= 0:
            raise SystemExit(f"pmeds_metrics: report_period must be > 0 s, got {period}")
        self.every = max(1, round(period / self.h))  # steps between reports
        self.next_report = 0
        self.pub = self.create_publisher(RideMetrics, RIDE_METRICS, LATCHED_QOS)
        self.sub = self.create_subscription(VehicleState, VEHICLE_STATE, self.on_state, DATA_QOS)
        minimum = max(0, int(self.get_parameter("expected_subscribers").value) - 1)  # only the recorder
        announce_when_connected(self, [self.pub], [self.sub], minimum)

    def data_subscriptions(self) -> list[Any]:
        return [self.sub]

    def on_state(self, msg: VehicleState) -> None:
        first, rows = int(msg.step), int(msg.rows)
        k = first + rows - 1  # the block's last step
        n = self.position.shape[1]
        self.position[first : k + 1] = values(msg.position).reshape(rows, n)
        self.acceleration[first : k + 1] = values(msg.acceleration).reshape(rows, n)
        self.received += rows
        final = k == self.n_steps
        if final or (k >= self.next_report and k * self.h > self.settle + 0.5):
            self.next_report = k + self.every
            self.publish(msg, k, final)

    def publish(self, state: VehicleState, k: int, final: bool) -> None:
        metrics = vehicle_metrics(
            self.ctx.vehicle.measuring_points, self.position[: k + 1], self.acceleration[: k + 1], self.h, self.settle
        )
        out = RideMetrics()
        out.header = state.header
        out.step = k
        out.final = final
        out.duration = max(0.0, k * self.h - self.settle)
        out.location = list(metrics)
        m = list(metrics.values())
        for name in METRIC_FIELDS:
            setattr(out, name, pack(np.array([getattr(p, name) for p in m])))
        self.pub.publish(out)


def main(argv: list[str] | None = None) -> int:
    return run_node(MetricsNode, argv)


if __name__ == "__main__":
    sys.exit(main())
