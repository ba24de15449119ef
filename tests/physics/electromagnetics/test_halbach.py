"""Source-field spectra of the Halbach array against direct surface-charge computations."""

from __future__ import annotations

import numpy as np
import pytest

from pmeds_ros.physics.constants import MU0
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray, end_face_spectrum, track_face_spectrum
from pmeds_ros.physics.electromagnetics.levitation import image_lift
from tests.conftest import replace_array


def direct_bz_2d(array: HalbachArray, x: float, depth: float) -> float:
    """Bz at (x, -depth) of the infinitely wide array whose lower face is at z = 0 (a
    negative depth is above the face), T, from the closed-form fields of its charged
    faces (sigma = Br u . n / mu0)."""
    x_i = array.block_centres()
    ux, uz = array.block_directions()
    l, d, br = array.block_length, array.thickness, array.remanence
    z = -depth
    total = 0.0
    for xc, mx, mz in zip(x_i, ux, uz, strict=True):
        x1, x2 = xc - l / 2, xc + l / 2
        for z0, sign in ((d, 1.0), (0.0, -1.0)):  # top +Mz, bottom -Mz
            dz = z - z0
            total += sign * mz * br / (2 * np.pi) * (np.arctan((x2 - x) / dz) - np.arctan((x1 - x) / dz))
        for x0, sign in ((x2, 1.0), (x1, -1.0)):  # front +Mx, rear -Mx
            r1 = (x - x0) ** 2 + (z - 0.0) ** 2
            r2 = (x - x0) ** 2 + (z - d) ** 2
            total += sign * mx * br / (4 * np.pi) * np.log(r1 / r2)
    return total


@pytest.mark.parametrize("x", [0.0, 0.037, -0.11, 0.2])
def test_track_spectrum_inverts_to_the_direct_field(array: HalbachArray, x: float) -> None:
    depth = 0.01
    k = np.linspace(-4000.0, 4000.0, 400_000)
    spectrum = track_face_spectrum(array, k, None) * np.exp(-np.abs(k) * depth)
    bz = float(np.real(np.trapezoid(spectrum * np.exp(1j * k * x), k)) / (2 * np.pi))
    assert bz == pytest.approx(direct_bz_2d(array, x, depth), rel=1e-4, abs=1e-4)


def direct_end_bx(array: HalbachArray, distance: float, y: float, z: float, end: int, n: int = 80) -> float:
    """Normal field (outward) at `distance` beyond an end face, at (y, z) from the centre
    line and mid-height, T: Gauss-Legendre quadrature of every face's charge."""
    g, w = np.polynomial.legendre.leggauss(n)
    x_i = array.block_centres()
    ux, uz = array.block_directions()
    l, d, width, br = array.block_length, array.thickness, array.width, array.remanence
    px = end * (array.length / 2 + distance)
    target = np.array([px, y, z])

    def rect(axis_fixed: int, fixed: float, ranges: list[tuple[float, float]], sigma: float) -> float:
        (a0, a1), (b0, b1) = ranges
        ua = 0.5 * (a1 - a0) * g + 0.5 * (a1 + a0)
        ub = 0.5 * (b1 - b0) * g + 0.5 * (b1 + b0)
        wa, wb = 0.5 * (a1 - a0) * w, 0.5 * (b1 - b0) * w
        aa, bb = np.meshgrid(ua, ub, indexing="ij")
        pts = np.zeros((*aa.shape, 3))
        free = [i for i in range(3) if i != axis_fixed]
        pts[..., axis_fixed] = fixed
        pts[..., free[0]] = aa
        pts[..., free[1]] = bb
        r = target - pts
        dist3 = np.linalg.norm(r, axis=-1) ** 3
        return float(sigma * np.sum(np.outer(wa, wb) * r[..., 0] / dist3) / (4 * np.pi))

    hx = 0.0
    for xc, mx, mz in zip(x_i, ux, uz, strict=True):
        span_y = (-width / 2, width / 2)
        if abs(mx) > 1e-12:
            hx += rect(0, xc + l / 2, [span_y, (-d / 2, d / 2)], mx)
            hx += rect(0, xc - l / 2, [span_y, (-d / 2, d / 2)], -mx)
        if abs(mz) > 1e-12:
            hx += rect(2, d / 2, [(xc - l / 2, xc + l / 2), span_y], mz)
            hx += rect(2, -d / 2, [(xc - l / 2, xc + l / 2), span_y], -mz)
    return end * br * hx  # B = mu0 H with mu0 M = Br u; outward normal is end * x


@pytest.mark.parametrize("end,y,z", [(1, 0.0, 0.0), (1, 0.05, 0.02), (-1, 0.0, -0.01), (-1, -0.08, 0.025)])
def test_end_spectrum_inverts_to_the_direct_field(array: HalbachArray, end: int, y: float, z: float) -> None:
    distance = 0.015
    ky = np.linspace(-1500.0, 1500.0, 1500)  # an even count keeps k = 0 off the grid
    kz = np.linspace(-1500.0, 1500.0, 1500)
    spec = end_face_spectrum(array, ky, kz, end) * np.exp(-np.hypot(ky[:, None], kz[None, :]) * distance)
    phase = np.exp(1j * (ky[:, None] * y + kz[None, :] * z))
    field = float(np.real(np.trapezoid(np.trapezoid(spec * phase, kz, axis=1), ky))) / (4 * np.pi**2)
    assert field == pytest.approx(direct_end_bx(array, distance, y, z, end), rel=2e-3, abs=2e-4)


def test_long_array_approaches_the_ideal_fundamental(array: HalbachArray) -> None:
    """Per unit length, the image lift of a long array -> B0^2 exp(-2 k0 g) / mu0 with the
    ideal Halbach fundamental B0 = Br (1 - exp(-k0 d)) sin(pi/M)/(pi/M) (end effects ~ 1/N,
    removed by Richardson extrapolation)."""
    gap = 0.05
    per_length = []
    for n in (161, 321):
        long = replace_array(array, n_blocks=n)
        per_length.append(image_lift(long, gap, finite_width=False) / long.length)
    extrapolated = 2 * per_length[1] - per_length[0]
    b0 = array.fundamental_amplitude()
    assert extrapolated == pytest.approx(b0**2 * np.exp(-2 * array.wavenumber * gap) / MU0, rel=2e-3)


def test_strong_side_faces_the_track(array: HalbachArray) -> None:
    """The default rotation (from +z towards +x along +x) puts the strong side below."""
    long = replace_array(array, n_blocks=33)
    below = max(abs(direct_bz_2d(long, x, 0.01)) for x in np.linspace(-0.16, 0.16, 33))
    above = max(abs(direct_bz_2d(long, x, -(long.thickness + 0.01))) for x in np.linspace(-0.16, 0.16, 33))
    assert below > 10 * above
