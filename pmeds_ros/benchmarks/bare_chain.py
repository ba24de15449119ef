"""A bare ping-pong chain with the graph's topology and message sizes but no physics: the
yardstick for the graph's speed (`pmeds-ros bench graph`).

Five processes: `dynamics` publishes UnitKinematics and /clock at the first step of every
block of BLOCK steps and waits for MagnetForces and the track, then publishes the block's
VehicleState (BLOCK rows); `track` answers the clock with TrackExcitation messages of SPAN
steps, one message ahead, like the track node; `forces` answers when it has both; `sink`
subscribes to everything (the recorder's load without the writing) and `metrics` to
VehicleState (the metrics node's without the metrics). Same QoS, message loop (FastLoop)
and priorities as the rig.
Run one role: python -m pmeds_ros.benchmarks.bare_chain ROLE N_STEPS N_DOF N_UNITS SPAN [BLOCK]
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import numpy as np
import rclpy
from pmeds_msgs.msg import MagnetForces, TrackExcitation, UnitKinematics, VehicleState
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from pmeds_ros.interface import topics
from pmeds_ros.interface.convert import field_names, pack
from pmeds_ros.interface.status import Ready, report
from pmeds_ros.nodes.base import qos_profile, stamp
from pmeds_ros.nodes.runtime import FastLoop
from pmeds_ros.physics.electromagnetics.magnet_forces import ForceSample
from pmeds_ros.physics.track.irregularity import UnitExcitation
from pmeds_ros.physics.vehicles.vehicle import Kinematics

DATA_QOS = qos_profile(topics.DATA)
CLOCK, UNIT_KINEMATICS, TRACK_EXCITATION = topics.CLOCK.path, topics.UNIT_KINEMATICS.path, topics.TRACK_EXCITATION.path
MAGNET_FORCES, VEHICLE_STATE = topics.MAGNET_FORCES.path, topics.VEHICLE_STATE.path

H_NS = 1_000_000


def _filled(msg: object, fields: list[str], n: int) -> object:
    """Every field an array('d') of n values, as the rig's nodes fill them (convert.pack)."""
    for name in fields:
        setattr(msg, name, pack(np.full(n, 0.01)))
    return msg


ROLES = ("dynamics", "track", "forces", "sink", "metrics")


def run_role(role: str, n_steps: int, n_dof: int, n_units: int, span: int, block: int = 1) -> int:
    rclpy.init()
    node = Node(f"bench_{role}")
    subs: list[Any] = []
    state: dict[str, float] = {"k": -1, "done": 0, "covered": -1, "forces": -1}

    def on_track(msg: TrackExcitation) -> None:
        state["covered"] = max(state["covered"], msg.step + msg.rows - 1)

    try:
        if role == "dynamics":
            pub_clock = node.create_publisher(Clock, CLOCK, DATA_QOS)
            pub_kin = node.create_publisher(UnitKinematics, UNIT_KINEMATICS, DATA_QOS)
            pub_state = node.create_publisher(VehicleState, VEHICLE_STATE, DATA_QOS)
            kin = _filled(UnitKinematics(), list(field_names(Kinematics)), n_units)
            vs = VehicleState()

            def fill_state(rows: int) -> None:
                _filled(vs, ["position", "velocity", "acceleration"], n_dof * rows)
                vs.gap = pack(np.full(n_units * rows, 0.01))
                vs.rows = rows

            fill_state(block)

            def begin(k: int) -> None:
                state["k"] = k
                t = stamp(k, H_NS)
                pub_clock.publish(Clock(clock=t))
                kin.header.stamp, kin.step = t, k  # type: ignore[attr-defined]
                pub_kin.publish(kin)

            def advance() -> None:
                k = int(state["k"])
                if state["forces"] != k or state["covered"] < min(k + block, n_steps):
                    return
                if k < n_steps:
                    begin(k + block)
                rows = min(block, n_steps - k + 1)
                if rows != vs.rows:
                    fill_state(rows)
                vs.header.stamp, vs.step = stamp(k, H_NS), k
                pub_state.publish(vs)
                if k >= n_steps:
                    state["done"] = 1

            def on_forces(msg: MagnetForces) -> None:
                if msg.step == state["k"]:
                    state["forces"] = msg.step
                    advance()

            def on_track_dynamics(msg: TrackExcitation) -> None:
                on_track(msg)
                advance()

            sub = node.create_subscription(MagnetForces, MAGNET_FORCES, on_forces, DATA_QOS)
            sub_track = node.create_subscription(TrackExcitation, TRACK_EXCITATION, on_track_dynamics, DATA_QOS)
            loop = FastLoop(node, [sub, sub_track])
            while not (
                pub_clock.get_subscription_count() >= 2
                and pub_kin.get_subscription_count() >= 2
                and pub_state.get_subscription_count() >= 2
                and sub.get_publisher_count() >= 1
                and sub_track.get_publisher_count() >= 1
            ):
                loop.spin_once(0.02)
            time.sleep(1.0)  # let the others finish matching
            report(Ready(node.get_name()))
            start = time.perf_counter()
            begin(0)
            while not state["done"]:
                loop.spin_once(1.0)
            elapsed = time.perf_counter() - start
            print(f"BENCH_RESULT {n_steps / elapsed:.3f}", flush=True)
            for pub in (pub_clock, pub_kin, pub_state):
                pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
        elif role == "track":
            pub = node.create_publisher(TrackExcitation, TRACK_EXCITATION, DATA_QOS)
            fields = list(field_names(UnitExcitation))
            msg = _filled(TrackExcitation(), fields, n_units * (span + 1))

            def send(k: int) -> None:
                rows = min(span, n_steps - k) + 1
                if rows != msg.rows:  # type: ignore[attr-defined]
                    _filled(msg, fields, n_units * rows)
                msg.header.stamp, msg.step, msg.rows = stamp(k, H_NS), k, rows  # type: ignore[attr-defined]
                pub.publish(msg)

            def on_clock(clock: Clock) -> None:
                k = round((clock.clock.sec * 1_000_000_000 + clock.clock.nanosec) / H_NS)
                if k % span:
                    return  # spans are whole blocks, as the track node's
                if k == 0:
                    send(0)
                if k + span < n_steps:
                    send(k + span)

            subs.append(node.create_subscription(Clock, CLOCK, on_clock, DATA_QOS))
        elif role == "forces":
            pub = node.create_publisher(MagnetForces, MAGNET_FORCES, DATA_QOS)
            out = _filled(MagnetForces(), list(field_names(ForceSample)), n_units)
            waiting: list[int] = []

            def answer() -> None:
                while waiting and waiting[0] <= state["covered"]:
                    k = waiting.pop(0)
                    out.header.stamp, out.step = stamp(k, H_NS), k  # type: ignore[attr-defined]
                    pub.publish(out)

            def on_kinematics(m: UnitKinematics) -> None:
                waiting.append(m.step)
                answer()

            def on_track_forces(m: TrackExcitation) -> None:
                on_track(m)
                answer()

            subs.append(node.create_subscription(UnitKinematics, UNIT_KINEMATICS, on_kinematics, DATA_QOS))
            subs.append(node.create_subscription(TrackExcitation, TRACK_EXCITATION, on_track_forces, DATA_QOS))
        elif role == "sink":
            for msgtype, topic in (
                (Clock, CLOCK),
                (UnitKinematics, UNIT_KINEMATICS),
                (TrackExcitation, TRACK_EXCITATION),
                (MagnetForces, MAGNET_FORCES),
                (VehicleState, VEHICLE_STATE),
            ):
                subs.append(node.create_subscription(msgtype, topic, lambda data: None, DATA_QOS, raw=True))
        elif role == "metrics":
            subs.append(node.create_subscription(VehicleState, VEHICLE_STATE, lambda msg: None, DATA_QOS))
        else:
            raise ValueError(f"unknown role {role}; the roles: {', '.join(ROLES)}")
        if subs:
            loop = FastLoop(node, subs)
            while rclpy.ok() and loop.spin_once(0.05):
                pass
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    cli = argparse.ArgumentParser(description="one role of the bare chain (a bad command line exits 2)")
    cli.add_argument("role", choices=ROLES)
    cli.add_argument("numbers", nargs="+", type=int, metavar="N", help="N_STEPS N_DOF N_UNITS SPAN [BLOCK]")
    parsed = cli.parse_args()
    sys.exit(run_role(parsed.role, *parsed.numbers))
