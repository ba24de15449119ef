"""Electrodynamic response of the lateral force to sway motion: the sway dynamic stiffness.

The steady model has no lateral stiffness: over a plate infinite in y a lateral offset
changes nothing (`levitation.py`). A lateral velocity does change the eddy currents, and
`plate_forces.plate_force_map` tabulates that as the quasi-static `cross_damping`. Here the
array sways, y(t) = Re(dy e^{j w t}) with small dy, and the first-order response

    F_y(t) = -Re(K_Y(w) dy e^{j w t})

defines the complex sway dynamic stiffness K_Y (N/m): F_y = -k_Y y - c_Y dy/dt with
k_Y = Re K_Y (N/m) and c_Y = Im K_Y / w (N s/m; negative is negative damping).

Derivation (docs/physics.md, "Response to sway motion"), as for heave
(`heave_dynamics.py`): in the frame that moves with the array along x but not laterally,
the plate moves at V = -v along x and the array's field on the plate's surface is
B(k) e^{-s g0} e^{-j k_y y(t)} e^{j k.r}, to first order B e^{-s g0} (1 - j k_y Re(dy e^{jwt})):
heave's factor -s dz becomes -j k_y dy. The plate answers each sideband k.V +- w with
R+- = R(s, k.V +- w); the lateral Maxwell stress (kernel -j k_y / s on S(k) E(-k)) gives

    K_Y(w) = (1/mu0) sum W_n P_n e^{-2 s g0} (k_y^2 / s) [Re R0 - (R+ + conj R-) / 2]

on the package's nodes (R0 = R(s, k.V)). So K_Y(0) = 0 exactly (no static stiffness), and
as w -> 0, c_Y -> -(1/mu0) sum W_n P_n e^{-2 s g0} (k_y^2 / s) Im dR/dOmega, which is the
steady model's `cross_damping` (the tabulated `lateral_damping`). Node by node,
Im K_Y = (k_y / s)^2 Im K_L: each component damps sway as it damps heave, weighted by the
square of its lateral direction cosine. An array symmetric in y couples sway to neither
lift nor drag at first order (their kernels are even in k_y, the sway term odd).
"""

from __future__ import annotations

import numpy as np

from pmeds_ros.physics.arrays import ComplexArray, FloatArray
from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import (
    Plate,
    reflection_coefficient,
    reflection_coefficient_frequency_slope,
)
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.heave_dynamics import heave_nodes
from pmeds_ros.physics.electromagnetics.levitation import DEFAULT_GRID
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, speed_blocks
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid

_CHUNK = 20_000  # spectral nodes per block of work; bounds memory


def plate_sway_stiffness(
    nodes: SpectralNodes, plate: Plate, gaps: FloatArray, speeds: FloatArray, omegas: FloatArray
) -> ComplexArray:
    """K_Y (module docstring) on a (gap, speed, sway frequency) grid.

    nodes: the source's spectral nodes (`heave_dynamics.heave_nodes`; the integrand is even
      in k_perp, so the quarter plane of a symmetric source serves). gaps: m, > 0, shape
      (ng,). speeds: m/s of the source along +k_par relative to the plate, shape (nv,).
      omegas: sway angular frequencies w, rad/s, shape (nw,) (K_Y(-w) = conj K_Y(w)).
    Returns K_Y, complex N/m, shape (ng, nv, nw).
    """
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    if np.any(gaps <= 0.0):
        raise ValueError(f"gaps must be positive, got min {gaps.min()} m")
    k_sway: ComplexArray = np.zeros((gaps.size, speeds.size * omegas.size), dtype=np.complex128)
    for start in range(0, nodes.s.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        s, kp, kq = nodes.s[sl], nodes.k_par[sl], nodes.k_perp[sl]
        decay = (nodes.weight[sl] * nodes.power[sl] * kq * kq / s)[None, :] * np.exp(-2.0 * np.outer(gaps, s))
        kv = (-np.outer(kp, speeds))[:, :, None]  # plate-frame frequency of the steady field, (nc, nv, 1)
        s3 = s[:, None, None]
        r0 = reflection_coefficient(s3, kv, plate)
        r_up = reflection_coefficient(s3, kv + omegas[None, None, :], plate)
        r_down = np.conj(reflection_coefficient(s3, kv - omegas[None, None, :], plate))
        term = r0.real - 0.5 * (r_up + r_down)  # (nc, nv, nw)
        k_sway += decay @ term.reshape(s.size, -1)
    return (k_sway / MU0).reshape(gaps.size, speeds.size, omegas.size)


def plate_sway_damping_limit(nodes: SpectralNodes, plate: Plate, gaps: FloatArray, speeds: FloatArray) -> FloatArray:
    """The sway damping coefficient at w -> 0, c_Y = lim Im K_Y / w, N s/m, shape (ng, nv):
    c_Y = -(1/mu0) sum W_n P_n e^{-2 s g} (k_perp^2 / s) Im dR/dOmega, from the exact
    `conductor.reflection_coefficient_frequency_slope`. Arguments as `plate_sway_stiffness`; with
    `heave_nodes` this is the tabulated `lateral_damping` (`force_tables.py`)."""
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    c_sway = np.zeros((gaps.size, speeds.size))
    for start in range(0, nodes.s.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        s, kp, kq = nodes.s[sl], nodes.k_par[sl], nodes.k_perp[sl]
        decay = (nodes.weight[sl] * nodes.power[sl] * kq * kq / s)[None, :] * np.exp(-2.0 * np.outer(gaps, s))
        integrand = np.empty((s.size, speeds.size))  # (nc, nv)
        for block in speed_blocks(speeds.size, _CHUNK):  # bounds the temporaries, same sums
            integrand[:, block] = reflection_coefficient_frequency_slope(
                s[:, None], -np.outer(kp, speeds[block]), plate
            ).imag
        c_sway -= decay @ integrand
    return c_sway / MU0


def sway_stiffness_map(
    array: HalbachArray,
    plate: Plate,
    gaps: FloatArray,
    speeds: FloatArray,
    omegas: FloatArray,
    grid: SpectralGrid = DEFAULT_GRID,
) -> ComplexArray:
    """K_Y of the (finite-width) array over the track plate, complex N/m, shape (ng, nv, nw).

    gaps: m, > 0, shape (ng,). speeds: m/s, shape (nv,). omegas: rad/s, shape (nw,)."""
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    nodes = heave_nodes(array, float(gaps.min()), grid, finite_width=True)
    return plate_sway_stiffness(nodes, plate, gaps, np.asarray(speeds, dtype=float), omegas)


def sway_dynamic_stiffness(
    array: HalbachArray, plate: Plate, gap: float, speed: float, omega: float, grid: SpectralGrid = DEFAULT_GRID
) -> complex:
    """K_Y (complex N/m) of the array at `gap` (m) and `speed` (m/s) over `plate`, for sway
    at angular frequency `omega` (rad/s); c_Y = K_Y.imag / omega (N s/m)."""
    m = sway_stiffness_map(array, plate, np.array([gap]), np.array([speed]), np.array([omega]), grid)
    return complex(m[0, 0, 0])
