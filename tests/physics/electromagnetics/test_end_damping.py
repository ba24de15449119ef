"""End-field damping force: limits, symmetry and the seed's qualitative trends (Figs 6-13)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import MATERIALS, Plate, thin_plate_characteristic_speed
from pmeds_ros.physics.electromagnetics.end_damping import (
    DampingPlates,
    damping_coefficient,
    end_damping_force,
    end_damping_map,
    end_nodes,
)
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.plate_forces import image_force, plate_force_map, plate_forces
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid
from tests.conftest import replace_array

TABLE2 = DampingPlates(thickness=0.010, gap=0.005, material="aluminium")


def force(array: HalbachArray, plates: DampingPlates, speed: float) -> float:
    return -end_damping_force(array, plates, speed)


def test_opposes_the_relative_motion_and_is_odd(array: HalbachArray) -> None:
    up = end_damping_force(array, TABLE2, 0.5)
    down = end_damping_force(array, TABLE2, -0.5)
    assert up < 0 and down == pytest.approx(-up, rel=1e-12)
    assert end_damping_force(array, TABLE2, 0.0) == 0.0


def test_thin_plate_small_speed_coefficient(array: HalbachArray) -> None:
    """Thin plate: each component reflects R = -j b/(1 + j b), b = (kp/s) (V/w), so at
    small speed c = (1/(mu0 w)) sum |B|^2 (kp/s)^2 (the image force weighted by cos^2 of
    the component's direction to the motion; the whole image force in two dimensions)."""
    thin = Plate(thickness=2e-5, conductivity=1.9e10)
    nodes = end_nodes(array, TABLE2.gap)
    m = plate_force_map(nodes, thin, np.array([TABLE2.gap]), np.array([0.0]))
    g = nodes.weight * nodes.power * np.exp(-2 * nodes.s * TABLE2.gap)
    expected = float(np.sum(g * (nodes.k_par / nodes.s) ** 2)) / MU0 / thin_plate_characteristic_speed(thin)
    assert m["resistance_dspeed"][0, 0] == pytest.approx(expected, rel=2e-3)
    assert expected < image_force(nodes, TABLE2.gap) / thin_plate_characteristic_speed(thin)


@pytest.mark.slow
def test_converges(array: HalbachArray) -> None:
    grid = SpectralGrid()
    for speed in (0.3, 5.0, 15.0):
        coarse = end_damping_force(array, TABLE2, speed, grid)
        fine = end_damping_force(array, TABLE2, speed, grid.refined(2.0))
        assert coarse == pytest.approx(fine, rel=1e-3)


@pytest.mark.slow
def test_rises_then_falls_with_speed(array: HalbachArray) -> None:
    speeds = np.arange(0.0, 15.01, 0.5)
    f = end_damping_map(array, TABLE2, speeds)["force"][0]
    peak = int(np.argmax(f))
    assert 0 < peak < speeds.size - 1
    assert np.all(np.diff(f[: peak + 1]) > 0) and np.all(np.diff(f[peak:]) < 0)


@pytest.mark.slow
def test_thickness_optimum_moves_thinner_with_speed_and_is_near_8mm_at_5ms(array: HalbachArray) -> None:
    thickness = np.arange(0.002, 0.0401, 0.001)
    nodes = end_nodes(array, TABLE2.gap)
    sigma = TABLE2.plate().conductivity
    speeds = np.array([1.0, 3.0, 5.0, 10.0])
    f = np.array(
        [
            plate_force_map(nodes, Plate(thickness=t, conductivity=sigma), np.array([TABLE2.gap]), speeds)[
                "resistance"
            ][0]
            for t in thickness
        ]
    )
    best = thickness[np.argmax(f, axis=0)]
    assert best[0] >= 0.035  # 1 m/s: rises (almost) throughout the seed's 2-40 mm range
    assert np.all(np.diff(best) < 0)
    assert 0.007 <= best[2] <= 0.0095  # seed: 8 mm at 5 m/s


def test_optimum_in_conductivity(array: HalbachArray) -> None:
    nodes = end_nodes(array, TABLE2.gap)
    sigmas = np.linspace(0.5e7, 12e7, 24)
    f = [plate_forces(nodes, Plate(thickness=0.006, conductivity=s), TABLE2.gap, 5.0)[1] for s in sigmas]
    k = int(np.argmax(f))
    assert 0 < k < sigmas.size - 1


@pytest.mark.slow
def test_declines_with_gap(array: HalbachArray) -> None:
    plates = dataclasses.replace(TABLE2, thickness=0.006)
    gaps = np.arange(0.002, 0.0201, 0.002)
    for speed in (1.0, 5.0, 12.0):
        f = end_damping_map(array, plates, np.array([speed]), gaps=gaps)["force"][:, 0]
        assert np.all(np.diff(f) < 0)


@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_declines_with_temperature_faster_for_aluminium(array: HalbachArray, speed: float) -> None:
    loss = {}
    for name in ("aluminium", "copper"):
        cold = DampingPlates(thickness=0.006, gap=0.005, material=name, temperature=20.0)  # type: ignore[arg-type]
        hot = dataclasses.replace(cold, temperature=120.0)
        f_cold, f_hot = force(array, cold, speed), force(array, hot, speed)
        assert f_hot < f_cold
        loss[name] = 1.0 - f_hot / f_cold
    assert loss["aluminium"] > loss["copper"]
    assert MATERIALS["aluminium"].temperature_coefficient > MATERIALS["copper"].temperature_coefficient


def test_stronger_with_thicker_magnets(array: HalbachArray) -> None:
    f = [force(replace_array(array, thickness=d), TABLE2, 5.0) for d in (0.02, 0.04, 0.07, 0.1)]
    assert np.all(np.diff(f) > 0)


def test_symmetric_array_has_equal_ends(array: HalbachArray) -> None:
    """An array of M + 1 blocks starting vertical is mirror-symmetric: both ends alike."""
    sym = replace_array(array, n_blocks=array.blocks_per_wavelength + 1)
    front = force(sym, dataclasses.replace(TABLE2, ends="front"), 2.0)
    rear = force(sym, dataclasses.replace(TABLE2, ends="rear"), 2.0)
    both = force(sym, TABLE2, 2.0)
    assert front == pytest.approx(rear, rel=1e-9)
    assert both == pytest.approx(front + rear, rel=1e-9)


def test_damping_coefficient_equals_map_slope(array: HalbachArray) -> None:
    c = damping_coefficient(array, TABLE2)
    du = 1e-4
    assert c == pytest.approx(force(array, TABLE2, du) / du, rel=1e-5)
    assert c > 0
