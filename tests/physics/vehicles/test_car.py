"""The full car of seed Table 5: structure, trim, modal frequencies against hand
calculations from Table 5, the coupling interval, and the damped versus original design."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import eigh

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.simulation.monolithic import simulate
from pmeds_ros.physics.vehicles.car import CarSpec
from pmeds_ros.physics.vehicles.linear_model import LinearModel, linearise, modes
from pmeds_ros.physics.vehicles.vehicle import Vehicle
from tests.conftest import cli

CAR = CONFIG_DIR / "vehicle.yaml"


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(CAR, ["run.duration=3.0", "run.settle_time=1.0"])[0]


@pytest.fixture(scope="module")
def tables(scenario: Scenario) -> ForceTables:
    return load_tables(scenario.electromagnetics)


def car_spec(scenario: Scenario) -> CarSpec:
    assert isinstance(scenario.vehicle, CarSpec)
    return scenario.vehicle


def with_vehicle(scenario: Scenario, **changes: object) -> Scenario:
    return dataclasses.replace(scenario, vehicle=dataclasses.replace(car_spec(scenario), **changes))


def frequencies(model: LinearModel) -> np.ndarray:
    return np.sqrt(np.abs(eigh(model.stiffness, model.mass, eigvals_only=True))) / (2 * np.pi)


def test_structure_has_the_seeds_bodies_and_units(scenario: Scenario, tables: ForceTables) -> None:
    vehicle = build_vehicle(scenario, tables)
    assert vehicle.n_dof == 5 + 8 * 5 + 48 and vehicle.n_units == 48
    assert np.allclose(vehicle.mass, vehicle.mass.T) and np.allclose(vehicle.stiffness, vehicle.stiffness.T)
    assert np.all(np.linalg.eigvalsh(vehicle.mass) > 0)
    # units on the 2.7 m gauge, six per bogie, bogie 1 leading
    assert sorted(set(np.round(np.abs(vehicle.unit_lateral_positions), 6))) == [1.35]
    assert vehicle.unit_positions[0] > vehicle.unit_positions[-1]
    undamped = build_vehicle(with_vehicle(scenario, damped=False), tables)
    assert undamped.n_dof == 45 and not undamped.has_damping_plates


def total_mass(spec: CarSpec) -> float:
    body = spec.body.mass + spec.payload_change[spec.load]
    return body + spec.n_bogies * (spec.bogie.mass + 6 * spec.units.mass)


@pytest.mark.parametrize("load", ["empty", "rated", "overload"])
def test_trim_carries_the_weight_equally(scenario: Scenario, tables: ForceTables, load: str) -> None:
    sc = with_vehicle(scenario, load=load)
    vehicle = build_vehicle(sc, tables)
    lift = tables.evaluate(vehicle.trim_heights, sc.run.speed, np.zeros(48)).lift
    np.testing.assert_allclose(lift, vehicle.trim_lift, rtol=1e-9)
    assert vehicle.trim_lift.sum() == pytest.approx(total_mass(car_spec(sc)) * STANDARD_GRAVITY, rel=1e-9)
    np.testing.assert_allclose(vehicle.trim_lift, vehicle.trim_lift.mean(), rtol=1e-9)  # symmetric car


def test_heavier_load_rides_lower(scenario: Scenario, tables: ForceTables) -> None:
    gaps = [
        build_vehicle(with_vehicle(scenario, load=c), tables).trim_heights[0] for c in ("empty", "rated", "overload")
    ]
    assert gaps[0] > gaps[1] > gaps[2]


def hand_inputs(scenario: Scenario, tables: ForceTables) -> tuple[CarSpec, Vehicle, float]:
    vehicle = build_vehicle(scenario, tables)
    k_lev = -float(linearise(vehicle, tables, scenario.run.speed).lift_stiffness[0])  # N/m per unit, the EM input
    return car_spec(scenario), vehicle, k_lev


def test_car_body_heave_equals_the_hand_chain(scenario: Scenario, tables: ForceTables) -> None:
    """In-phase heave of the symmetric car reduces exactly to a chain: body - 8 secondary
    springs - 8 bogies - 48 elastic elements - 48 magnets - 48 levitation springs - track."""
    spec, vehicle, k_lev = hand_inputs(scenario, tables)
    ks = spec.n_bogies * spec.secondary.per_bogie.vertical_stiffness
    ku, kl = 48 * spec.units.spring_stiffness, 48 * k_lev
    m = np.diag([spec.body.mass, spec.n_bogies * spec.bogie.mass, 48 * spec.units.mass])
    k = np.array([[ks, -ks, 0.0], [-ks, ks + ku, -ku], [0.0, -ku, ku + kl]])
    hand = np.sqrt(eigh(k, m, eigvals_only=True)) / (2 * np.pi)
    model = frequencies(linearise(vehicle, tables, scenario.run.speed))
    for f in hand:  # each chain frequency is one of the car's
        assert np.min(np.abs(model - f)) < 1e-6 * f
    body = next(m for m in modes(linearise(vehicle, tables, scenario.run.speed)) if m.dominant[0] == "body_heave")
    assert body.frequency == pytest.approx(hand[0], rel=1e-6)


def test_car_body_pitch_and_roll_match_hand_calculations(scenario: Scenario, tables: ForceTables) -> None:
    """Pitch: the body on 8 bogie supports, each the secondary in series with its six units
    (elastic element in series with levitation), bogie mass neglected. Roll: the body's
    sway-roll pair on the secondary (vertical springs at +-lateral_span/2, lateral springs
    below the CG in series with the guidance wheels), bogies' inertia neglected."""
    spec, vehicle, k_lev = hand_inputs(scenario, tables)
    sec = spec.secondary
    unit = 1.0 / (1.0 / spec.units.spring_stiffness + 1.0 / k_lev)
    support = 1.0 / (1.0 / sec.per_bogie.vertical_stiffness + 1.0 / (6 * unit))
    x = spec.bogie_positions()
    pitch = np.sqrt(support * np.sum(x**2) / spec.body.pitch_inertia) / (2 * np.pi)
    half = sec.lateral_span / 2
    roll_sec = sec.per_bogie.vertical_stiffness * half**2  # N m/rad per bogie
    roll_units = 6 * unit * (spec.units.gauge / 2) ** 2
    k_roll = spec.n_bogies / (1.0 / roll_sec + 1.0 / roll_units)
    k_lat = spec.n_bogies / (1.0 / sec.per_bogie.lateral_stiffness + 1.0 / (2 * spec.guidance.stiffness))
    dh = spec.body.cg_height - sec.height
    m = np.diag([spec.body.mass, spec.body.roll_inertia])
    k = np.array([[k_lat, k_lat * dh], [k_lat * dh, k_roll + k_lat * dh**2]])
    roll = np.sqrt(eigh(k, m, eigvals_only=True)[0]) / (2 * np.pi)
    found = {m.dominant[0]: m.frequency for m in modes(linearise(vehicle, tables, scenario.run.speed))}
    assert found["body_pitch"] == pytest.approx(pitch, rel=0.02)
    assert found["body_roll"] == pytest.approx(roll, rel=0.05)


def test_magnet_mode_damping_is_the_plates(scenario: Scenario, tables: ForceTables) -> None:
    """A magnet unit on elastic element + levitation, damped by its plates: the modal
    damping ratio of the magnet modes is c / (2 sqrt(k m)) of that oscillator."""
    spec, vehicle, k_lev = hand_inputs(scenario, tables)
    model = linearise(vehicle, tables, scenario.run.speed)
    c = -float(model.plate_damping[0])
    k = spec.units.spring_stiffness + k_lev
    zeta = c / (2 * np.sqrt(k * spec.units.mass))
    f = np.sqrt(k / spec.units.mass) / (2 * np.pi)
    magnet = [m for m in modes(model) if m.dominant[0].startswith("b") and abs(m.frequency - f) < 0.01 * f]
    assert magnet, "no mode near the magnet's own frequency"
    assert magnet[0].damping_ratio == pytest.approx(zeta, rel=0.02)


def test_holding_the_remainder_over_10_steps_changes_the_metrics_by_under_1_percent(
    scenario: Scenario, tables: ForceTables
) -> None:
    """Body and bogies within 1 %; the magnet units within 3 %: measured over seeds 1-3 at
    80 and 110 m/s, their r.m.s. acceleration moves by up to 1.9 % (the remainder's share
    of their force is largest), the body's and bogies' by up to 0.4 %."""
    base = simulate(scenario, tables).metrics()
    fine = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, coupling_steps=1))
    every = simulate(fine, tables).metrics()
    for point in ("body_front", "body_centre", "bogie1", "bogie8", "b1_fl"):
        tolerance = 0.03 if point == "b1_fl" else 0.01
        for name in ("rms_vertical_acceleration", "sperling_vertical", "rms_lateral_acceleration"):
            assert getattr(base[point], name) == pytest.approx(getattr(every[point], name), rel=tolerance), (
                point,
                name,
            )


def test_damping_plates_calm_the_bogies(scenario: Scenario, tables: ForceTables) -> None:
    """Seed Fig. 22: the damped design lowers the bogies' RMS vertical acceleration."""
    damped = simulate(scenario, tables).metrics()
    original = simulate(with_vehicle(scenario, damped=False), tables).metrics()
    for bogie in ("bogie1", "bogie4", "bogie8"):
        assert damped[bogie].rms_vertical_acceleration < original[bogie].rms_vertical_acceleration


def test_modes_command_prints_the_body_modes() -> None:
    result = cli("modes", str(CAR), "--speed", "80")
    assert result.returncode == 0, result.stderr
    for motion in ("body_heave", "body_pitch", "body_roll", "bogie", "_heave"):
        assert motion in result.stdout
