"""The physics ends a run with a named event: the step, the unit and the mode that built
up, checked at every physics step (not only at the coupling steps) and before the next
block's forces are looked up, so the force tables' range is never what stops a run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pmeds_ros.config import load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.scenario import GapLimits, Scenario
from pmeds_ros.physics.simulation.block_step import advance_block, block_gaps, build_rig, check_limits, forces_at
from pmeds_ros.physics.simulation.gap_events import GapEventError, dominant_mode
from pmeds_ros.physics.simulation.monolithic import run_blocks
from pmeds_ros.physics.track.irregularity import UnitExcitation
from pmeds_ros.physics.vehicles.linear_model import modes


@pytest.fixture(scope="module")
def unit_setup() -> tuple[Scenario, ForceTables]:
    scenario = load_scenario(overrides=["run.duration=0.1", "run.settle_time=0.0", "run.coupling_steps=10"])[0]
    return scenario, load_tables(scenario.electromagnetics)


def still_track(steps: int) -> UnitExcitation:
    zeros = np.zeros((steps + 1, 1))
    return UnitExcitation(zeros, zeros, zeros, zeros)


@pytest.mark.parametrize("velocity,event", [(-8.0, "touchdown"), (8.0, "lift-off")])
def test_a_magnet_thrown_from_trim_ends_the_run_at_the_step_it_reaches_the_limit(
    unit_setup: tuple[Scenario, ForceTables], velocity: float, event: str
) -> None:
    """The magnet starts at trim (19 mm) at +-8 m/s: it reaches 3 mm (or 45 mm) a few steps
    into its block. The event's step is the first step whose gap, computed here from the
    states, is past the limit, and the mode is the magnet's own (28 Hz)."""
    scenario, tables = unit_setup
    s = build_rig(scenario, tables)
    n = s.vehicle.n_dof
    x = np.zeros(2 * n)
    x[n + 1] = velocity  # magnet, m/s
    track = still_track(10)
    states, _, following = advance_block(s, x, np.zeros((11, 3)), forces_at(s, x, track))
    gaps = block_gaps(s.vehicle, states, track.vertical[:10])
    limits = scenario.limits
    past = gaps[:, 0] <= limits.touchdown_gap if velocity < 0 else gaps[:, 0] >= limits.liftoff_gap
    assert not past[0] and past.any()  # inside the block, after its coupling step
    with pytest.raises(GapEventError) as caught:
        check_limits(s, 500, states, gaps, following, track.vertical)
    e = caught.value
    assert (e.event, e.step, e.unit) == (event, 500 + int(np.argmax(past)), "unit")
    assert e.built_up.mode.dominant == ("magnet_z",)
    assert 20.0 < e.built_up.mode.frequency < 40.0
    assert f"{event} of magnet unit unit at step {e.step}" in str(e) and "magnet_z" in str(e)


def test_the_next_blocks_first_state_is_checked_before_its_forces(unit_setup: tuple[Scenario, ForceTables]) -> None:
    """A block whose own steps are clear but whose last state (the next block's first,
    where the force node looks up the tables) is past the limit ends the run there."""
    scenario, tables = unit_setup
    s = build_rig(scenario, tables)
    n = s.vehicle.n_dof
    states = np.zeros((10, 2 * n))
    following = np.zeros(2 * n)
    following[1] = scenario.limits.touchdown_gap - s.vehicle.trim_heights[0]  # magnet down onto the limit
    gaps = block_gaps(s.vehicle, states, np.zeros((10, 1)))
    check_limits(s, 0, states, gaps, following, np.zeros((10, 1)))  # the run's last row: no next
    with pytest.raises(GapEventError, match="touchdown of magnet unit unit at step 10"):
        check_limits(s, 0, states, gaps, following, np.zeros((11, 1)))


def test_the_mode_found_is_the_one_whose_energy_the_state_holds(unit_setup: tuple[Scenario, ForceTables]) -> None:
    """A state built from two modes, with 90 % of its energy in the body mode: that mode,
    and its share to 1e-9 (the modes are M-orthogonal, so the energies add)."""
    scenario, tables = unit_setup
    s = build_rig(scenario, tables)
    body, magnet = modes(s.model)[:2]
    w_body = 2 * np.pi * body.frequency
    q = np.sqrt(2 * 0.9) / w_body * body.shape  # energy 0.9 as displacement
    qdot = np.sqrt(2 * 0.1) * magnet.shape  # energy 0.1 as velocity
    found = dominant_mode(s.model, q, qdot)
    assert found.mode.frequency == body.frequency
    assert found.share == pytest.approx(0.9, abs=1e-9)


def test_the_undamped_body_mode_is_named_when_it_drives_the_magnet_out() -> None:
    """The seed's rig over the railway spectrum it used to run on (German low interference,
    2.6 mm r.m.s.): the body mode (2.5 Hz, damping ratio 0.004) builds up and the run ends
    as a named event, not a table-range error (measured: touchdown at step 9643 at 110 m/s,
    99 % of the energy in the body mode)."""
    scenario = load_scenario(
        overrides=["run.duration=60", "run.speed=110", "track.vertical=german_low_vertical", "track.scale=1.0"]
    )[0]
    tables = load_tables(scenario.electromagnetics)
    with pytest.raises(GapEventError) as caught:
        for _ in run_blocks(scenario, tables):
            pass
    e = caught.value
    assert e.built_up.mode.dominant == ("body_z",) and 2.0 < e.built_up.mode.frequency < 3.0
    assert e.built_up.share > 0.5


def test_limits_outside_the_tables_are_refused() -> None:
    with pytest.raises(ValueError, match=r"must lie inside the force tables' gaps \[0.003, 0.045\]"):
        load_scenario(overrides=["limits.touchdown_gap=0.002"])
    with pytest.raises(ValueError, match="must be smaller than liftoff_gap"):
        GapLimits(touchdown_gap=0.02, liftoff_gap=0.01)
    assert dataclasses.replace(GapLimits(), touchdown_gap=0.005).touchdown_gap == 0.005
