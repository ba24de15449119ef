"""Ride metrics node: Sperling index, RMS and peak acceleration and maximum displacement
at every measuring point (physics core), from vehicle_state.

Publishes ride_metrics (pmeds_msgs/RideMetrics, transient local) every report_period s of
simulated time over the run so far, and a final message (final: true) after the last
step, which a late joiner still receives. The metrics stream (`ride.streaming`): the node
holds one 5 s window, so its memory and the cost of a report do not grow with the run.
"""

from __future__ import annotations

import sys

import numpy as np
from pmeds_msgs.msg import RideMetrics, VehicleState

from pmeds_ros.interface.continuity import DataLossError, StepSequence
from pmeds_ros.interface.convert import pack, values
from pmeds_ros.interface.topics import FRAME, RIDE_METRICS, VEHICLE_STATE
from pmeds_ros.nodes.base import ProgressReporter, RigNode, stamp
from pmeds_ros.nodes.context import load_context
from pmeds_ros.nodes.runtime import run_node
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS
from pmeds_ros.physics.ride.streaming import RideAccumulator


class MetricsNode(RigNode):
    def __init__(self) -> None:
        super().__init__("metrics", use_sim_time=True)

    def setup(self) -> None:
        self.ctx = load_context(self.get_name(), self.scenario_path)
        run = self.ctx.scenario.run
        self.n_steps, self.h, self.settle = run.n_steps, run.time_step, run.settle_time
        vehicle = self.ctx.vehicle
        self.n_dof = vehicle.n_dof
        self.ride = RideAccumulator(vehicle.measuring_points, self.h, self.settle, self.n_dof)
        period = float(
            self.parameter("report_period", 5.0, "s of simulated time between interim reports", lo=1e-6, hi=1e9)
        )
        self.every = max(1, round(period / self.h))  # steps between reports
        self.next_report = 0
        self.pub = self.advertise(RIDE_METRICS)
        self.sub = self.subscribe(VEHICLE_STATE, self.on_state)
        self.sequence = StepSequence(VEHICLE_STATE.path)
        self.progress = ProgressReporter(self, run.coupling_steps, run.n_steps, self.ctx.time_step_ns)
        self.ready_when_connected([self.pub], [self.sub])

    def on_state(self, msg: VehicleState) -> None:
        first, rows = int(msg.step), int(msg.rows)
        try:
            self.sequence.add(first, rows)
        except DataLossError as exc:
            raise DataLossError(f"{exc}: the metrics would count the missing steps as zeros") from exc
        k = first + rows - 1  # the block's last step
        n = self.n_dof
        self.ride.add(first, values(msg.position).reshape(rows, n), values(msg.acceleration).reshape(rows, n))
        final = k == self.n_steps
        if final or (k >= self.next_report and k * self.h > self.settle + 0.5):
            self.next_report = k + self.every
            self.publish(msg, k, final)
        self.progress.processed(k)

    def on_exit(self, interrupted: bool) -> int:
        last = self.sequence.next - 1
        if last < self.n_steps:
            self.get_logger().error(
                f"stopped with {VEHICLE_STATE.path} received up to step {last} of {self.n_steps}: no final report"
            )
        return super().on_exit(interrupted)

    def publish(self, state: VehicleState, k: int, final: bool) -> None:
        metrics = self.ride.metrics()
        out = RideMetrics()
        out.header.stamp = stamp(k, self.ctx.time_step_ns)  # the last step included, as `step`
        out.header.frame_id = FRAME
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
