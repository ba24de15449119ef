"""The lift's heave damping (physics/electromagnetics/heave_dynamics.py) in the force
tables, the unit forces, the linear model and the remainder."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.electromagnetics.heave_dynamics import heave_damping_limit
from pmeds_ros.physics.electromagnetics.magnet_forces import unit_forces
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.linear_model import linearise, remainder_force


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(CONFIG_DIR / "single_unit.yaml")[0]


@pytest.fixture(scope="module")
def tables(scenario: Scenario) -> ForceTables:
    return load_tables(scenario.electromagnetics)


def test_the_table_holds_the_physics_cores_heave_damping(scenario: Scenario, tables: ForceTables) -> None:
    em = scenario.electromagnetics
    for gap, speed in ((tables.gaps[16], float(tables.speeds[40])), (0.0190, 80.0), (0.0120, 20.0)):
        expected, _ = heave_damping_limit(em.array, em.track.plate(), float(gap), speed, em.spectral)
        got = float(tables.evaluate(np.array([gap]), speed, np.zeros(1)).heave_damping[0])
        # at a node the table is the core's value; between nodes its cubic interpolation
        assert got == pytest.approx(expected, rel=1e-9 if gap == tables.gaps[16] else 0.01), (gap, speed)


def test_the_lift_falls_by_the_heave_damping_times_the_gap_rate(tables: ForceTables) -> None:
    gap, rate = np.array([0.019]), 0.05  # m, m/s
    still = unit_forces(tables, 80.0, gap, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
    # the gap opens at `rate` whether the magnet rises or the track falls
    rising = unit_forces(
        tables, 80.0, gap, np.full(1, rate), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    )
    falling = unit_forces(
        tables, 80.0, gap, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.full(1, -rate), np.zeros(1)
    )
    c = float(tables.evaluate(gap, 80.0, np.zeros(1)).heave_damping[0])
    assert c < 0  # at 80 m/s the lift's heave damping is negative (test_heave_dynamics)
    assert float(rising.lift[0] - still.lift[0]) == pytest.approx(-c * rate, rel=1e-12)
    assert float(falling.lift[0]) == float(rising.lift[0])


def test_the_linear_model_is_the_single_units_hand_assembled_two_mass_model(
    scenario: Scenario, tables: ForceTables
) -> None:
    """Body (1400 kg) on the spring and the plates above the magnet (47 kg), the magnet
    on the levitation's stiffness and heave damping, assembled here by hand."""
    v = float(scenario.run.speed)
    vehicle = build_vehicle(scenario, tables)
    f = tables.evaluate(vehicle.trim_heights, v, np.zeros(1))
    k_lev, c_plate, c_lift = -f.lift_dgap[0], -f.damping_drelative_speed[0], f.heave_damping[0]
    spec = scenario.vehicle
    k_s = spec.spring_stiffness  # type: ignore[attr-defined]
    mass = np.diag([spec.body_mass, spec.magnet_mass])  # type: ignore[attr-defined]
    stiffness = np.array([[k_s, -k_s], [-k_s, k_s + k_lev]])
    damping = np.array([[c_plate, -c_plate], [-c_plate, c_plate + c_lift]])
    model = linearise(vehicle, tables, v)
    np.testing.assert_allclose(model.mass, mass, rtol=1e-12)
    np.testing.assert_allclose(model.stiffness, stiffness, rtol=1e-12)
    np.testing.assert_allclose(model.damping, damping, rtol=1e-12, atol=1e-9)

    # the body mode's damping ratio from the state matrix, with and without the heave damping
    def body_zeta(c: np.ndarray) -> float:
        a = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, c)]])
        lam = min((x for x in np.linalg.eigvals(a) if x.imag > 0), key=abs)
        return float(-lam.real / abs(lam))

    with_heave, without = body_zeta(damping), body_zeta(damping - np.diag([0.0, c_lift]))
    assert with_heave < without  # negative heave damping at 80 m/s takes damping away
    # first order: the change is c_L phi_magnet^2 / (2 omega), phi the mass-normalised body mode
    w2, shapes = np.linalg.eig(np.linalg.solve(mass, stiffness))
    i = int(np.argmin(w2.real))
    phi = shapes[:, i].real / np.sqrt(shapes[:, i].real @ mass @ shapes[:, i].real)
    expected = -c_lift * phi[1] ** 2 / (2.0 * np.sqrt(w2[i].real))
    assert without - with_heave == pytest.approx(expected, rel=0.05)


def test_the_remainder_of_the_heave_damping_is_its_departure_from_trim(scenario: Scenario, tables: ForceTables) -> None:
    """At the trim gap the linear part carries c_L at trim: the remainder is only the
    track-rate part c_L zdot_track; at another gap also (c_trim - c(gap)) zdot."""
    vehicle = build_vehicle(scenario, tables)
    v = float(scenario.run.speed)
    model = linearise(vehicle, tables, v)
    velocity = np.array([0.0, 0.03])  # magnet rising at 0.03 m/s
    h, z0 = vehicle.trim_heights, np.zeros(1)
    moving = unit_forces(tables, v, h, velocity[1:], z0, velocity[1:] - velocity[:1], z0, z0, z0)
    at_rest = unit_forces(tables, v, h, z0, z0, z0, z0, z0, z0)
    r_moving = remainder_force(model, vehicle, velocity, moving, z0)
    r_rest = remainder_force(model, vehicle, np.zeros(2), at_rest, z0)
    # the heave damping is in the linear part: moving at trim adds only the plates' nonlinearity
    plates = moving.damping - model.plate_damping * (vehicle.relative_map @ velocity)
    np.testing.assert_allclose(r_moving - r_rest, vehicle.relative_map.T @ (plates - at_rest.damping), atol=1e-9)
    track = unit_forces(tables, v, h, z0, z0, z0, z0, np.full(1, -0.02), z0)  # the track falls at 0.02 m/s
    r_track = remainder_force(model, vehicle, np.zeros(2), track, z0)
    c = model.heave_damping[0]
    np.testing.assert_allclose(r_track - r_rest, vehicle.height_map.T @ np.array([-c * 0.02]), rtol=1e-9)


def test_modal_damping_of_the_body_changes_by_the_heave_damping(scenario: Scenario, tables: ForceTables) -> None:
    from pmeds_ros.physics.vehicles.linear_model import modes

    vehicle = build_vehicle(scenario, tables)
    model = linearise(vehicle, tables, float(scenario.run.speed))
    body = next(m for m in modes(model) if m.dominant[0] == "body_z")
    flat = dataclasses.replace(model, damping=model.damping - np.diag([0.0, model.heave_damping[0]]))
    body_flat = next(m for m in modes(flat) if m.dominant[0] == "body_z")
    assert body.damping_ratio < body_flat.damping_ratio < 0.005  # almost undamped either way
