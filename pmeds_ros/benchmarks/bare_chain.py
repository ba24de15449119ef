"""A bare ping-pong chain with the graph's topology and message sizes but no physics: the
yardstick for the graph's speed (`pmeds-ros bench graph`).

Five processes: `dynamics` publishes UnitKinematics and /clock at the first step of every
block of BLOCK steps and waits for MagnetForces and the track, then publishes the block's
VehicleState (BLOCK rows); `track` (the one subscriber of /clock, as in the rig) answers the
clock with TrackExcitation messages of SPAN steps, one message ahead, like the track node;
`forces` answers when it has both; `sink` subscribes to everything else (the recorder's load
without the writing) and `metrics` to
VehicleState (the metrics node's without the metrics). Same QoS, message loop (`runtime.make_loop`)
and priorities as the rig.
Run one role: python -m pmeds_ros.benchmarks.bare_chain ROLE N_STEPS N_DOF N_UNITS SPAN [BLOCK]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from pmeds_msgs.msg import MagnetForces, TrackExcitation, UnitKinematics, VehicleState
from rclpy.duration import Duration
from rclpy.publisher import Publisher
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock

from pmeds_ros.interface import topics
from pmeds_ros.interface.convert import field_names, pack
from pmeds_ros.interface.status import Ready, report
from pmeds_ros.nodes.base import stamp
from pmeds_ros.nodes.client import Client, graph_client
from pmeds_ros.nodes.runtime import make_loop
from pmeds_ros.physics.electromagnetics.magnet_forces import ForceSample
from pmeds_ros.physics.track.irregularity import UnitExcitation
from pmeds_ros.physics.vehicles.vehicle import Kinematics

# every topic of the chain is a data topic of the table (topics.DATA QoS), as in the rig
CLOCK, UNIT_KINEMATICS, TRACK_EXCITATION = topics.CLOCK.path, topics.UNIT_KINEMATICS.path, topics.TRACK_EXCITATION.path
MAGNET_FORCES, VEHICLE_STATE = topics.MAGNET_FORCES.path, topics.VEHICLE_STATE.path

H_NS = 1_000_000


def _filled(msg: Any, fields: list[str], n: int) -> Any:
    """Every field an array('d') of n values, as the rig's nodes fill them (convert.pack)."""
    for name in fields:
        setattr(msg, name, pack(np.full(n, 0.01)))
    return msg


@dataclass(frozen=True)
class Chain:
    """The chain's sizes: steps of the run, coordinates, magnet units, steps per track
    message (SPAN) and per block (BLOCK)."""

    n_steps: int
    n_dof: int
    n_units: int
    span: int
    block: int = 1


class Role:
    """One process of the chain: a graph client's node, the data subscriptions its
    FastLoop serves, and the last step the track messages received cover."""

    def __init__(self, client: Client, chain: Chain) -> None:
        self.client, self.node, self.chain = client, client.node, chain
        self.subs: list[Subscription] = []
        self.covered = -1

    def subscribe(self, path: str, callback: Any, raw: bool = False) -> Subscription:
        """A data subscription (the table's type and QoS) served by the loop."""
        sub = self.client.subscribe(path, callback, raw=raw)
        self.subs.append(sub)
        return sub

    def advertise(self, path: str) -> Publisher:
        return self.client.advertise(path)

    def on_track(self, msg: TrackExcitation) -> None:
        self.covered = max(self.covered, msg.step + msg.rows - 1)

    def run(self) -> None:
        """Serve the subscriptions until SIGINT."""
        loop = make_loop(self.node, self.subs)
        try:
            while self.client.ok() and loop.spin_once(0.05):
                pass
        finally:
            loop.destroy()


class Dynamics(Role):
    """Publishes /clock and UnitKinematics at a block's first step, then, once it has the
    block's forces and track, the block's VehicleState and the next block's start; times
    the whole run and prints `BENCH_RESULT <steps per second>`."""

    def __init__(self, client: Client, chain: Chain) -> None:
        super().__init__(client, chain)
        self.k, self.forces, self.done = -1, -1, False
        self.pub_clock = self.advertise(CLOCK)
        self.pub_kin = self.advertise(UNIT_KINEMATICS)
        self.pub_state = self.advertise(VEHICLE_STATE)
        self.kin = _filled(UnitKinematics(), list(field_names(Kinematics)), chain.n_units)
        self.vs = VehicleState()
        self.fill_state(chain.block)
        self.sub_forces = self.subscribe(MAGNET_FORCES, self.on_forces)
        self.sub_track = self.subscribe(TRACK_EXCITATION, self.on_track_dynamics)

    def fill_state(self, rows: int) -> None:
        _filled(self.vs, ["position", "velocity", "acceleration"], self.chain.n_dof * rows)
        self.vs.gap = pack(np.full(self.chain.n_units * rows, 0.01))
        self.vs.rows = rows

    def begin(self, k: int) -> None:
        self.k = k
        t = stamp(k, H_NS)
        self.pub_clock.publish(Clock(clock=t))
        self.kin.header.stamp, self.kin.step = t, k
        self.pub_kin.publish(self.kin)

    def advance(self) -> None:
        k, block, n_steps = self.k, self.chain.block, self.chain.n_steps
        if self.forces != k or self.covered < min(k + block, n_steps):
            return
        if k < n_steps:
            self.begin(k + block)
        rows = min(block, n_steps - k + 1)
        if rows != self.vs.rows:
            self.fill_state(rows)
        self.vs.header.stamp, self.vs.step = stamp(k, H_NS), k
        self.pub_state.publish(self.vs)
        if k >= n_steps:
            self.done = True

    def on_forces(self, msg: MagnetForces) -> None:
        if msg.step == self.k:
            self.forces = msg.step
            self.advance()

    def on_track_dynamics(self, msg: TrackExcitation) -> None:
        self.on_track(msg)
        self.advance()

    def run(self) -> None:
        loop = make_loop(self.node, self.subs)
        try:
            while not (
                self.pub_clock.get_subscription_count() >= 1
                and self.pub_kin.get_subscription_count() >= 2
                and self.pub_state.get_subscription_count() >= 2
                and self.sub_forces.get_publisher_count() >= 1
                and self.sub_track.get_publisher_count() >= 1
            ):
                loop.spin_once(0.02)
            time.sleep(1.0)  # let the others finish matching
            report(Ready(self.node.get_name()))
            start = time.perf_counter()
            self.begin(0)
            while not self.done:
                loop.spin_once(1.0)
            elapsed = time.perf_counter() - start
            print(f"BENCH_RESULT {self.chain.n_steps / elapsed:.3f}", flush=True)
            for pub in (self.pub_clock, self.pub_kin, self.pub_state):
                pub.wait_for_all_acked(Duration(seconds=5.0))
        finally:
            loop.destroy()


class Track(Role):
    """Answers the clock with TrackExcitation messages of SPAN steps, one message ahead."""

    def __init__(self, client: Client, chain: Chain) -> None:
        super().__init__(client, chain)
        self.pub = self.advertise(TRACK_EXCITATION)
        self.fields = list(field_names(UnitExcitation))
        self.msg = _filled(TrackExcitation(), self.fields, chain.n_units * (chain.span + 1))
        self.subscribe(CLOCK, self.on_clock)

    def send(self, k: int) -> None:
        rows = min(self.chain.span, self.chain.n_steps - k) + 1
        if rows != self.msg.rows:
            _filled(self.msg, self.fields, self.chain.n_units * rows)
        self.msg.header.stamp, self.msg.step, self.msg.rows = stamp(k, H_NS), k, rows
        self.pub.publish(self.msg)

    def on_clock(self, clock: Clock) -> None:
        k = round((clock.clock.sec * 1_000_000_000 + clock.clock.nanosec) / H_NS)
        span = self.chain.span
        if k % span:
            return  # spans are whole blocks, as the track node's
        if k == 0:
            self.send(0)
        if k + span < self.chain.n_steps:
            self.send(k + span)


class Forces(Role):
    """Answers each UnitKinematics with MagnetForces once the track covers its step."""

    def __init__(self, client: Client, chain: Chain) -> None:
        super().__init__(client, chain)
        self.pub = self.advertise(MAGNET_FORCES)
        self.out = _filled(MagnetForces(), list(field_names(ForceSample)), chain.n_units)
        self.waiting: list[int] = []
        self.subscribe(UNIT_KINEMATICS, self.on_kinematics)
        self.subscribe(TRACK_EXCITATION, self.on_track_forces)

    def answer(self) -> None:
        while self.waiting and self.waiting[0] <= self.covered:
            k = self.waiting.pop(0)
            self.out.header.stamp, self.out.step = stamp(k, H_NS), k
            self.pub.publish(self.out)

    def on_kinematics(self, m: UnitKinematics) -> None:
        self.waiting.append(m.step)
        self.answer()

    def on_track_forces(self, m: TrackExcitation) -> None:
        self.on_track(m)
        self.answer()


class Sink(Role):
    """Subscribes to every topic but /clock as raw bytes: the recorder's load without the
    writing (the recorder writes /clock from the unit kinematics' stamps)."""

    def __init__(self, client: Client, chain: Chain) -> None:
        super().__init__(client, chain)
        for path in (UNIT_KINEMATICS, TRACK_EXCITATION, MAGNET_FORCES, VEHICLE_STATE):
            self.subscribe(path, lambda data: None, raw=True)


class Metrics(Role):
    """Subscribes to VehicleState: the metrics node's load without the metrics."""

    def __init__(self, client: Client, chain: Chain) -> None:
        super().__init__(client, chain)
        self.subscribe(VEHICLE_STATE, lambda msg: None)


ROLES: dict[str, type[Role]] = {
    "dynamics": Dynamics,
    "track": Track,
    "forces": Forces,
    "sink": Sink,
    "metrics": Metrics,
}


def run_role(role: str, n_steps: int, n_dof: int, n_units: int, span: int, block: int = 1) -> int:
    """Run one role of the chain in this process until it is done (dynamics) or SIGINT."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role}; the roles: {', '.join(ROLES)}")
    with graph_client(f"bench_{role}") as client:
        ROLES[role](client, Chain(n_steps, n_dof, n_units, span, block)).run()
    return 0


if __name__ == "__main__":
    cli = argparse.ArgumentParser(description="one role of the bare chain (a bad command line exits 2)")
    cli.add_argument("role", choices=list(ROLES))
    cli.add_argument("numbers", nargs="+", type=int, metavar="N", help="N_STEPS N_DOF N_UNITS SPAN [BLOCK]")
    parsed = cli.parse_args()
    sys.exit(run_role(parsed.role, *parsed.numbers))
