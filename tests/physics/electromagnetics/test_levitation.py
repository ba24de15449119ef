"""Lift, drag and lateral force over the track plate: analytic limits, convergence, signs."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pmeds_ros.physics.electromagnetics.conductor import Plate, thin_plate_characteristic_speed
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.levitation import (
    image_lift,
    lift_drag_per_width,
    track_force_map,
    track_forces,
    track_forces_2d,
)
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid
from tests.conftest import replace_array

DESIGN_SPEED = 70 / 3.6


@pytest.mark.parametrize("ratio", [0.3, 1.0, 3.0])
def test_thin_plate_closed_form(array: HalbachArray, ratio: float) -> None:
    """Thin plate (b << skin depth, b << 1/k): lift = image * v^2/(v^2 + w^2), drag/lift = w/v,
    w = 2 / (mu0 sigma b), for every Fourier component alike."""
    plate = Plate(thickness=2e-5, conductivity=1.9e10)  # sheet conductance of 10 mm Al x 1
    w = thin_plate_characteristic_speed(plate)
    v = ratio * w
    f = track_forces_2d(array, plate, 0.01, v)
    image = image_lift(array, 0.01, finite_width=False)
    assert f.lift / image == pytest.approx(v * v / (v * v + w * w), rel=2e-3)
    assert f.drag / f.lift == pytest.approx(w / v, rel=2e-3)


def test_perfect_conductor_limit(array: HalbachArray, track: Plate) -> None:
    """At very high speed a thick plate acts as a perfect conductor: lift -> image lift,
    drag/lift -> 0, approaching monotonically."""
    image = image_lift(array, 0.01)
    ratios = [track_forces(array, track, 0.01, v).lift / image for v in (100.0, 1000.0, 1e4, 1e5)]
    assert all(a < b for a, b in itertools.pairwise(ratios))
    assert ratios[-1] == pytest.approx(1.0, abs=5e-3)
    high = track_forces(array, track, 0.01, 1e5)
    assert high.drag / high.lift < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("gap,speed", [(0.01, DESIGN_SPEED), (0.004, 100.0), (0.03, 5.0)])
def test_fourier_integrals_converge(array: HalbachArray, track: Plate, gap: float, speed: float) -> None:
    grid = SpectralGrid()
    fine = grid.refined(2.0)
    for compute in (
        lambda g: track_forces(array, track, gap, speed, grid=g),
        lambda g: track_forces_2d(array, track, gap, speed, grid=g),
    ):
        coarse, refined = compute(grid), compute(fine)
        assert coarse.lift == pytest.approx(refined.lift, rel=1e-3)
        assert coarse.drag == pytest.approx(refined.drag, rel=1e-3)


@pytest.mark.slow
def test_wide_array_tends_to_the_two_dimensional_result(array: HalbachArray, track: Plate) -> None:
    wide = replace_array(array, width=20.0)
    f3 = track_forces(wide, track, 0.01, DESIGN_SPEED)
    f2 = track_forces_2d(wide, track, 0.01, DESIGN_SPEED)
    assert f3.lift / wide.width == pytest.approx(f2.lift, rel=5e-3)
    assert f3.drag / wide.width == pytest.approx(f2.drag, rel=5e-3)
    narrow = track_forces(array, track, 0.01, DESIGN_SPEED)
    assert narrow.lift < f2.lift * array.width  # edges lose field


def test_signs_and_symmetries(array: HalbachArray, track: Plate) -> None:
    f = track_forces(array, track, 0.01, DESIGN_SPEED)
    assert f.lift > 0 and f.drag > 0 and f.lateral == 0.0
    back = track_forces(array, track, 0.01, -DESIGN_SPEED)
    assert back.lift == pytest.approx(f.lift, rel=1e-12)
    assert back.drag == pytest.approx(-f.drag, rel=1e-12)  # drag always opposes the travel
    assert track_forces(array, track, 0.01, 0.0).lift == 0.0
    # reversing every magnetisation leaves the forces unchanged
    flipped = replace_array(array, first_block_angle=array.first_block_angle + 180.0)
    assert track_forces(flipped, track, 0.01, DESIGN_SPEED).lift == pytest.approx(f.lift, rel=1e-10)
    # lift falls with gap; drag too
    far = track_forces(array, track, 0.02, DESIGN_SPEED)
    assert far.lift < f.lift and far.drag < f.drag


def test_lateral_force_from_lateral_velocity(array: HalbachArray, track: Plate) -> None:
    slow_left = track_forces(array, track, 0.01, 1.0, lateral_speed=0.05)
    slow_right = track_forces(array, track, 0.01, 1.0, lateral_speed=-0.05)
    assert slow_left.lateral < 0  # opposes the lateral motion below the drag peak
    assert slow_right.lateral == pytest.approx(-slow_left.lateral, rel=1e-9)
    m = track_force_map(array, track, np.array([0.01]), np.array([1.0]))
    assert -m["lateral_damping"][0, 0] * 0.05 == pytest.approx(slow_left.lateral, rel=1e-3)


def test_map_derivatives_match_finite_differences(array: HalbachArray, track: Plate) -> None:
    g, v, dg, dv = 0.012, 60.0, 1e-6, 1e-3
    m = track_force_map(array, track, np.array([g - dg, g, g + dg]), np.array([v - dv, v, v + dv]))
    assert m["lift_dgap"][1, 1] == pytest.approx((m["lift"][2, 1] - m["lift"][0, 1]) / (2 * dg), rel=1e-5)
    assert m["drag_dgap"][1, 1] == pytest.approx((m["drag"][2, 1] - m["drag"][0, 1]) / (2 * dg), rel=1e-5)
    assert m["lift_dspeed"][1, 1] == pytest.approx((m["lift"][1, 2] - m["lift"][1, 0]) / (2 * dv), rel=1e-4)
    assert m["drag_dspeed"][1, 1] == pytest.approx((m["drag"][1, 2] - m["drag"][1, 0]) / (2 * dv), rel=1e-4)
    cross = (m["lift_dgap"][1, 2] - m["lift_dgap"][1, 0]) / (2 * dv)
    assert m["lift_dgap_dspeed"][1, 1] == pytest.approx(cross, rel=1e-4)
    point = track_forces(array, track, g, v)
    assert m["lift"][1, 1] == pytest.approx(point.lift, rel=1e-12)


def test_public_per_width_function(array: HalbachArray, track: Plate) -> None:
    lift, drag = lift_drag_per_width(
        n_blocks=array.n_blocks,
        block_length=array.block_length,
        thickness=array.thickness,
        remanence=array.remanence,
        blocks_per_wavelength=array.blocks_per_wavelength,
        speed=DESIGN_SPEED,
        gap=0.01,
        plate_thickness=track.thickness,
        conductivity=track.conductivity,
    )
    f = track_forces_2d(array, track, 0.01, DESIGN_SPEED)
    assert (lift, drag) == (f.lift, f.drag)
    assert 0.1 < drag / lift < 0.5
