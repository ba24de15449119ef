"""The dynamic stiffness of lift and drag to heave: its limits, a closed form, and an
independent time-domain calculation of the eddy currents (docs/physics.md, "Response to
heave motion")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import Plate, thin_plate_characteristic_speed
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.heave_dynamics import (
    heave_damping_limit,
    heave_dynamic_stiffness,
    heave_nodes,
    heave_stiffness_map,
    plate_heave_stiffness,
)
from pmeds_ros.physics.electromagnetics.levitation import image_lift, track_forces
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, plate_force_map, plate_forces
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid
from tests.physics.electromagnetics.eddy_time_domain import time_domain_response

BODY_MODE = 2.0 * math.pi * 2.5  # rad/s
MAGNET_MODE = 2.0 * math.pi * 29.0  # rad/s
K1 = 2.0 * math.pi / 0.32  # rad/m, the fundamental of the seed array (wavelength 320 mm)


def one_harmonic(k: float, b0: float) -> SpectralNodes:
    """A single field component Bz = b0 cos(k x) at the source's face (T, k in rad/m), per
    unit area: the nodes' weight times power is b0^2, so that the steady lift is the
    pressure -(b0^2 e^{-2 k g} / mu0) Re R."""
    one = np.array([1.0])
    return SpectralNodes(k * one, 0.0 * one, k * one, one, b0 * b0 * one, symmetric_perp=False)


def single(nodes: SpectralNodes, plate: Plate, gap: float, speed: float, omega: float) -> tuple[complex, complex]:
    k_lift, k_drag = plate_heave_stiffness(nodes, plate, np.array([gap]), np.array([speed]), np.array([omega]))
    return complex(k_lift[0, 0, 0]), complex(k_drag[0, 0, 0])


# --- 1. w -> 0: the steady model's stiffness, and a damping linear in w ----------------------


def test_zero_frequency_is_the_steady_gap_derivative_on_the_same_nodes(array: HalbachArray, track: Plate) -> None:
    gaps, speeds = np.array([0.012, 0.019]), np.array([5.0, 50.0, 110.0])
    nodes = heave_nodes(array, float(gaps.min()))
    k_lift, k_drag = plate_heave_stiffness(nodes, track, gaps, speeds, np.array([0.0]))
    steady = plate_force_map(nodes, track, gaps, speeds)
    np.testing.assert_allclose(k_lift[..., 0].real, -steady["normal_dgap"], rtol=1e-12)
    np.testing.assert_allclose(k_drag[..., 0].real, -steady["resistance_dgap"], rtol=1e-12)
    assert np.all(k_lift.imag == 0.0) and np.all(k_drag.imag == 0.0)


@pytest.mark.parametrize("gap,speed", [(0.019, 5.0), (0.017, 20.0), (0.0185, 50.0), (0.019, 110.0), (0.008, 80.0)])
def test_low_frequency_limit(array: HalbachArray, track: Plate, gap: float, speed: float) -> None:
    """Re K -> -dL/dg and -dD/dg of the package's steady forces (central differences of
    `track_forces`, on its own nodes), Im K -> 0 linearly in w with the slope of the
    exact w -> 0 damping coefficient (from dR/dOmega)."""
    h = 1e-6
    up, down = track_forces(array, track, gap + h, speed), track_forces(array, track, gap - h, speed)
    omega = 1e-3
    k = heave_dynamic_stiffness(array, track, gap, speed, omega)
    assert k.lift_stiffness == pytest.approx(-(up.lift - down.lift) / (2 * h), rel=1e-4)
    assert k.drag_stiffness == pytest.approx(-(up.drag - down.drag) / (2 * h), rel=1e-4)
    c_lift, c_drag = heave_damping_limit(array, track, gap, speed)
    assert k.lift_damping == pytest.approx(c_lift, rel=1e-5)
    assert k.drag_damping == pytest.approx(c_drag, rel=1e-5)
    twice = heave_dynamic_stiffness(array, track, gap, speed, 2 * omega)
    assert twice.lift.imag / k.lift.imag == pytest.approx(2.0, rel=1e-5)
    assert twice.drag.imag / k.drag.imag == pytest.approx(2.0, rel=1e-5)


# --- 2. perfect conductor: the image stiffness, no damping --------------------------------------


@pytest.mark.parametrize("speed", [20.0, 110.0])
def test_perfect_conductor_limit(array: HalbachArray, speed: float) -> None:
    gap, h = 0.019, 1e-6
    image_stiffness = -(image_lift(array, gap + h) - image_lift(array, gap - h)) / (2 * h)
    c = []
    for sigma in (1e12, 1e14, 1e16):
        k = heave_dynamic_stiffness(array, Plate(thickness=0.01, conductivity=sigma), gap, speed, BODY_MODE)
        c.append(k.lift_damping)
    assert k.lift_stiffness == pytest.approx(image_stiffness, rel=1e-4)
    assert abs(k.lift.imag) < 1e-6 * k.lift.real  # no damping left
    assert abs(k.drag) < 1e-4 * k.lift.real  # nor drag
    # the damping vanishes as the skin depth does, like sigma^-1/2
    assert c[0] / c[1] == pytest.approx(10.0, rel=0.05)
    assert c[1] / c[2] == pytest.approx(10.0, rel=0.05)


# --- 3. one harmonic over a thin sheet: closed form ---------------------------------------------


def thin_sheet_closed_form(
    k: float, b0: float, sheet_conductance: float, gap: float, speed: float, omega: float
) -> tuple[complex, complex]:
    """(K_L, K_D) per unit area, N/m^3, of one harmonic Bz = b0 cos(k x) at the face over a
    sheet of conductance sigma b (S), written out (docs/physics.md): with tau = mu0 sigma b
    / (2 k), a = k v tau = v / w, p = w tau, x = a - p, y = a + p, f(u) = u / (1 + u^2) and
    q(u) = u^2 / (1 + u^2):
        K_L = (k B^2 / mu0) [q(a) + (q(x) + q(y)) / 2 - j (f(x) - f(y)) / 2]
        K_D = (k B^2 / mu0) [f(a) + (f(x) + f(y)) / 2 - j (q(y) - q(x)) / 2],  B = b0 e^{-k g},
    the differences written without cancellation: f(x) - f(y) = -2 p (1 - x y) / n and
    q(y) - q(x) = 4 a p / n, n = (1 + x^2)(1 + y^2)."""
    tau = MU0 * sheet_conductance / (2.0 * k)
    a, p = k * speed * tau, omega * tau
    x, y = a - p, a + p

    def f(u: float) -> float:
        return u / (1.0 + u * u)

    def q(u: float) -> float:
        return u * u / (1.0 + u * u)

    n = (1.0 + x * x) * (1.0 + y * y)
    scale = k * (b0 * math.exp(-k * gap)) ** 2 / MU0
    lift = scale * complex(q(a) + 0.5 * (q(x) + q(y)), p * (1.0 - x * y) / n)
    drag = scale * complex(f(a) + 0.5 * (f(x) + f(y)), -2.0 * a * p / n)
    return lift, drag


@pytest.mark.parametrize("speed", [1.0, 4.188790204786391, 20.0, 110.0])  # the second is w of 10 mm Al
@pytest.mark.parametrize("omega", [BODY_MODE, MAGNET_MODE, 500.0])
def test_one_harmonic_over_a_thin_sheet(speed: float, omega: float) -> None:
    """The package's plate with b = 1e-12 m at the conductance of 10 mm aluminium is a
    sheet to 1e-11 (its reflection coefficient against -j Omega tau / (1 + j Omega tau)).
    K to 1e-9 of |K|; its imaginary part, 1e-4 of |K| at high speed, to 1e-5 of itself."""
    conductance = 3.8e5  # S
    sheet = Plate(thickness=1e-12, conductivity=conductance / 1e-12)
    b0, gap = 0.6, 0.015
    lift, drag = single(one_harmonic(K1, b0), sheet, gap, speed, omega)
    want_lift, want_drag = thin_sheet_closed_form(K1, b0, conductance, gap, speed, omega)
    assert abs(lift - want_lift) < 1e-9 * abs(want_lift)
    assert abs(drag - want_drag) < 1e-9 * abs(want_drag)
    assert lift.imag == pytest.approx(want_lift.imag, rel=1e-5)
    assert drag.imag == pytest.approx(want_drag.imag, rel=1e-5)


def test_thin_sheet_damping_changes_sign_at_the_characteristic_speed(array: HalbachArray) -> None:
    """Over a sheet every component's w -> 0 damping is (k tau B^2 / mu0)(1 - a^2)/(1 + a^2)^2,
    a = v / w the same for all: positive below w = 2 / (mu0 sigma b), negative above."""
    sheet = Plate(thickness=2e-5, conductivity=1.9e10)
    w = thin_plate_characteristic_speed(sheet)
    assert heave_damping_limit(array, sheet, 0.019, 0.8 * w)[0] > 0.0
    assert heave_damping_limit(array, sheet, 0.019, 1.25 * w)[0] < 0.0


# --- 4. an independent time-domain calculation ----------------------------------------------------


@pytest.mark.parametrize(
    "speed,omega", [(5.0, BODY_MODE), (5.0, MAGNET_MODE), (20.0, MAGNET_MODE), (50.0, BODY_MODE), (110.0, MAGNET_MODE)]
)
def test_time_domain_eddy_currents(track: Plate, speed: float, omega: float) -> None:
    """The seed array's fundamental over the 10 mm aluminium track plate at the rig's trim
    gap, heaving by 1 um: stiffness and damping each within 2 % of their own value."""
    b0, gap, dz = 0.6, 0.019, 1e-6
    nodes = one_harmonic(K1, b0)
    td = time_domain_response(K1, 0.0, b0, track, gap, speed, omega, heave=dz)
    td_lift, td_drag = -td.lift / dz, -td.drag / dz
    lift, drag = single(nodes, track, gap, speed, omega)
    # the solver first reproduces the steady forces of the reflection-coefficient model
    normal, resistance, _ = plate_forces(nodes, track, gap, speed)
    assert td.steady_lift == pytest.approx(normal, rel=1e-4)
    assert td.steady_drag == pytest.approx(resistance, rel=1e-4)
    assert td_lift.real == pytest.approx(lift.real, rel=0.02)
    assert td_lift.imag == pytest.approx(lift.imag, rel=0.02)
    assert td_drag.real == pytest.approx(drag.real, rel=0.02)
    assert td_drag.imag == pytest.approx(drag.imag, rel=0.02)


# --- the full array: symmetry, quadrature, shapes ------------------------------------------------


def test_negative_frequency_is_the_conjugate(array: HalbachArray, track: Plate) -> None:
    up = heave_dynamic_stiffness(array, track, 0.019, 50.0, MAGNET_MODE)
    down = heave_dynamic_stiffness(array, track, 0.019, 50.0, -MAGNET_MODE)
    assert down.lift == pytest.approx(up.lift.conjugate(), rel=1e-12)
    assert down.drag == pytest.approx(up.drag.conjugate(), rel=1e-12)


@pytest.mark.parametrize("speed", [20.0, 50.0, 110.0])
def test_damping_is_converged_in_the_quadrature(array: HalbachArray, track: Plate, speed: float) -> None:
    coarse = heave_dynamic_stiffness(array, track, 0.019, speed, MAGNET_MODE)
    fine = heave_dynamic_stiffness(array, track, 0.019, speed, MAGNET_MODE, grid=SpectralGrid().refined(2.0))
    assert coarse.lift_stiffness == pytest.approx(fine.lift_stiffness, rel=1e-6)
    assert coarse.lift_damping == pytest.approx(fine.lift_damping, rel=2e-3)
    assert coarse.drag_damping == pytest.approx(fine.drag_damping, rel=2e-3)


def test_map_matches_the_point_function(array: HalbachArray, track: Plate) -> None:
    gaps, speeds, omegas = np.array([0.015, 0.019]), np.array([20.0, 80.0, 110.0]), np.array([BODY_MODE, MAGNET_MODE])
    m = heave_stiffness_map(array, track, gaps, speeds, omegas)
    assert m["lift"].shape == m["drag"].shape == (2, 3, 2)
    point = heave_dynamic_stiffness(array, track, 0.019, 80.0, MAGNET_MODE)
    # the map's nodes are for its smallest gap: equal within the quadrature's accuracy
    assert complex(m["lift"][1, 1, 1]) == pytest.approx(point.lift, rel=1e-6)
    assert complex(m["drag"][1, 1, 1]) == pytest.approx(point.drag, rel=1e-6)
