"""The graph's exchange in one process, without middleware: the track node's chunks, the
dynamics' kinematics and the force node's forces through the real message types and
their CDR serialisation, the lockstep class and the block step, driven as the nodes
drive them. It equals the monolithic runner bit for bit, a gap event included; the graph
tests (tests/nodes/test_graph.py) check the same across processes."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from pmeds_msgs.msg import MagnetForces, TrackExcitation, UnitKinematics
from rclpy.serialization import deserialize_message, serialize_message

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.interface.convert import fill, unpack
from pmeds_ros.interface.lockstep import Lockstep, TrackBuffer
from pmeds_ros.nodes.context import default_track_blocks
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.electromagnetics.magnet_forces import ForceSample
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import (
    BlockStep,
    block_rows,
    build_rig,
    excitation,
    kinematics,
    step_block,
    unit_forces_at,
)
from pmeds_ros.physics.simulation.gap_events import GapEventError
from pmeds_ros.physics.simulation.monolithic import run_blocks
from pmeds_ros.physics.track.irregularity import UnitExcitation
from pmeds_ros.physics.vehicles.vehicle import Kinematics


def wire(msg: Any) -> Any:
    """`msg` as a subscriber receives it: serialised to CDR and back."""
    return deserialize_message(serialize_message(msg), type(msg))


@dataclass
class Ended:
    """How a run ended: its last block and its gap event, if any."""

    blocks: list[BlockStep]
    event: GapEventError | None


def exchanged(scenario: Scenario) -> Iterator[BlockStep]:
    """The run as the nodes run it, in one process: raises the gap event after its block."""
    tables = load_tables(scenario.electromagnetics)
    run = scenario.run
    rig = build_rig(scenario, tables)  # the dynamics node's
    source = excitation(scenario, build_rig(scenario, tables).vehicle)  # the track node's own vehicle
    span = default_track_blocks(run.coupling_steps, run.time_step) * run.coupling_steps
    lockstep = Lockstep(run.n_steps, run.coupling_steps, rig.vehicle.n_units)
    force_track = TrackBuffer()

    def track_message(k: int) -> None:
        rows = block_rows(k, span, run.n_steps)
        msg = fill(TrackExcitation(), source.rows(k, rows))
        msg.step, msg.rows = k, rows
        received = wire(msg)
        for buffer_add in (lockstep.add_track, force_track.add):
            buffer_add(int(received.step), unpack(UnitExcitation, received, rows=int(received.rows)))

    x = np.zeros(2 * rig.vehicle.n_dof)
    k: int | None = lockstep.start()
    while k is not None:
        if k % span == 0:  # the track node, on /clock: one message ahead
            if k == 0:
                track_message(0)
            if k + span < run.n_steps:
                track_message(k + span)
        kin = fill(UnitKinematics(), kinematics(rig, x))
        kin.step = k
        kin = wire(kin)
        rows = force_track.rows(k, 1)
        assert rows is not None
        forces = fill(MagnetForces(), unit_forces_at(tables, run.speed, unpack(Kinematics, kin), rows))
        forces.step = kin.step
        forces = wire(forces)
        assert lockstep.add_forces(int(forces.step), unpack(ForceSample, forces)) is None
        block = lockstep.take()
        assert block is not None and block.step == k
        b = step_block(rig, k, x, block.track, block.forces, block.command)
        yield b
        if b.event is not None:
            raise b.event
        x = b.next_state
        k = lockstep.advance()
    assert lockstep.done


def collect(blocks: Iterator[BlockStep]) -> Ended:
    out: list[BlockStep] = []
    try:
        for b in blocks:
            out.append(b)
    except GapEventError as exc:
        return Ended(out, exc)
    return Ended(out, None)


CASES = {
    "single unit": ("single_unit.yaml", ["run.duration=2"]),
    "car": ("vehicle.yaml", ["run.duration=0.5", "run.settle_time=0.1", "run.speed=110"]),
    # a touchdown limit just below the trim gap: a gap event a few blocks in
    "gap event": ("single_unit.yaml", ["run.duration=2", "limits.touchdown_gap=0.0188"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_exchange_equals_the_monolithic_runner_bit_for_bit(case: str) -> None:
    file, overrides = CASES[case]
    scenario = load_scenario(CONFIG_DIR / file, overrides)[0]
    graph = collect(exchanged(scenario))
    mono = collect(run_blocks(scenario, load_tables(scenario.electromagnetics)))
    assert len(graph.blocks) == len(mono.blocks) > 1
    for g, m in zip(graph.blocks, mono.blocks, strict=True):
        assert g.first == m.first
        for name in ("states", "acceleration", "gap", "next_state"):
            assert getattr(g, name).tobytes() == getattr(m, name).tobytes(), (case, g.first, name)
    assert (graph.event is None) == (mono.event is None) == (case != "gap event")
    if graph.event is not None and mono.event is not None:
        assert str(graph.event) == str(mono.event)
        last = graph.blocks[-1]
        assert last.event is not None and last.first <= graph.event.step < last.first + last.states.shape[0] + 1
    else:
        assert graph.blocks[-1].first == scenario.run.n_steps  # the run's last step is its own block
