"""Electrodynamic response of lift and drag to heave motion: the dynamic stiffness.

The steady model (`levitation.py`, `plate_forces.py`) gives lift L(g, v) and drag D(g, v)
of an array moving at v over the track plate at a constant gap g. Here the gap varies,
g(t) = g0 + Re(dz e^{j w t}) with small dz, and the first-order responses

    lift(t) = L(g0, v) - Re(K_L(w) dz e^{j w t}),   drag(t) = D(g0, v) - Re(K_D(w) dz e^{j w t})

define the complex dynamic stiffnesses K_L and K_D (N/m). With z = the gap change,
lift = L - k z - c dz/dt: k = Re K (the stiffness, -dL/dg at w -> 0) and c = Im K / w (the
heave damping coefficient, N s/m; negative is negative damping). Same for drag.

Derivation (docs/physics.md, "Response to heave motion"). Work in the frame that moves
with the array along x but not vertically: the plate moves at V = -v along x and is
vertically at rest, the array moves in heave. In this frame the incident field on the
plate's surface of the Fourier component exp(j k.r) is B(k) exp(-s g(t)), s = |k|, so
heave modulates it: B exp(-s g0) (1 - s Re(dz e^{j w t})). A component exp(j(k.r + w t))
seen by the moving plate has the plate-frame angular frequency Omega = k.V + w, and the
plate answers it with the package's reflection coefficient R(s, Omega)
(`conductor.reflection_coefficient`, whose `kv` argument is Omega). The force on the
array at each instant is the Maxwell stress on the plate's surface, bilinear in the
incident and reflected spectra. To first order in dz, with R0 = R(s, k.V),
R+- = R(s, k.V +- w), and the nodes of `SpectralNodes` (weights W_n, power
P_n = |B(k)|^2 on the source's face; half plane k_par > 0, the other half entering
through R(s, -Omega) = conj R(s, Omega)):

    K_L(w) = -(1/mu0) sum W_n P_n e^{-2 s g0} s     [Re R0 + (R+ + conj R-) / 2]
    K_D(w) = -(1/mu0) sum W_n P_n e^{-2 s g0} k_par [-Im R0 + j (R+ - conj R-) / 2]

The first term comes from the heave-modulated incident field against the steady eddy
field, the second from the steady incident field against the eddy field of the two
sidebands k.V +- w. At w = 0 they give -dL/dg and -dD/dg of the steady model exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmeds_ros.physics.arrays import ComplexArray, FloatArray
from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import (
    Plate,
    reflection_coefficient,
    reflection_coefficient_frequency_slope,
)
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.levitation import DEFAULT_GRID, track_nodes
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, speed_blocks
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid, half_line_nodes

_CHUNK = 20_000  # spectral nodes per block of work; bounds memory
GRADING_LEVELS = 10  # halvings of the first k_par panel towards k_par = 0 (`heave_nodes`)


@dataclass(frozen=True)
class HeaveStiffness:
    """Dynamic stiffness of lift and drag to heave at one gap, speed and frequency.

    The response to a gap change Re(dz e^{j w t}) is lift - L = -Re(lift dz e^{j w t}) and
    drag - D = -Re(drag dz e^{j w t}); N/m (N/m^2 per metre of width in two dimensions)."""

    lift: complex  # K_L, N/m
    drag: complex  # K_D, N/m
    omega: float  # heave angular frequency w, rad/s (> 0 for the damping properties)

    @property
    def lift_stiffness(self) -> float:
        """Re K_L, N/m: -dL/dg at w -> 0 (positive: lift rises as the gap closes)."""
        return self.lift.real

    @property
    def lift_damping(self) -> float:
        """Im K_L / w, N s/m: the heave damping coefficient of the lift (negative: the
        lift feeds the heave motion)."""
        return self.lift.imag / self.omega

    @property
    def drag_stiffness(self) -> float:
        """Re K_D, N/m."""
        return self.drag.real

    @property
    def drag_damping(self) -> float:
        """Im K_D / w, N s/m: drag - D = -k_D z - c_D dz/dt."""
        return self.drag.imag / self.omega


def graded_half_line_nodes(
    k_max: float, extent: float, grid: SpectralGrid, levels: int = GRADING_LEVELS
) -> tuple[FloatArray, FloatArray]:
    """`spectral.half_line_nodes` with its first panel (0, P) split geometrically at
    P 2^-levels, ..., P/4, P/2, each part with the grid's Gauss-Legendre nodes.

    Returns (k, w) in rad/m. The heave damping is a small difference of the two sidebands'
    responses, and much of it comes from a strip k_par < ~4 s / (mu0 sigma b v) next to
    k_par = 0 (below the drag peak of each component, where its damping is positive), which
    the steady forces' uniform panels do not resolve at high speed (2 % in c at 50 m/s)."""
    k, w = half_line_nodes(k_max, extent, grid)
    first = 2.0 * np.pi / extent / grid.panels_per_period
    keep = k > first
    edges = np.concatenate([[0.0], first * 2.0 ** -np.arange(levels, -1, -1, dtype=float)])
    x, wx = np.polynomial.legendre.leggauss(grid.nodes_per_panel)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    k_low = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    w_low = (half[:, None] * wx[None, :]).ravel()
    return np.concatenate([k_low, k[keep]]), np.concatenate([w_low, w[keep]])


def heave_nodes(
    array: HalbachArray, min_gap: float, grid: SpectralGrid = DEFAULT_GRID, finite_width: bool = True
) -> SpectralNodes:
    """The nodes of `levitation.track_nodes` (gaps >= min_gap m) with the k_x axis graded
    towards 0 (`graded_half_line_nodes`)."""
    return track_nodes(array, min_gap, grid, finite_width, kx_nodes=graded_half_line_nodes)


def plate_heave_stiffness(
    nodes: SpectralNodes, plate: Plate, gaps: FloatArray, speeds: FloatArray, omegas: FloatArray
) -> tuple[ComplexArray, ComplexArray]:
    """K_L and K_D (module docstring) on a (gap, speed, heave frequency) grid.

    nodes: the source's spectral nodes (`heave_nodes`; any nodes whose
      k_perp, if any, enters only through s). gaps: m, > 0, shape (ng,). speeds: m/s of
      the source along +k_par relative to the plate, shape (nv,). omegas: heave angular
      frequencies w, rad/s, shape (nw,) (any sign: K(-w) = conj K(w)).
    Returns (K_L, K_D), complex N/m, each shape (ng, nv, nw).
    """
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    if np.any(gaps <= 0.0):
        raise ValueError(f"gaps must be positive, got min {gaps.min()} m")
    shape = (gaps.size, speeds.size, omegas.size)
    k_lift: ComplexArray = np.zeros((gaps.size, speeds.size * omegas.size), dtype=np.complex128)
    k_drag: ComplexArray = np.zeros_like(k_lift)
    for start in range(0, nodes.s.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        s, kp = nodes.s[sl], nodes.k_par[sl]
        decay = (nodes.weight[sl] * nodes.power[sl])[None, :] * np.exp(-2.0 * np.outer(gaps, s))  # (ng, nc)
        kv = (-np.outer(kp, speeds))[:, :, None]  # plate-frame frequency of the steady field, (nc, nv, 1)
        s3 = s[:, None, None]
        r0 = reflection_coefficient(s3, kv, plate)
        r_up = reflection_coefficient(s3, kv + omegas[None, None, :], plate)
        r_down = np.conj(reflection_coefficient(s3, kv - omegas[None, None, :], plate))
        lift_term = s3 * (r0.real + 0.5 * (r_up + r_down))  # (nc, nv, nw)
        drag_term = kp[:, None, None] * (-r0.imag + 0.5j * (r_up - r_down))
        k_lift -= decay @ lift_term.reshape(s.size, -1)
        k_drag -= decay @ drag_term.reshape(s.size, -1)
    k_lift /= MU0
    k_drag /= MU0
    return k_lift.reshape(shape), k_drag.reshape(shape)


def plate_heave_damping_limit(
    nodes: SpectralNodes, plate: Plate, gaps: FloatArray, speeds: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The heave damping coefficients at w -> 0, lim Im K / w, N s/m, each shape (ng, nv).

    From the exact derivative dR/dOmega (`conductor.reflection_coefficient_frequency_slope`):
    c_L = -(1/mu0) sum w_n |B|^2 s Im dR/dOmega, c_D = -(1/mu0) sum w_n |B|^2 k_par Re dR/dOmega.
    Arguments as `plate_heave_stiffness`."""
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    c_lift = np.zeros((gaps.size, speeds.size))
    c_drag = np.zeros_like(c_lift)
    for start in range(0, nodes.s.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        s, kp = nodes.s[sl], nodes.k_par[sl]
        decay = (nodes.weight[sl] * nodes.power[sl])[None, :] * np.exp(-2.0 * np.outer(gaps, s))
        lift, drag = np.empty((s.size, speeds.size)), np.empty((s.size, speeds.size))  # (nc, nv) integrands
        for block in speed_blocks(speeds.size, _CHUNK):  # bounds the temporaries, same sums
            slope = reflection_coefficient_frequency_slope(s[:, None], -np.outer(kp, speeds[block]), plate)
            lift[:, block] = s[:, None] * slope.imag
            drag[:, block] = kp[:, None] * slope.real
        c_lift -= decay @ lift
        c_drag -= decay @ drag
    return c_lift / MU0, c_drag / MU0


def heave_stiffness_map(
    array: HalbachArray,
    plate: Plate,
    gaps: FloatArray,
    speeds: FloatArray,
    omegas: FloatArray,
    grid: SpectralGrid = DEFAULT_GRID,
    finite_width: bool = True,
) -> dict[str, ComplexArray]:
    """Dynamic stiffness of the array's track forces on a (gap, speed, frequency) grid.

    gaps: m, > 0, shape (ng,). speeds: m/s, shape (nv,). omegas: rad/s, shape (nw,).
    Returns complex arrays of shape (ng, nv, nw): lift and drag (K_L, K_D in N/m, N/m^2
    per metre of width when not finite_width)."""
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    nodes = heave_nodes(array, float(gaps.min()), grid, finite_width)
    k_lift, k_drag = plate_heave_stiffness(nodes, plate, gaps, np.asarray(speeds, dtype=float), omegas)
    return {"lift": k_lift, "drag": k_drag}


def heave_dynamic_stiffness(
    array: HalbachArray,
    plate: Plate,
    gap: float,
    speed: float,
    omega: float,
    grid: SpectralGrid = DEFAULT_GRID,
    finite_width: bool = True,
) -> HeaveStiffness:
    """K_L and K_D of the array at `gap` (m) and `speed` (m/s) over `plate`, for heave at
    angular frequency `omega` (rad/s, > 0 for the damping properties)."""
    m = heave_stiffness_map(array, plate, np.array([gap]), np.array([speed]), np.array([omega]), grid, finite_width)
    return HeaveStiffness(lift=complex(m["lift"][0, 0, 0]), drag=complex(m["drag"][0, 0, 0]), omega=float(omega))


def heave_damping_limit(
    array: HalbachArray,
    plate: Plate,
    gap: float,
    speed: float,
    grid: SpectralGrid = DEFAULT_GRID,
    finite_width: bool = True,
) -> tuple[float, float]:
    """(c_L, c_D) at w -> 0, N s/m, of the array at `gap` m and `speed` m/s."""
    c_lift, c_drag = plate_heave_damping_limit(
        heave_nodes(array, gap, grid, finite_width), plate, np.array([gap]), np.array([speed])
    )
    return float(c_lift[0, 0]), float(c_drag[0, 0])
