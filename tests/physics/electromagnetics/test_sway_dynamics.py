"""The sway dynamic stiffness of the lateral force: its w -> 0 limit (the tabulated lateral
damping), the perfect conductor, a closed form over a thin sheet, and the independent
time-domain calculation of the eddy currents (docs/physics.md, "Response to sway motion")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import Plate, reflection_coefficient
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.heave_dynamics import (
    heave_dynamic_stiffness,
    heave_nodes,
    plate_heave_stiffness,
)
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, plate_force_map
from pmeds_ros.physics.electromagnetics.sway_dynamics import (
    plate_sway_damping_limit,
    plate_sway_stiffness,
    sway_dynamic_stiffness,
    sway_stiffness_map,
)
from tests.physics.electromagnetics.eddy_time_domain import time_domain_response

CAR_SWAY = 2.0 * math.pi * 1.2  # rad/s, near the car body's lateral modes
BOGIE_SWAY = 2.0 * math.pi * 8.0  # rad/s
MAGNET_MODE = 2.0 * math.pi * 29.0  # rad/s
K1 = 2.0 * math.pi / 0.32  # rad/m, the fundamental of the seed array (wavelength 320 mm)
KY = math.pi / 0.24  # rad/m, half a wave across the seed array's 240 mm width


def oblique_harmonic(kx: float, ky: float, b0: float) -> SpectralNodes:
    """One field component Bz = b0 cos(kx x + ky y) at the source's face (T), per unit area."""
    one = np.array([1.0])
    return SpectralNodes(kx * one, ky * one, math.hypot(kx, ky) * one, one, b0 * b0 * one, symmetric_perp=False)


def single(nodes: SpectralNodes, plate: Plate, gap: float, speed: float, omega: float) -> complex:
    return complex(plate_sway_stiffness(nodes, plate, np.array([gap]), np.array([speed]), np.array([omega]))[0, 0, 0])


# --- 1. w -> 0: no stiffness, and the steady model's lateral damping ------------------------------


@pytest.mark.parametrize("gap,speed", [(0.019, 5.0), (0.017, 20.0), (0.0185, 50.0), (0.019, 110.0)])
def test_low_frequency_limit_is_the_steady_lateral_damping(
    array: HalbachArray, track: Plate, gap: float, speed: float
) -> None:
    """K_Y(0) = 0 exactly; Im K_Y / w -> the steady model's cross damping (dF_y / dv_y of
    `plate_force_map`, on the same nodes) and the exact dR/dOmega limit; Im K_Y grows
    linearly in w and Re K_Y as w^2 (an added mass)."""
    nodes = heave_nodes(array, gap)
    g, v = np.array([gap]), np.array([speed])
    omega = 1e-2
    k = plate_sway_stiffness(nodes, track, g, v, np.array([0.0, omega, 2 * omega]))[0, 0]
    assert k[0] == 0.0
    steady = float(plate_force_map(nodes, track, g, v)["cross_damping"][0, 0])
    limit = float(plate_sway_damping_limit(nodes, track, g, v)[0, 0])
    assert limit == pytest.approx(steady, rel=1e-12)
    assert k[1].imag / omega == pytest.approx(limit, rel=1e-5)
    assert k[2].imag / k[1].imag == pytest.approx(2.0, rel=1e-5)
    assert k[2].real / k[1].real == pytest.approx(4.0, rel=1e-3)


def test_the_force_tables_carry_the_sway_damping(model: Electromagnetics, array: HalbachArray, track: Plate) -> None:
    """The tables' lateral damping is c_Y at w -> 0: exact at a node, within the
    interpolation (1 %) between nodes."""
    tables = load_tables(model)
    for gap, speed in ((tables.gaps[16], float(tables.speeds[40])), (0.0190, 80.0), (0.0170, 20.0), (0.0194, 110.0)):
        nodes = heave_nodes(array, float(tables.gaps[0]), model.spectral)
        expected = float(plate_sway_damping_limit(nodes, track, np.array([gap]), np.array([speed]))[0, 0])
        got = float(tables.evaluate(np.array([gap]), speed, np.zeros(1)).lateral_damping[0])
        assert got == pytest.approx(expected, rel=1e-9 if gap == tables.gaps[16] else 0.01), (gap, speed)


# --- 2. perfect conductor: no sway force at all ------------------------------------------------


def test_perfect_conductor_limit(array: HalbachArray) -> None:
    """Over a perfect conductor R = -1 at every frequency: an infinite plate does not notice
    sway, so K_Y -> 0 (against the heave stiffness), and the damping falls as sigma^-1/2."""
    gap, speed = 0.019, 80.0
    c = []
    for sigma in (1e12, 1e14, 1e16):
        plate = Plate(thickness=0.01, conductivity=sigma)
        k = sway_dynamic_stiffness(array, plate, gap, speed, BOGIE_SWAY)
        c.append(k.imag / BOGIE_SWAY)
    heave = heave_dynamic_stiffness(array, plate, gap, speed, BOGIE_SWAY)
    assert abs(k) < 1e-7 * heave.lift_stiffness
    assert c[0] / c[1] == pytest.approx(10.0, rel=0.05)
    assert c[1] / c[2] == pytest.approx(10.0, rel=0.05)


# --- 3. one oblique harmonic over a thin sheet: closed form ---------------------------------------


@pytest.mark.parametrize("speed", [1.0, 4.188790204786391, 20.0, 110.0])  # the second is w of 10 mm Al
@pytest.mark.parametrize("omega", [CAR_SWAY, MAGNET_MODE, 500.0])
def test_one_oblique_harmonic_over_a_thin_sheet(speed: float, omega: float) -> None:
    """Over a sheet of conductance sigma b, R = -j Omega tau / (1 + j Omega tau) with
    tau = mu0 sigma b / (2 s). With a = kx v tau, p = w tau, x = a - p, y = a + p,
    q(u) = u^2 / (1 + u^2) and n = (1 + x^2)(1 + y^2):
        K_Y = (ky^2 B^2 / (mu0 s)) [(q(x) + q(y)) / 2 - q(a) + j p (1 - x y) / n],
    B = b0 e^{-s g}. And Im K_Y = (ky / s)^2 Im K_L of the same component. The package's
    plate with b = 1e-12 m at the conductance of 10 mm aluminium is the sheet."""
    conductance = 3.8e5  # S, 10 mm aluminium
    sheet = Plate(thickness=1e-12, conductivity=conductance / 1e-12)
    b0, gap = 0.6, 0.015
    s = math.hypot(K1, KY)
    tau = MU0 * conductance / (2.0 * s)
    a, p = K1 * speed * tau, omega * tau
    x, y = a - p, a + p

    def q(u: float) -> float:
        return u * u / (1.0 + u * u)

    n = (1.0 + x * x) * (1.0 + y * y)
    scale = KY * KY * (b0 * math.exp(-s * gap)) ** 2 / (MU0 * s)
    want = scale * complex(0.5 * (q(x) + q(y)) - q(a), p * (1.0 - x * y) / n)
    nodes = oblique_harmonic(K1, KY, b0)
    got = single(nodes, sheet, gap, speed, omega)
    # both parts are differences of nearly equal sideband terms, which magnify the sheet's
    # own 1e-11 departure from the formula: 1e-7 (measured: <= 2e-8)
    assert abs(got - want) < 1e-7 * abs(want)
    assert got.imag == pytest.approx(want.imag, rel=1e-7)
    k_lift, _ = plate_heave_stiffness(nodes, sheet, np.array([gap]), np.array([speed]), np.array([omega]))
    assert got.imag == pytest.approx((KY / s) ** 2 * k_lift[0, 0, 0].imag, rel=1e-9)


# --- 4. an independent time-domain calculation ----------------------------------------------------


@pytest.mark.parametrize(
    "speed,omega", [(5.0, CAR_SWAY), (5.0, MAGNET_MODE), (20.0, BOGIE_SWAY), (50.0, CAR_SWAY), (110.0, MAGNET_MODE)]
)
@pytest.mark.slow
def test_time_domain_eddy_currents(track: Plate, speed: float, omega: float) -> None:
    """An oblique harmonic (the fundamental along x, half a wave across the width) over the
    10 mm aluminium track plate at the trim gap, the source swaying by 1 um: the lateral
    force's stiffness and damping each within 2 % of their own value."""
    b0, gap, dy = 0.6, 0.019, 1e-6
    # the first-order lateral force is a small difference of the sidebands' responses while
    # the plate answers any error in the sampled source in full; 6400 steps per period bring
    # the source's interpolation error in Re K_Y at 50 m/s from 90 % (400 steps) to 0.7 %
    td = time_domain_response(K1, KY, b0, track, gap, speed, omega, sway=dy, steps_per_period=6400)
    # the solver first reproduces the steady lateral force of the oblique component
    s = math.hypot(K1, KY)
    r0 = complex(reflection_coefficient(np.array([s]), np.array([-K1 * speed]), track)[0])
    assert td.steady_lateral == pytest.approx(-(b0**2) * math.exp(-2 * s * gap) * KY / s * r0.imag / MU0, rel=1e-4)
    want = single(oblique_harmonic(K1, KY, b0), track, gap, speed, omega)
    got = -td.lateral / dy
    assert got.real == pytest.approx(want.real, rel=0.02)
    assert got.imag == pytest.approx(want.imag, rel=0.02)


# --- the full array: converged, and the map and the point agree -------------------------------------


@pytest.mark.parametrize("speed", [20.0, 110.0])
def test_sway_damping_is_converged_in_the_quadrature(array: HalbachArray, track: Plate, speed: float) -> None:
    from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid

    coarse = sway_dynamic_stiffness(array, track, 0.019, speed, BOGIE_SWAY)
    fine = sway_dynamic_stiffness(array, track, 0.019, speed, BOGIE_SWAY, grid=SpectralGrid().refined(2.0))
    assert coarse.imag == pytest.approx(fine.imag, rel=2e-3)
    assert coarse.real == pytest.approx(fine.real, rel=2e-3)


def test_map_matches_the_point_function(array: HalbachArray, track: Plate) -> None:
    m = sway_stiffness_map(array, track, np.array([0.015, 0.019]), np.array([20.0, 110.0]), np.array([CAR_SWAY]))
    assert m.shape == (2, 2, 1)
    assert complex(m[1, 1, 0]) == pytest.approx(sway_dynamic_stiffness(array, track, 0.019, 110.0, CAR_SWAY), rel=1e-6)
