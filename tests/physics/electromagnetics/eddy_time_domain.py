"""An independent time-domain calculation of the eddy currents in a track plate under one
field harmonic whose source heaves and sways while it moves: no reflection coefficient, no
sidebands, no linearisation. The reference for `heave_dynamics` and `sway_dynamics`
(docs/physics.md, "Response to heave motion" and "Response to sway motion")."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from pmeds_ros.physics.arrays import ComplexArray
from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import Plate


@dataclass(frozen=True)
class Response:
    """Steady forces (Pa) and the first Fourier coefficient of each force over the last
    period, Pa: force(t) ~ steady + Re(first e^{j w t}). Forces on the source: lift +z,
    drag against +x, lateral +y."""

    steady_lift: float
    steady_drag: float
    steady_lateral: float
    lift: complex
    drag: complex
    lateral: complex


def time_domain_response(
    kx: float,
    ky: float,
    b0: float,
    plate: Plate,
    gap: float,
    speed: float,
    omega: float,
    heave: float = 0.0,
    sway: float = 0.0,
    n_depth: int = 200,
    steps_per_period: int = 400,
) -> Response:
    """The source field Bz = b0 cos(kx x + ky y) at its face moves at `speed` (m/s, +x) at
    `gap` (m) over `plate`; it heaves by g(t) = gap + heave cos(w t) and sways by
    y(t) = sway cos(w t) (m), both exactly: its field on the plate is
    b0 e^{-s g(t)} cos(kx x + ky (y - y(t))), s = |k|.

    In coordinates turned so that x' runs along k, in the frame moving with the source along
    x (not in heave or sway), the plate, -b < z < 0, moves at V = (-speed, 0) and the vector
    potential A_y' = Re(A(z, t) e^{j s x'}) obeys
        mu0 sigma (dA/dt + j k.V A) = A'' - s^2 A
    with A' = s A at z = -b (a field decaying downwards below) and A' + s A = 2 s A_s(t) at
    z = 0 (the incident field A_s e^{s z} plus one reflected upwards), where
    A_s = b0 e^{-s g(t)} e^{-j ky y(t)} / (j s). Second differences on n_depth cells with ghost
    nodes; in time the cells' exact exponential propagator with the source linear within
    each step, from the steady state at `gap`, over enough periods for
    the slowest plate mode to decay by e^-30. The force on the source is minus the Lorentz
    force of the incident field on the plate currents J = -(A'' - s^2 A) / mu0:
    lift = integral Re(J conj B_x') / 2 dz, the force along -x' is t = integral
    Re(J conj Bz) / 2 dz with B_x' = -s A_s e^{s z}, Bz = j s A_s e^{s z}; drag = (kx/s) t and
    lateral = -(ky/s) t.
    """
    s = math.hypot(kx, ky)
    b, alpha = plate.thickness, MU0 * plate.conductivity
    h = b / n_depth
    z = np.linspace(-b, 0.0, n_depth + 1)
    second = (np.diag(np.full(n_depth, 1.0), 1) + np.diag(np.full(n_depth, 1.0), -1) - 2.0 * np.eye(n_depth + 1)) / h**2
    second[0, :2] = [(-2.0 - 2.0 * h * s) / h**2, 2.0 / h**2]  # ghost node from A' = s A
    second[-1, -2:] = [2.0 / h**2, (-2.0 - 2.0 * h * s) / h**2]  # ghost node from A' = 2 s A_s - s A
    source_row = np.zeros(n_depth + 1)
    source_row[-1] = 4.0 * s / h  # A'' at z = 0 gets (4 s / h) A_s from the ghost node
    laplace = second - s * s * np.eye(n_depth + 1)
    k_dot_v = -kx * speed
    system = laplace / alpha - 1j * k_dot_v * np.eye(n_depth + 1)  # dA/dt = system A + forcing A_s
    forcing = source_row / alpha

    def a_source(t: float) -> complex:
        phase = math.cos(omega * t)
        return complex(b0 * np.exp(-s * (gap + heave * phase) - 1j * ky * sway * phase) / (1j * s))

    quadrature = np.full(n_depth + 1, h)
    quadrature[[0, -1]] = 0.5 * h

    def forces(a: ComplexArray, a_s: complex) -> np.ndarray:
        current = -(laplace @ a + source_row * a_s) / MU0
        bt, bz = -s * a_s * np.exp(s * z), 1j * s * a_s * np.exp(s * z)
        lift = 0.5 * float(np.sum(quadrature * np.real(current * np.conj(bt))))
        along = 0.5 * float(np.sum(quadrature * np.real(current * np.conj(bz))))  # along -x'
        return np.array([lift, kx / s * along, -ky / s * along])

    a_steady = b0 * math.exp(-s * gap) / (1j * s)
    a = np.linalg.solve(system, -forcing * a_steady)
    steady = forces(a, a_steady)
    period = 2.0 * math.pi / omega
    dt = period / steps_per_period
    slowest = -float(np.max(np.linalg.eigvals(system).real))  # 1/s
    n_periods = math.ceil(30.0 / (slowest * period)) + 1
    # exact propagator of the cells over one step, the source linear within the step:
    # the exponential of [[M, f, 0], [0, 0, 1/dt], [0, 0, 0]] dt holds both in closed form
    n = n_depth + 1
    augmented = np.zeros((n + 2, n + 2), dtype=complex)
    augmented[:n, :n] = system * dt
    augmented[:n, n] = forcing * dt
    augmented[n, n + 1] = 1.0
    propagator = expm(augmented)
    step = propagator[:n, :n]
    from_start = propagator[:n, n] - propagator[:n, n + 1]  # weight of A_s at the step's start
    from_end = propagator[:n, n + 1]  # and at its end
    n_steps = n_periods * steps_per_period
    a_prev = a_source(0.0)
    first = np.zeros(3, dtype=complex)
    for i in range(1, n_steps + 1):
        a_next = a_source(i * dt)
        a = step @ a + from_start * a_prev + from_end * a_next
        a_prev = a_next
        if i > n_steps - steps_per_period:  # the last period, rectangle rule (periodic)
            first += forces(a, a_next) * np.exp(-1j * omega * i * dt)
    first *= 2.0 / steps_per_period
    return Response(float(steady[0]), float(steady[1]), float(steady[2]), *map(complex, first))
