"""Forces between a field source and a conducting plate moving in its own plane.

Both the track plate (under the array) and the end damping plates (beside its end faces)
are this problem: a source on one side of a plate that moves relative to it along one
in-plane direction p. With B(k) the spectrum of the incident normal field on the plate's
surface and R(k) the plate's reflection coefficient (`conductor.reflection_coefficient`),
the Maxwell stress on a plane between plate and source and Parseval's theorem give the
forces on the source:

    normal (repulsion) = -1/(4 pi^2 mu0) * 2 * integral |B|^2 Re R        d^2k
    along p            = -1/(4 pi^2 mu0) * 2 * integral (kp / s) |B|^2 Im R  d^2k

(the two-dimensional problem per metre of width has -1/(pi mu0) and an integral over k).
The source's speed u along +p makes the plate move at V = -u in the source's frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.conductor import Plate, reflection_coefficient, reflection_coefficient_slope

_CHUNK = 40_000  # spectral nodes per block of work; bounds memory in the maps
CELLS = 80_000  # spectral nodes x speeds per block of the elementwise work: 1.3 MB per complex temporary

FORCE_MAP_FIELDS = (
    "normal",
    "resistance",
    "normal_dgap",
    "resistance_dgap",
    "normal_dspeed",
    "resistance_dspeed",
    "normal_dgap_dspeed",
    "resistance_dgap_dspeed",
    "cross_damping",
)


def speed_blocks(n_speeds: int, chunk: int) -> list[slice]:
    """Slices of a map's speed axis (n_speeds long), each of at most CELLS // chunk speeds
    (at least one). The maps evaluate the reflection coefficients of a block of `chunk`
    spectral nodes speed block by speed block (their many complex temporaries, of 151
    relative speeds at once, took 2 GB) into float arrays of all the speeds, and sum those
    over the nodes in one product each: the sums are the same products as of the whole
    block, so the maps are the same to the bit (a product of fewer columns rounds otherwise)."""
    step = max(1, CELLS // chunk)
    return [slice(start, start + step) for start in range(0, n_speeds, step)]


@dataclass(frozen=True)
class SpectralNodes:
    """Flattened quadrature nodes of a plate-force integral over the part of k-space that
    the integrand's symmetries need (it is even under k -> -k); `weight` holds the
    quadrature weight times the symmetry factor times 2 / (4 pi^2) (2 / (2 pi) in two
    dimensions), so that normal force = -(1/mu0) sum(weight * power * exp(-2 s gap) Re R)."""

    k_par: FloatArray  # rad/m, along the relative motion
    k_perp: FloatArray  # rad/m, in-plane across it (zeros in two dimensions)
    s: FloatArray  # rad/m, |k|
    weight: FloatArray  # 1/m^2 (1/m in two dimensions)
    power: FloatArray  # |B|^2 of the source on the reference plane, T^2 m^4 (T^2 m^2 in 2D)
    symmetric_perp: bool  # only k_perp >= 0 is stored; the integrand is even in k_perp


def plate_force_map(nodes: SpectralNodes, plate: Plate, gaps: FloatArray, speeds: FloatArray) -> dict[str, FloatArray]:
    """Forces on the source and their exact derivatives on a (gap, speed) grid.

    gaps: m from the reference plane to the plate surface, shape (ng,).
    speeds: m/s of the source along +p relative to the plate, shape (nv,).
    Returns arrays of shape (ng, nv):
      normal (N, away from the plate), resistance (N, against the motion: the force
      along +p is -resistance), their derivatives *_dgap (N/m), *_dspeed (N s/m) and
      *_dgap_dspeed (N s/m^2), and cross_damping (N s/m: the force across the motion
      is -cross_damping times a small velocity across it; needs symmetric_perp).
    """
    gaps = np.atleast_1d(np.asarray(gaps, dtype=float))
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if np.any(gaps <= 0.0):
        raise ValueError(f"gaps must be positive, got min {gaps.min()} m")
    out: dict[str, FloatArray] = {name: np.zeros((gaps.size, speeds.size)) for name in FORCE_MAP_FIELDS}
    c = MU0 * plate.conductivity
    for start in range(0, nodes.s.size, _CHUNK):
        sl = slice(start, start + _CHUNK)
        s, kp, kq = nodes.s[sl], nodes.k_par[sl], nodes.k_perp[sl]
        base = (nodes.weight[sl] * nodes.power[sl])[:, None]
        decay = np.exp(-2.0 * np.outer(gaps, s))  # (ng, nc)
        decay_s = decay * s
        # the integrands over (nc, nv), their reflection coefficients evaluated speed block by speed
        # block: R's (re, im), then its slope's (dre, dim, cross), so at most three are held
        re, im = np.empty((s.size, speeds.size)), np.empty((s.size, speeds.size))
        for block in speed_blocks(speeds.size, _CHUNK):
            r = reflection_coefficient(s[:, None], -np.outer(kp, speeds[block]), plate)  # k . V, V = -speed
            re[:, block] = base * r.real
            im[:, block] = base * (kp / s)[:, None] * r.imag
        out["normal"] -= decay @ re
        out["resistance"] += decay @ im
        out["normal_dgap"] += 2.0 * (decay_s @ re)  # = decay_s @ (2 re) to the bit: scaling by 2 is exact
        out["resistance_dgap"] -= 2.0 * (decay_s @ im)
        dre, dim = re, im  # their memory, reused
        cross = np.empty((s.size, speeds.size)) if nodes.symmetric_perp else None
        for block in speed_blocks(speeds.size, _CHUNK):
            slope = reflection_coefficient_slope(s[:, None], -np.outer(kp, speeds[block]), plate)
            # d/dspeed of d = -j c kp V = j c kp speed
            dr = slope * (1j * c * kp)[:, None]
            dre[:, block] = base * dr.real
            dim[:, block] = base * (kp / s)[:, None] * dr.imag
            if cross is not None:
                # dF_perp/dV_perp at V_perp = 0 (V_perp = minus the source's velocity across)
                cross[:, block] = base * (kq / s)[:, None] * (slope * (-1j * c * kq)[:, None]).imag
        out["normal_dspeed"] -= decay @ dre
        out["resistance_dspeed"] += decay @ dim
        out["normal_dgap_dspeed"] += 2.0 * (decay_s @ dre)
        out["resistance_dgap_dspeed"] -= 2.0 * (decay_s @ dim)
        if cross is not None:
            out["cross_damping"] -= decay @ cross
    for name in out:
        out[name] /= MU0
    return out


def plate_forces(
    nodes: SpectralNodes, plate: Plate, gap: float, speed: float, cross_speed: float = 0.0
) -> tuple[float, float, float]:
    """(normal, resistance, cross) force on the source at one gap (m) and velocity
    (`speed` along p, `cross_speed` across it, m/s). cross is the force along +q, N."""
    if gap <= 0.0:
        raise ValueError(f"gap must be positive, got {gap} m")
    g = nodes.weight * nodes.power * np.exp(-2.0 * nodes.s * gap)
    if cross_speed == 0.0 or not nodes.symmetric_perp:
        if cross_speed != 0.0:
            raise ValueError("a velocity across the motion needs nodes with k_perp >= 0 mirrored")
        r = reflection_coefficient(nodes.s, -nodes.k_par * speed, plate)
        return (
            -float(np.sum(g * r.real)) / MU0,
            float(np.sum(g * (nodes.k_par / nodes.s) * r.imag)) / MU0,
            0.0,
        )
    normal = resistance = cross = 0.0
    for sign in (1.0, -1.0):  # the two mirrored halves, each with half the weight
        kq = sign * nodes.k_perp
        r = reflection_coefficient(nodes.s, -(nodes.k_par * speed + kq * cross_speed), plate)
        normal -= 0.5 * float(np.sum(g * r.real)) / MU0
        resistance += 0.5 * float(np.sum(g * (nodes.k_par / nodes.s) * r.imag)) / MU0
        cross -= 0.5 * float(np.sum(g * (kq / nodes.s) * r.imag)) / MU0
    return normal, resistance, cross


def image_force(nodes: SpectralNodes, gap: float) -> float:
    """Normal force over a perfect conductor (R = -1), N (N/m in 2D)."""
    return float(np.sum(nodes.weight * nodes.power * np.exp(-2.0 * nodes.s * gap))) / MU0
