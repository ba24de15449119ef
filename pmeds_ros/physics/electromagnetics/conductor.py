"""Conducting plates: materials, conductivity versus temperature, skin depth, and the
response of a moving plate to a source field (the reflection coefficient).

The reflection coefficient is the standard steady-state result for a non-magnetic plate
of thickness b and conductivity sigma moving in its own plane under a source on one side
(Reitz 1970; Paudel and Bird, IEEE Trans. Magn. 48(1), 2012), written for one Fourier
component exp(j(kp p + kq q)) of the field normal to the plate, with s = |k| and
gamma^2 = s^2 + j mu0 sigma kp V, V being the plate's velocity along p relative to the
source.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.arrays import ComplexArray, FloatArray
from pmeds_ros.physics.constants import MU0, REFERENCE_TEMPERATURE


@dataclass(frozen=True)
class Material:
    """A non-magnetic conductor (relative permeability 1)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    name: str
    conductivity_22c: Annotated[float, Gt(0)]  # S/m at 22 degC
    temperature_coefficient: Annotated[float, Ge(0)]  # 1/K, alpha of seed Eq. 6

    def conductivity(self, temperature: float = REFERENCE_TEMPERATURE) -> float:
        """Conductivity in S/m at `temperature` in degC, seed Eq. 6:
        sigma(T) = sigma22 / (1 + alpha (T - 22))."""
        denominator = 1.0 + self.temperature_coefficient * (temperature - REFERENCE_TEMPERATURE)
        if denominator <= 0.0:
            raise ValueError(
                f"{self.name}: temperature {temperature} degC is outside the range of the "
                f"linear model sigma22 / (1 + alpha (T - 22)) (alpha = {self.temperature_coefficient} 1/K)"
            )
        return self.conductivity_22c / denominator


ALUMINIUM = Material("aluminium", 3.8e7, 0.0043)
COPPER = Material("copper", 5.8e7, 0.0039)
MATERIALS = {m.name: m for m in (ALUMINIUM, COPPER)}


@dataclass(frozen=True)
class Plate:
    """A flat conducting plate, infinite in its own plane."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    thickness: Annotated[float, Gt(0)]  # m
    conductivity: Annotated[float, Gt(0)]  # S/m


def skin_depth(frequency: float | FloatArray, conductivity: float) -> float | FloatArray:
    """Electromagnetic skin depth delta = 1 / sqrt(pi f mu0 sigma), m (f in Hz, sigma in S/m)."""
    return 1.0 / np.sqrt(np.pi * np.asarray(frequency) * MU0 * conductivity)


def seed_skin_depth(pole_pitch: float, conductivity: float, speed: float | FloatArray) -> float | FloatArray:
    """Skin depth as written in seed Eq. 4, delta_d = sqrt(tau / (mu0 mu_r sigma pi v)), m.

    pole_pitch tau in m (half a wavelength), speed v in m/s. It is smaller by sqrt(2)
    than `skin_depth` at the excitation frequency f = v / (2 tau)."""
    return np.sqrt(pole_pitch / (MU0 * conductivity * np.pi * np.asarray(speed)))


def thin_plate_characteristic_speed(plate: Plate) -> float:
    """w = 2 / (mu0 sigma b), m/s: the speed at which a thin plate's drag peaks
    (lift ratio v^2 / (v^2 + w^2), drag / lift = w / v)."""
    return 2.0 / (MU0 * plate.conductivity * plate.thickness)


def reflection_coefficient(s: FloatArray, kv: FloatArray, plate: Plate) -> ComplexArray:
    """Reflection coefficient R of the plate for the normal field component.

    s: |k| of each Fourier component, rad/m (> 0), any shape.
    kv: k . V, the wavenumber along the plate's relative velocity times that velocity,
        rad/s, broadcastable with s.
    Returns R (complex, same shape): the normal field just above the plate is
    B_inc (1 + R); R -> 0 for no conductor or no motion, R -> -1 for a perfect conductor.
    """
    # s^2 - gamma^2, formed directly so that R stays accurate where it is small.
    d = -1j * MU0 * plate.conductivity * kv
    gamma = np.sqrt(s * s - d)
    e = np.exp(-2.0 * gamma * plate.thickness)
    s_minus_gamma = d / (s + gamma)
    result: ComplexArray = d * (1.0 - e) / ((s + gamma) ** 2 - s_minus_gamma**2 * e)
    return result


def reflection_coefficient_slope(s: FloatArray, kv: FloatArray, plate: Plate) -> ComplexArray:
    """dR/dd with d = s^2 - gamma^2 = -j mu0 sigma k.V (shapes as `reflection_coefficient`).

    Multiply by dd/dV = -j mu0 sigma k_V for the derivative with respect to a velocity."""
    d = -1j * MU0 * plate.conductivity * kv
    gamma = np.sqrt(s * s - d)
    b = plate.thickness
    e = np.exp(-2.0 * gamma * b)
    q = d / (s + gamma)  # s - gamma
    dgamma = -0.5 / gamma
    de = -2.0 * b * e * dgamma
    dq = 1.0 / (s + gamma) - d * dgamma / (s + gamma) ** 2
    denominator = (s + gamma) ** 2 - q * q * e
    ddenominator = 2.0 * (s + gamma) * dgamma - 2.0 * q * e * dq - q * q * de
    numerator = d * (1.0 - e)
    dnumerator = (1.0 - e) - d * de
    result: ComplexArray = (dnumerator * denominator - numerator * ddenominator) / denominator**2
    return result


def reflection_coefficient_frequency_slope(s: FloatArray, kv: FloatArray, plate: Plate) -> ComplexArray:
    """dR/dOmega, s (per rad/s), at the plate-frame angular frequency Omega = `kv` (shapes as
    `reflection_coefficient`): `reflection_coefficient_slope` times dd/dOmega = -j mu0 sigma."""
    result: ComplexArray = reflection_coefficient_slope(s, kv, plate) * (-1j * MU0 * plate.conductivity)
    return result
