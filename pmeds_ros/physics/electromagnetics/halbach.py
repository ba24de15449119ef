"""The Halbach magnet array and the spectra of the field it makes on a plane.

Frame of the array (REP 103): x along the array (the direction of travel), y across it,
z up. Block i (i = 0 .. N-1) sits at x_i, centred on the array's middle; its magnetisation
points at the angle theta_i = theta_0 + 2 pi i / M from +z towards +x, so the strong side
is below, facing the track. The field is computed from the equivalent magnetic surface
charges sigma = M . n of each uniformly magnetised block (relative permeability 1).

Fourier transforms follow F(k) = integral f(x) exp(-j k x) dx.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.arrays import ComplexArray, FloatArray
from pmeds_ros.physics.electromagnetics.spectral import sinc


@dataclass(frozen=True)
class HalbachArray:
    """A linear Halbach array of identical rectangular blocks (seed Table 1)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    n_blocks: Annotated[int, Ge(1)]  # blocks along x
    block_length: Annotated[float, Gt(0)]  # m, along x
    width: Annotated[float, Gt(0)]  # m, along y
    thickness: Annotated[float, Gt(0)]  # m, along z
    remanence: Annotated[float, Gt(0)]  # T
    blocks_per_wavelength: Annotated[int, Ge(2)]  # M; 360/M degrees between neighbours
    first_block_angle: float = 0.0  # deg from +z towards +x; 0: the end blocks point up

    @property
    def length(self) -> float:
        """Array length N l, m."""
        return self.n_blocks * self.block_length

    @property
    def wavelength(self) -> float:
        """Spatial period M l, m."""
        return self.blocks_per_wavelength * self.block_length

    @property
    def pole_pitch(self) -> float:
        """Half the wavelength, m."""
        return 0.5 * self.wavelength

    @property
    def wavenumber(self) -> float:
        """Fundamental wavenumber k0 = 2 pi / wavelength, rad/m."""
        return 2.0 * math.pi / self.wavelength

    @property
    def volume(self) -> float:
        """Magnet volume, m^3."""
        return self.length * self.width * self.thickness

    def block_centres(self) -> FloatArray:
        """x of each block's centre, m, shape (N,)."""
        i = np.arange(self.n_blocks, dtype=float)
        return (i - 0.5 * (self.n_blocks - 1)) * self.block_length

    def block_directions(self) -> tuple[FloatArray, FloatArray]:
        """Unit magnetisation (x, z) components of each block, each shape (N,)."""
        theta = np.deg2rad(self.first_block_angle) + 2.0 * np.pi * np.arange(self.n_blocks) / self.blocks_per_wavelength
        return np.sin(theta), np.cos(theta)

    def fundamental_amplitude(self) -> float:
        """Peak normal field of the ideal infinite array at its face, T:
        B0 = Br (1 - exp(-k0 d)) sin(pi/M) / (pi/M)."""
        a = math.pi / self.blocks_per_wavelength
        return self.remanence * (1.0 - math.exp(-self.wavenumber * self.thickness)) * math.sin(a) / a


def width_transform(ky: FloatArray, width: float) -> FloatArray:
    """Transform of a centred rectangle of `width` m along y, m."""
    return width * sinc(0.5 * ky * width)


def track_face_spectrum(array: HalbachArray, kx: FloatArray, ky: FloatArray | None) -> ComplexArray:
    """Spectrum of the vertical field Bz on the plane of the array's lower face.

    The field below the face at depth h is this spectrum times exp(-s h), s = |k|.
    kx: rad/m, shape (nx,). ky: rad/m, shape (ny,), or None for the two-dimensional
    (infinitely wide) array, whose spectrum is per metre of width.
    Returns T m^2, shape (nx, ny) (T m, shape (nx,), when ky is None).
    """
    x_i = array.block_centres()
    ux, uz = array.block_directions()
    phase = np.exp(-1j * np.outer(kx, x_i))  # (nx, N)
    block = array.block_length * sinc(0.5 * kx * array.block_length)
    sum_z = block * (phase @ uz)
    sum_x = block * (phase @ ux)
    if ky is None:
        depth1 = 1.0 - np.exp(-np.abs(kx) * array.thickness)
        result1: ComplexArray = 0.5 * array.remanence * depth1 * (sum_z + 1j * np.sign(kx) * sum_x)
        return result1
    s = np.hypot(kx[:, None], ky[None, :])
    depth = 1.0 - np.exp(-s * array.thickness)
    kx_over_s = kx[:, None] / s
    wy = width_transform(ky, array.width)[None, :]
    result: ComplexArray = np.asarray(
        0.5 * array.remanence * depth * wy * (sum_z[:, None] + 1j * kx_over_s * sum_x[:, None]), dtype=np.complex128
    )
    return result


def end_face_spectrum(array: HalbachArray, ky: FloatArray, kz: FloatArray, end: int = 1) -> ComplexArray:
    """Spectrum of the field normal to the plane of one end face, on that plane.

    The plane is x = +L/2 (end = +1, front) or x = -L/2 (end = -1, rear); y and z are
    measured from the array's centre line and mid-height. The field beyond the plane at
    distance h is this spectrum times exp(-s h), s = |(ky, kz)|. Only |spectrum| is
    physical for the forces; the sign convention of the normal is the outward one.
    ky: rad/m, shape (ny,). kz: rad/m, shape (nz,). Returns T m^2, shape (ny, nz).
    """
    if end not in (1, -1):
        raise ValueError(f"end must be +1 (front) or -1 (rear), got {end}")
    ux, uz = array.block_directions()
    if end == -1:  # mirror x -> -x: the rear block becomes the first, Mx changes sign
        ux, uz = -ux[::-1], uz[::-1]
    n = array.n_blocks
    l = array.block_length
    s = np.hypot(ky[:, None], kz[None, :])
    # distance from each block's outer face to the end plane: (N - 1 - i) l
    decay = np.exp(-s[..., None] * (l * np.arange(n - 1, -1, -1, dtype=float)))  # (ny, nz, N)
    sum_x = decay @ ux
    sum_z = decay @ uz
    wy = width_transform(ky, array.width)[:, None]
    hz = (array.thickness * sinc(0.5 * kz * array.thickness))[None, :]
    result: ComplexArray = np.asarray(
        0.5 * array.remanence * wy * hz * (1.0 - np.exp(-s * l)) * (sum_x - 1j * (kz[None, :] / s) * sum_z),
        dtype=np.complex128,
    )
    return result
