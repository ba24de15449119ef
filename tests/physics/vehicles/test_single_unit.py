"""The single-unit rig's physics core: track excitation, ride metrics, trim, integrator."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.signal import welch

from pmeds_ros.config import load_scenario
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.ride.metrics import sperling_index, sperling_weighting
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.simulation.monolithic import simulate, simulate_metrics
from pmeds_ros.physics.track.irregularity import TrackSpec, random_profile, unit_excitation
from pmeds_ros.physics.track.spectra import PSDS


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(overrides=["run.duration=3.0"])[0]


@pytest.fixture(scope="module")
def tables(scenario: Scenario) -> ForceTables:
    return load_tables(scenario.electromagnetics)


def test_profile_psd_matches_target() -> None:
    psd = PSDS["german_low_vertical"]()
    spacing, band = 0.05, (1.0, 120.0)
    z = random_profile(psd, 160_000.0, spacing, band, 3)  # long: the 20-60 m band scatters by 1.7 %
    f, p = welch(z, fs=1.0 / spacing, nperseg=2**14)  # one-sided, m^2 per (cycle/m)
    omega, s_measured = 2 * np.pi * f, p / (2 * np.pi)  # m^2 / (rad/m)
    for lo, hi in ((2 * np.pi / 60, 2 * np.pi / 20), (2 * np.pi / 20, 2 * np.pi / 5), (2 * np.pi / 5, 2 * np.pi / 1.5)):
        inside = (omega >= lo) & (omega < hi)
        ratio = np.mean(s_measured[inside]) / np.mean(psd(omega[inside]))
        assert ratio == pytest.approx(1.0, abs=0.05), (lo, hi)


def test_excitation_is_seeded_and_delayed() -> None:
    spec = TrackSpec(ramp_length=0.0)
    positions = np.array([0.0, -2.0])  # the second unit 2 m behind
    a = unit_excitation(spec, 50.0, 0.001, 400, positions, seed=5)
    b = unit_excitation(spec, 50.0, 0.001, 400, positions, seed=5)
    c = unit_excitation(spec, 50.0, 0.001, 400, positions, seed=6)
    np.testing.assert_array_equal(a.vertical, b.vertical)
    assert not np.array_equal(a.vertical, c.vertical)
    lag = 40  # 2 m at 50 m/s = 40 ms = 40 steps
    np.testing.assert_allclose(a.vertical[lag:, 1], a.vertical[:-lag, 0], atol=1e-12)
    np.testing.assert_allclose(a.vertical_velocity[lag:, 1], a.vertical_velocity[:-lag, 0], atol=1e-9)


@pytest.mark.parametrize(
    "f,direction", [(2.0, "vertical"), (8.0, "vertical"), (30.0, "vertical"), (3.0, "lateral"), (10.0, "lateral")]
)
def test_sperling_of_a_sinusoid(f: float, direction: str) -> None:
    rate, amplitude = 1000.0, 0.4
    t = np.arange(int(5 * rate)) / rate  # one 5 s window; f on an FFT bin
    a = amplitude * np.sin(2 * np.pi * f * t)
    expected = 3.57 * (amplitude**3 * float(sperling_weighting(np.array(f), direction)) / f) ** 0.1  # type: ignore[arg-type]
    assert sperling_index(a, rate, direction) == pytest.approx(expected, rel=1e-9)  # type: ignore[arg-type]


def test_weighting_is_continuous_at_band_edges() -> None:
    assert float(sperling_weighting(np.array(5.9 - 1e-9), "vertical")) == pytest.approx(0.325 * 5.9**2, rel=1e-6)
    assert float(sperling_weighting(np.array(5.9), "vertical")) == pytest.approx(400 / 5.9**2, rel=1e-9)


def test_trim_carries_the_weight(scenario: Scenario, tables: ForceTables) -> None:
    vehicle = build_vehicle(scenario, tables)
    lift = tables.evaluate(vehicle.trim_heights, float(scenario.run.speed), np.zeros(1)).lift[0]
    weight = (scenario.vehicle.body_mass + scenario.vehicle.magnet_mass) * STANDARD_GRAVITY
    assert lift == pytest.approx(weight, rel=1e-10)
    assert 0.005 < vehicle.trim_heights[0] < 0.04


@pytest.mark.slow
def test_damping_plates_improve_the_ride(scenario: Scenario, tables: ForceTables) -> None:
    """Seed Sec. 4.1: the damped unit rides better than the magnet fixed to the body. Over
    60 s: the body mode is almost undamped and builds up over the first ~15 s (1 / (zeta
    omega)), so a 10 s run can go either way (seed 1: damped r.m.s. 0.94 against 0.69
    m/s^2); over 60 s the damped body's r.m.s. was 3x lower for seeds 1-3."""
    scenario = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, duration=60.0))
    damped = simulate(scenario, tables).metrics()
    rigid_scenario = dataclasses.replace(scenario, vehicle=dataclasses.replace(scenario.vehicle, damped=False))
    rigid = simulate(rigid_scenario, tables).metrics()
    assert damped["body"].rms_vertical_acceleration < rigid["body"].rms_vertical_acceleration
    assert damped["body"].sperling_vertical < rigid["body"].sperling_vertical


@pytest.mark.slow
def test_exchanging_every_10_steps_changes_the_metrics_by_a_few_percent(
    scenario: Scenario, tables: ForceTables
) -> None:
    """The default exchanges the forces every 10 steps; against an exchange every step
    (30 s at 80 m/s), measured over seeds 1-3: the body's metrics move by up to 1.4 %,
    the magnet's r.m.s. by up to 3.9 % (its 29 Hz mode sees the held remainder most; at
    110 m/s up to 3 % and 7 %). The bounds here are those figures with a margin."""
    run = dataclasses.replace(scenario.run, duration=30.0)
    blocks = simulate_metrics(dataclasses.replace(scenario, run=run), tables)
    steps = simulate_metrics(dataclasses.replace(scenario, run=dataclasses.replace(run, coupling_steps=1)), tables)
    assert scenario.run.coupling_steps == 10
    for point, tolerance in (("body", 0.02), ("magnet", 0.05)):
        for name in ("rms_vertical_acceleration", "sperling_vertical", "max_vertical_displacement"):
            assert getattr(blocks[point], name) == pytest.approx(getattr(steps[point], name), rel=tolerance), (
                point,
                name,
            )
