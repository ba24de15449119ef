"""The fixed-step integrator: exact for the linear part, convergence under step halving at
the scheme's order, a magnet unit's free decay at its damping ratio, and `integrate_block`
against the plain step-by-step recursion on the blocks of real runs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation import block_step
from pmeds_ros.physics.simulation.block_step import Rig, advance_block, build_rig, build_vehicle, forces_at
from pmeds_ros.physics.simulation.integrator import Discretisation, discretise, integrate_block
from pmeds_ros.physics.simulation.monolithic import prepare, simulate
from pmeds_ros.physics.track.irregularity import UnitExcitation
from pmeds_ros.physics.vehicles.linear_model import LinearModel, linearise, modes, remainder_force


def oscillator(m: float, c: float, k: float) -> LinearModel:
    one = np.ones((1, 1))
    return LinearModel(
        ("z",), m * one, c * one, k * one, one.copy(), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    )


def test_step_is_exact_for_a_linear_oscillator() -> None:
    """Mass on a spring with a held force and a ramped input: the closed form."""
    m, k, f0, f1 = 2.0, 800.0, 3.0, 40.0  # kg, N/m, N, N/s
    h, z0, v0 = 0.05, 0.01, -0.2
    d = discretise(oscillator(m, 0.0, k), h)
    inputs = np.array([[0.0], [f1 * h]])  # u = f1 t through B = 1
    x = integrate_block(d, np.array([z0, v0]), inputs, np.array([f0]))[-1]
    w = np.sqrt(k / m)
    a, b = z0 - f0 / k, (v0 - f1 / k) / w  # z'' + w^2 z = (f0 + f1 t)/m; particular (f0 + f1 t)/k
    z = a * np.cos(w * h) + b * np.sin(w * h) + (f0 + f1 * h) / k
    v = -a * w * np.sin(w * h) + b * w * np.cos(w * h) + f1 / k
    assert x[0] == pytest.approx(z, rel=1e-12) and x[1] == pytest.approx(v, rel=1e-12)


def test_free_decay_of_a_damped_oscillator_has_its_damping_ratio() -> None:
    """Logarithmic decrement over many periods equals 2 pi zeta / sqrt(1 - zeta^2)."""
    m, k, zeta = 47.0, 1.4e6, 0.054
    c = 2.0 * zeta * np.sqrt(k * m)
    h = 1e-3
    d = discretise(oscillator(m, c, k), h)
    steps = 2000
    states = integrate_block(d, np.array([0.0, 0.1]), np.zeros((steps + 1, 1)), np.zeros(1))
    z = states[:, 0]
    peaks = [i for i in range(1, steps) if z[i] > z[i - 1] and z[i] >= z[i + 1] and z[i] > 0]
    # parabolic interpolation of the sampled peaks
    values = []
    for i in peaks[:8]:
        y0, y1, y2 = z[i - 1], z[i], z[i + 1]
        values.append(y1 - 0.125 * (y2 - y0) ** 2 / (y2 - 2 * y1 + y0))
    decrement = np.log(values[0] / values[-1]) / (len(values) - 1)
    assert decrement == pytest.approx(2 * np.pi * zeta / np.sqrt(1 - zeta**2), rel=2e-3)


@pytest.fixture(scope="module")
def unit_setup() -> tuple[Scenario, ForceTables]:
    scenario = load_scenario(overrides=["run.duration=0.4", "run.settle_time=0.1"])[0]
    return scenario, load_tables(scenario.electromagnetics)


def still_track(steps: int, n_units: int) -> UnitExcitation:
    zeros = np.zeros((steps + 1, n_units))
    return UnitExcitation(zeros, zeros, zeros, zeros)


def magnet_free_decay(scenario: Scenario, tables: ForceTables, h: float, coupling: int, duration: float) -> FloatArray:
    """Single-unit rig (damped) released from a 1 mm magnet offset with the nonlinear
    forces: the state at t = duration for step h and the remainder held `coupling` steps."""
    run = dataclasses.replace(scenario.run, time_step=h, duration=duration, coupling_steps=coupling)
    sc = dataclasses.replace(scenario, run=run)
    s = build_rig(sc, tables)
    n = s.vehicle.n_dof
    steps = round(duration / h)
    track = still_track(steps, s.vehicle.n_units)
    u = np.zeros((steps + 1, 3 * s.vehicle.n_units))
    x = np.zeros(2 * n)
    x[1] = 1e-3  # magnet 1 mm up: the gap and the spring are off trim
    for k in range(0, steps, coupling):
        sample = forces_at(s, x, track, k)
        _, _, x = advance_block(s, x, u[k : k + coupling + 1], sample)
    return x


def test_free_decay_of_the_magnet_unit_has_its_modal_damping(unit_setup: tuple[Scenario, ForceTables]) -> None:
    """The single-unit rig released in its magnet mode (0.05 mm), with the nonlinear forces
    in the loop every step: the logarithmic decrement of the modal coordinate matches the
    mode's damping ratio from the linearisation (the end-field plates' damping)."""
    scenario, tables = unit_setup
    s = build_rig(scenario, tables)
    magnet = max(modes(s.model), key=lambda m: m.frequency)
    n = s.vehicle.n_dof
    steps = 300
    x = np.zeros(2 * n)
    x[:n] = 5e-5 * magnet.shape / np.max(np.abs(magnet.shape))
    track = still_track(steps, 1)
    u = np.zeros((steps + 1, 3))
    eta = np.empty(steps + 1)
    for k in range(steps + 1):
        eta[k] = magnet.shape @ s.model.mass @ x[:n]
        if k < steps:
            _, _, x = advance_block(s, x, u[k : k + 2], forces_at(s, x, track, k))
    peaks = [i for i in range(1, steps) if eta[i] > eta[i - 1] and eta[i] >= eta[i + 1] and eta[i] > 0]
    values = [eta[i] - 0.125 * (eta[i + 1] - eta[i - 1]) ** 2 / (eta[i + 1] - 2 * eta[i] + eta[i - 1]) for i in peaks]
    decrement = np.log(values[0] / values[5]) / 5
    zeta = magnet.damping_ratio
    assert 0.02 < zeta < 0.2  # lightly damped by the plates
    assert decrement == pytest.approx(2 * np.pi * zeta / np.sqrt(1 - zeta**2), rel=0.03)


def test_step_halving_converges_at_first_order_in_the_held_remainder(unit_setup: tuple[Scenario, ForceTables]) -> None:
    """Nonlinear magnet forces held over each step (zero-order hold of the remainder):
    successive differences under step halving shrink by 2 (first order)."""
    scenario, tables = unit_setup
    results = [magnet_free_decay(scenario, tables, h, 1, 0.2) for h in (2e-3, 1e-3, 5e-4, 2.5e-4)]
    diffs = [np.linalg.norm(results[i] - results[i + 1]) for i in range(3)]
    ratios = [diffs[i] / diffs[i + 1] for i in range(2)]
    assert all(1.8 < r < 2.4 for r in ratios), ratios
    assert abs(ratios[1] - 2.0) < abs(ratios[0] - 2.0)  # tending to the asymptotic order


def test_linear_part_is_exact_whatever_the_step(unit_setup: tuple[Scenario, ForceTables]) -> None:
    """With the remainder zero (the linear model alone) the state after 0.2 s is the same
    for every step size, to round-off: the scheme has no error of its own in the linear part."""
    scenario, tables = unit_setup
    vehicle = build_vehicle(scenario, tables)
    model = linearise(vehicle, tables, scenario.run.speed)
    x0 = np.zeros(2 * model.n_dof)
    x0[1] = 1e-3
    ends = []
    for h in (2e-3, 1e-3, 2.5e-4):
        d = discretise(model, h)
        steps = round(0.2 / h)
        ends.append(integrate_block(d, x0, np.zeros((steps + 1, model.n_inputs)), np.zeros(model.n_dof))[-1])
    np.testing.assert_allclose(ends[0], ends[2], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ends[1], ends[2], rtol=1e-9, atol=1e-12)


def test_remainder_is_zero_at_trim(unit_setup: tuple[Scenario, ForceTables]) -> None:
    scenario, tables = unit_setup
    s = build_rig(scenario, tables)
    sample = forces_at(s, np.zeros(2 * s.vehicle.n_dof), still_track(0, 1), 0)
    r = remainder_force(s.model, s.vehicle, np.zeros(2), sample, np.zeros(1))
    assert np.max(np.abs(r)) < 1e-6 * s.vehicle.trim_lift[0]


def recursion(d: Discretisation, x0: FloatArray, inputs: FloatArray, force: FloatArray, m: int) -> FloatArray:
    """The reference, the loop written out: x_{j+1} = Phi x_j + G0 u_j + G1 u_{j+1} + Gr r
    one step at a time, with G0 and G1 over all m inputs (zero for those that drive
    nothing, checked against B in `recorded`)."""
    g0, g1 = np.zeros((m, x0.size)), np.zeros((m, x0.size))
    used = d.used_inputs.size
    g0[d.used_inputs], g1[d.used_inputs] = d.drive_map[:used], d.drive_map[used:]
    states = np.empty((inputs.shape[0], x0.size))
    states[0] = x0
    x = x0
    for j in range(inputs.shape[0] - 1):
        x = d.transition @ x + inputs[j] @ g0 + inputs[j + 1] @ g1 + force @ d.held_map
        states[j + 1] = x
    return states


Block = tuple[FloatArray, FloatArray, FloatArray]


def run_blocks(scenario: Scenario, tables: ForceTables) -> tuple[Rig, list[Block]]:
    """The (x0, inputs, force) of every block `simulate` integrates in a run of the scenario."""
    prepared = prepare(scenario, tables)
    blocks: list[Block] = []

    def recording(d: Discretisation, x0: FloatArray, inputs: FloatArray, force: FloatArray) -> FloatArray:
        blocks.append((x0.copy(), inputs.copy(), force.copy()))
        return integrate_block(d, x0, inputs, force)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(block_step, "integrate_block", recording)
        simulate(scenario, tables, prepared=prepared)
    return prepared[0], blocks


@pytest.fixture(scope="module", params=["car", "unit"])
def recorded(request: pytest.FixtureRequest) -> tuple[Discretisation, list[Block], int]:
    """A run's blocks from its start (the car at 110 m/s, 0.6 s, blocks of 10 steps; the
    single unit at 80 m/s, 0.35 s, blocks of 7) and the number of track inputs."""
    name, speed, duration, coupling = {"car": ("vehicle", 110.0, 0.6, 10), "unit": ("single_unit", 80.0, 0.35, 7)}[
        request.param
    ]
    scenario = load_scenario(CONFIG_DIR / f"{name}.yaml")[0]
    run = dataclasses.replace(scenario.run, speed=speed, duration=duration, settle_time=0.0, coupling_steps=coupling)
    scenario = dataclasses.replace(scenario, run=run)
    s, blocks = run_blocks(scenario, load_tables(scenario.electromagnetics))
    d, b = s.discrete, s.model.input_map
    unused = np.setdiff1d(np.arange(b.shape[1]), d.used_inputs)
    assert np.all(b[:, unused] == 0) and np.all(np.any(b[:, d.used_inputs] != 0, axis=0))
    assert len(blocks) >= 40
    return d, blocks, b.shape[1]


def assert_close_per_coordinate(got: FloatArray, expected: FloatArray, rel: float) -> float:
    """|got - expected| <= rel * max |expected| column by column (every state coordinate on
    its own scale, however small); returns the worst such ratio."""
    assert got.shape == expected.shape
    scale = np.max(np.abs(expected), axis=0)
    error = np.max(np.abs(got - expected), axis=0)
    assert np.all(error <= rel * scale), np.max(error / np.where(scale > 0, scale, np.inf))
    return float(np.max(error / np.where(scale > 0, scale, 1.0)))


def test_blocks_of_a_run_match_the_step_by_step_recursion(recorded: tuple[Discretisation, list[Block], int]) -> None:
    """Every block of the run's start (the first ones from rest, with some coordinates
    1e-11 of the largest), at full length and cut short (N = 0, 1, 4 steps, as the
    run's last block can be), and blocks of 30 steps made of consecutive ones: 1e-9 of
    each coordinate's largest value in the block."""
    d, blocks, m = recorded
    cases = [(x0, inputs[:rows], force) for x0, inputs, force in blocks for rows in (inputs.shape[0], 1, 2, 5)]
    for k in range(0, len(blocks) - 3, 9):  # a longer block: three consecutive blocks' inputs, the first's force
        x0, _, force = blocks[k]
        inputs = np.concatenate([blocks[k][1][:-1], blocks[k + 1][1][:-1], blocks[k + 2][1]])
        cases.append((x0, inputs, force))
    worst = 0.0
    for x0, inputs, force in cases:
        got = integrate_block(d, x0, inputs, force)
        assert np.array_equal(got[0], x0)
        worst = max(worst, assert_close_per_coordinate(got, recursion(d, x0, inputs, force, m), 1e-9))
    assert worst < 1e-12  # the same recursion: round-off only


def test_a_one_row_block_is_its_first_state(recorded: tuple[Discretisation, list[Block], int]) -> None:
    d, blocks, _ = recorded
    x0, inputs, force = blocks[5]
    states = integrate_block(d, x0, inputs[:1], force)
    assert states.shape == (1, x0.size) and np.array_equal(states[0], x0)


def test_integrate_block_is_a_pure_function_of_the_values(recorded: tuple[Discretisation, list[Block], int]) -> None:
    """The same values give the same bits, called again and with the arrays in other
    memory layouts (strided views, Fortran order), as the node graph and the monolithic
    runner pass them."""
    d, blocks, _ = recorded
    x0, inputs, force = blocks[len(blocks) // 2]
    first = integrate_block(d, x0, inputs, force)
    assert np.array_equal(integrate_block(d, x0, inputs, force), first)
    strided_x0 = np.repeat(x0, 2)[::2]
    strided_force = np.repeat(force, 3)[1::3]
    fortran_inputs = np.asfortranarray(inputs)
    shifted_inputs = np.zeros((inputs.shape[0], inputs.shape[1] + 1))[:, 1:]
    shifted_inputs[:] = inputs
    assert not strided_x0.flags.c_contiguous and not fortran_inputs.flags.c_contiguous
    assert np.array_equal(integrate_block(d, strided_x0, fortran_inputs, strided_force), first)
    assert np.array_equal(integrate_block(d, strided_x0, shifted_inputs, strided_force), first)
