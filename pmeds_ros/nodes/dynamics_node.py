"""Vehicle dynamics node: owns simulated time and steps the vehicle in lockstep.

The run advances in blocks of `coupling_steps` physics steps. At a block's first step k
it publishes /clock (t_k) and /pmeds/unit_kinematics, waits for /pmeds/magnet_forces of
step k and the block's /pmeds/track_excitation, integrates the block (physics core: the
linear model exactly, the forces' nonlinear remainder held), publishes the next block's
kinematics and then /pmeds/vehicle_state for the block's steps. It publishes the run
configuration (/pmeds/run_config, transient local) and progress (/pmeds/run_status).

Stepping starts once the node's topics are connected and it is told to start: at once
with `autostart:=true`, else on SIGUSR1 (what the orchestrator sends when every node is up).
"""

from __future__ import annotations

import signal
import sys
import time
from typing import Any

import numpy as np
import rclpy
import yaml
from pmeds_msgs.msg import (
    ControlCommand,
    MagnetForces,
    RunConfig,
    RunStatus,
    TrackExcitation,
    UnitKinematics,
    VehicleState,
)
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from pmeds_ros.nodes.common import (
    CLOCK,
    CONTROL_COMMAND,
    DATA_QOS,
    LATCHED_QOS,
    MAGNET_FORCES,
    RUN_CONFIG,
    RUN_STATUS,
    TRACK_EXCITATION,
    UNIT_KINEMATICS,
    VEHICLE_STATE,
    TrackBuffer,
    announce_ready,
    connected,
    declare_common,
    load_context,
    pack,
    run_node,
    stamp,
    steady_timer,
    values,
)
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.control import CommandRejectedError, check_command
from pmeds_ros.physics.electromagnetics.magnet_forces import ForceSample, TouchdownError, check_gaps
from pmeds_ros.physics.simulation.monolithic import advance_block, block_gaps, block_rows, stepper
from pmeds_ros.physics.vehicles.vehicle import unit_kinematics


class DynamicsNode(Node):
    def __init__(self) -> None:
        super().__init__("pmeds_dynamics")
        declare_common(self)
        self.declare_parameter("rate", 0.0)  # x real time; 0: as fast as possible
        self.declare_parameter("autostart", True)
        self.declare_parameter("run_name", "run")
        self.ctx = load_context(self)
        run = self.ctx.scenario.run
        self.n_steps, self.h, self.h_ns = run.n_steps, run.time_step, self.ctx.time_step_ns
        self.rate = float(self.get_parameter("rate").value)
        self.block = run.coupling_steps
        self.vehicle = self.ctx.vehicle
        self.stepper = stepper(self.ctx.scenario, self.ctx.tables, self.vehicle)
        self.x: FloatArray = np.zeros(2 * self.vehicle.n_dof)  # (q, qdot) at step k
        self.k = -1  # not started
        self.done = False
        self.exit_code = 0
        self.start_requested = bool(self.get_parameter("autostart").value)
        self.status_every = max(1, round(0.1 / self.h))  # steps between progress reports
        self.next_status = 0
        self.forces: MagnetForces | None = None
        self.track = TrackBuffer(self.vehicle.n_units)
        self.controller = run.controller
        self.commands: dict[int, FloatArray] = {}  # lockstep: valid commands by step
        self.latest: tuple[int, FloatArray, float] | None = None  # free-running: (step, forces, wall time)
        self.rejected = 0
        self.waiting_since: float | None = None  # wall time the current block began waiting
        self.reported_wait = -1
        self.wall_start = time.perf_counter()
        self.kin_msg = UnitKinematics()
        self.kin_msg.header.frame_id = "world"

        self.pub_clock = self.create_publisher(Clock, CLOCK, DATA_QOS)
        self.pub_kin = self.create_publisher(UnitKinematics, UNIT_KINEMATICS, DATA_QOS)
        self.pub_state = self.create_publisher(VehicleState, VEHICLE_STATE, DATA_QOS)
        self.pub_status = self.create_publisher(RunStatus, RUN_STATUS, DATA_QOS)
        self.pub_config = self.create_publisher(RunConfig, RUN_CONFIG, LATCHED_QOS)
        self.sub_forces = self.create_subscription(MagnetForces, MAGNET_FORCES, self.on_forces, DATA_QOS)
        self.sub_track = self.create_subscription(TrackExcitation, TRACK_EXCITATION, self.on_track, DATA_QOS)
        self.inputs = [self.sub_forces, self.sub_track]
        if self.controller != "none":
            self.sub_command = self.create_subscription(ControlCommand, CONTROL_COMMAND, self.on_command, DATA_QOS)
            self.inputs.append(self.sub_command)
        self.watchdog = steady_timer(self, 0.25, self.check_waiting)
        self.minimum = int(self.get_parameter("expected_subscribers").value)
        self.announced = False
        self.ready_timer = steady_timer(self, 0.02, self.check_ready)
        signal.signal(signal.SIGUSR1, self.request_start)
        self.publish_config()

    # ---- process ----------------------------------------------------------------------
    def data_subscriptions(self) -> list[Any]:
        return self.inputs

    def finished(self) -> bool:
        return self.done

    def on_exit(self, interrupted: bool) -> int:
        if interrupted:
            return 130
        for pub in (self.pub_state, self.pub_status, self.pub_clock, self.pub_kin):
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))  # the recorder has it all
        return self.exit_code

    # ---- start-up ---------------------------------------------------------------------
    def request_start(self, *_: object) -> None:
        self.start_requested = True

    def check_ready(self) -> None:
        pubs = [self.pub_clock, self.pub_kin, self.pub_state]
        needed = self.inputs if self.controller == "lockstep" else self.inputs[:2]
        if not self.announced and connected(self, pubs, needed, self.minimum) and self.controller_listens():
            self.announced = True
            announce_ready(self)
        if self.announced and self.start_requested:
            self.destroy_timer(self.ready_timer)
            self.wall_start = time.perf_counter()
            self.publish_status(RunStatus.RUNNING, "")
            self.begin_step(0)

    def controller_listens(self) -> bool:
        """In lockstep the run starts only once a controller publishes commands and listens
        to the unit kinematics or the vehicle state (one subscriber more than the rig's own)
        so that it cannot miss the first step."""
        if self.controller != "lockstep":
            return True
        listeners = max(self.pub_kin.get_subscription_count(), self.pub_state.get_subscription_count())
        return bool(listeners >= self.minimum + 1)

    def publish_config(self) -> None:
        msg = RunConfig()
        run = self.ctx.scenario.run
        msg.run_name = str(self.get_parameter("run_name").value)
        msg.scenario = yaml.safe_dump(self.ctx.resolved, sort_keys=False)
        msg.seed = run.seed
        msg.time_step = run.time_step
        msg.n_steps = run.n_steps
        msg.coupling_steps = run.coupling_steps
        msg.speed = run.speed
        msg.dof_names = list(self.vehicle.dof_names)
        msg.unit_names = list(self.vehicle.unit_names)
        msg.controller_lockstep = self.controller == "lockstep"
        self.pub_config.publish(msg)

    # ---- stepping -----------------------------------------------------------------------
    def begin_step(self, k: int) -> None:
        """Publish the unit kinematics and the clock of block start k; forces for k come back."""
        self.k = k
        if self.rate > 0.0:
            delay = self.wall_start + k * self.h / self.rate - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        t = stamp(k, self.h_ns)
        n = self.vehicle.n_dof
        kin = unit_kinematics(self.vehicle, self.x[:n], self.x[n:])
        msg = self.kin_msg
        msg.header.stamp = t
        msg.step = k
        msg.height, msg.vertical_velocity = pack(kin.height), pack(kin.vertical_velocity)
        msg.lateral, msg.lateral_velocity = pack(kin.lateral), pack(kin.lateral_velocity)
        msg.relative_velocity = pack(kin.relative_velocity)
        self.pub_kin.publish(msg)
        self.pub_clock.publish(Clock(clock=t))  # the track node is a block ahead: not waited for
        self.waiting_since = time.perf_counter()

    def on_forces(self, msg: MagnetForces) -> None:
        if msg.step != self.k:
            self.get_logger().warning(f"ignoring forces for step {msg.step} while at step {self.k}")
            return
        self.forces = msg
        self.try_block()

    def on_track(self, msg: TrackExcitation) -> None:
        self.track.add(msg)
        self.try_block()

    def on_command(self, msg: ControlCommand) -> None:
        try:
            force = check_command(values(msg.force), self.vehicle.n_units, self.ctx.scenario.run.max_command)
            if self.controller == "lockstep" and msg.step != self.k:
                raise CommandRejectedError(f"it is for step {msg.step}; the rig waits for step {self.k}")
        except CommandRejectedError as exc:
            self.rejected += 1
            self.get_logger().warning(f"rejected /pmeds/control_command (step {msg.step}): {exc}")
            return
        if self.controller == "lockstep":
            self.commands[int(msg.step)] = force
            self.try_block()
        else:
            self.latest = (int(msg.step), force, time.perf_counter())

    def command_for(self, k: int) -> FloatArray | None:
        """The command to hold over the block from k; None: wait (lockstep) or none yet."""
        if self.controller == "lockstep":
            return self.commands.pop(k, None)
        return self.latest[1] if self.latest is not None else None

    def block_track(self) -> dict[str, FloatArray] | None:
        """The track rows of the current block, if received."""
        return self.track.rows(self.k, block_rows(self.k, self.block, self.n_steps))

    def missing(self, track: dict[str, FloatArray] | None) -> str | None:
        """What the current block still waits for (given its track rows), or None."""
        if self.forces is None:
            return MAGNET_FORCES
        if track is None:
            return TRACK_EXCITATION
        if self.controller == "lockstep" and self.k not in self.commands:
            return CONTROL_COMMAND
        return None

    def check_waiting(self) -> None:
        """Report a block that waits too long; in lockstep, stop when the command is late."""
        if self.done or self.waiting_since is None or self.k < 0:
            return
        waited = time.perf_counter() - self.waiting_since
        what = self.missing(self.block_track())
        if what is None:
            return
        if what == CONTROL_COMMAND and waited > self.ctx.scenario.run.command_timeout:
            message = (
                f"no valid {CONTROL_COMMAND} for step {self.k} within run.command_timeout "
                f"({self.ctx.scenario.run.command_timeout:g} s); {self.rejected} commands rejected so far"
            )
            self.get_logger().fatal(message)
            self.publish_status(RunStatus.FAILED, message)
            print(f"PMEDS_WAITING {what} {self.k} {waited:.1f}", flush=True)
            raise SystemExit(4)
        if waited > 1.0 and self.reported_wait != self.k:
            self.reported_wait = self.k
            print(f"PMEDS_WAITING {what} {self.k} {waited:.1f}", flush=True)
            self.get_logger().warning(f"step {self.k}: waiting for {what} for {waited:.1f} s")

    def try_block(self) -> None:
        msg, k = self.forces, self.k
        track = self.block_track()
        if msg is None or track is None or self.missing(track) is not None:
            return
        command = self.command_for(k)
        self.forces = None
        self.waiting_since = None
        n_units = self.vehicle.n_units
        inputs = np.hstack([track["vertical"], track["lateral"], track["lateral_velocity"]])
        sample = ForceSample(
            gap=values(msg.gap),
            gap_rate=values(msg.gap_rate),
            lift=values(msg.lift),
            lift_dgap=values(msg.lift_dgap),
            drag=values(msg.drag),
            drag_dgap=values(msg.drag_dgap),
            lateral=values(msg.lateral),
            lateral_damping=values(msg.lateral_damping),
            damping=values(msg.damping),
            damping_drelative_speed=values(msg.damping_drelative_speed),
            track_vertical_velocity=values(msg.track_vertical_velocity),
        )
        states, acc, self.x = advance_block(self.stepper, self.x, inputs, sample, command)
        if k < self.n_steps:
            # the next block's kinematics first: that is what the force node waits for
            self.begin_step(k + self.block)
        n = self.vehicle.n_dof
        state = VehicleState()
        state.header = msg.header
        state.header.frame_id = "world"
        state.step = k
        state.rows = states.shape[0]
        state.position, state.velocity = pack(states[:, :n]), pack(states[:, n:])
        state.acceleration = pack(acc)
        gaps = block_gaps(self.vehicle, states, inputs[: states.shape[0], :n_units])
        state.gap = pack(gaps)
        self.pub_state.publish(state)
        try:
            check_gaps(gaps, k)
        except TouchdownError as exc:
            self.get_logger().fatal(str(exc))
            self.publish_status(RunStatus.FAILED, str(exc))
            raise SystemExit(3) from exc
        if k >= self.next_status:
            self.next_status += self.status_every
            self.publish_status(RunStatus.RUNNING, "")
            print(f"PMEDS_PROGRESS {k * self.h:.3f} {self.real_time_factor():.3f}", flush=True)
        if k >= self.n_steps:
            self.publish_status(RunStatus.DONE, "")
            self.done = True

    def publish_status(self, state: int, message: str) -> None:
        msg = RunStatus()
        k = max(self.k, 0)
        msg.header.stamp = stamp(k, self.h_ns)
        msg.step = k
        msg.state = state
        msg.real_time_factor = self.real_time_factor()
        msg.rejected_commands = self.rejected
        msg.message = message
        self.pub_status.publish(msg)

    def real_time_factor(self) -> float:
        wall = time.perf_counter() - self.wall_start
        return max(self.k, 0) * self.h / wall if wall > 0 else 0.0


def main(argv: list[str] | None = None) -> int:
    return run_node(DynamicsNode, argv)


if __name__ == "__main__":
    sys.exit(main())
