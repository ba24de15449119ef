"""Frequency weightings for whole-body vibration: Wk (vertical, z) and Wd (horizontal,
x and y) of ISO 2631-1:1997 Annex A, and Wb (vertical, railway comfort) of ISO 2631-4:2001
Annex A / EN 12299, with the parameters tabulated in ISO 8041:2005; and the
frequency-weighted r.m.s. acceleration a_w.

Each weighting is the product, in s = j 2 pi f (rad/s), of
  band-limiting high-pass  H_h = s^2 / (s^2 + w1 s / Q1 + w1^2)
  band-limiting low-pass   H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2)        (Q1 = Q2 = 1/sqrt 2)
  a-v transition           H_t = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)
  upward step              H_s = (w5 / w6)^2 (1 + s / (Q5 w5) + s^2 / w5^2) / (1 + s / (Q6 w6) + s^2 / w6^2)
and the gain K, with w_i = 2 pi f_i. Wd has no upward step (f5 = f6 = infinity).

a_w is computed in the frequency domain: the FFT of the mean-removed signal is multiplied
by the continuous H at each bin and transformed back. A bilinear-transformed filter would
warp frequency: at 1 kHz sampling its gain at 80 Hz is 3.4 % low (1.4 % with per-section
prewarping), while the FFT product applies the exact H; it also has no start transient
from the 0.4 Hz high-pass, whose settling would bias the r.m.s. of records a few seconds
long. The weighted signal is that of the record's periodic extension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from pmeds_ros.physics.arrays import ComplexArray, FloatArray

WeightingName = Literal["Wk", "Wd", "Wb"]


@dataclass(frozen=True)
class WeightingParameters:
    """Corner frequencies (Hz), quality factors and gain of one weighting; f5 = f6 = None
    means no upward step."""

    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float | None = None
    q5: float = 1.0
    f6: float | None = None
    q6: float = 1.0
    gain: float = 1.0
    q1: float = 1.0 / math.sqrt(2.0)
    q2: float = 1.0 / math.sqrt(2.0)


WEIGHTINGS: dict[str, WeightingParameters] = {
    # ISO 2631-1:1997 Annex A, as tabulated in ISO 8041:2005
    "Wk": WeightingParameters(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91),
    "Wd": WeightingParameters(f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63),
    # ISO 2631-4:2001 Table A.1 / EN 12299, as tabulated in ISO 8041:2005, which gives
    # Q1 = 1/sqrt 2 exactly where ISO 2631-4 rounds it to 0.71
    "Wb": WeightingParameters(f1=0.4, f2=100.0, f3=16.0, f4=16.0, q4=0.55, f5=2.5, q5=0.9, f6=4.0, q6=0.95, gain=1.024),
}


def weighting_parameters(name: WeightingName) -> WeightingParameters:
    """Parameters of weighting `name` ("Wk", "Wd" or "Wb")."""
    try:
        return WEIGHTINGS[name]
    except KeyError:
        raise ValueError(f"unknown frequency weighting {name!r}; expected one of {sorted(WEIGHTINGS)}") from None


def weighting_response(f: npt.ArrayLike, name: WeightingName) -> ComplexArray:
    """H(j 2 pi f) of the continuous weighting, f in Hz (any shape, kept)."""
    p = weighting_parameters(name)
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4 = (2.0 * np.pi * x for x in (p.f1, p.f2, p.f3, p.f4))
    h = s * s / (s * s + w1 / p.q1 * s + w1 * w1)
    h = h * w2 * w2 / (s * s + w2 / p.q2 * s + w2 * w2)
    h = h * (1.0 + s / w3) / (1.0 + s / (p.q4 * w4) + (s / w4) ** 2)
    if p.f5 is not None and p.f6 is not None:
        w5, w6 = 2.0 * np.pi * p.f5, 2.0 * np.pi * p.f6
        h = h * (w5 / w6) ** 2 * (1.0 + s / (p.q5 * w5) + (s / w5) ** 2) / (1.0 + s / (p.q6 * w6) + (s / w6) ** 2)
    result: ComplexArray = p.gain * h
    return result


def weighting_gain(f: npt.ArrayLike, name: WeightingName) -> FloatArray:
    """|H(j 2 pi f)| of the continuous weighting, f in Hz (any shape, kept)."""
    result: FloatArray = np.abs(weighting_response(f, name))
    return result


def weighted_acceleration(acceleration: FloatArray, sample_rate: float, name: WeightingName) -> FloatArray:
    """Frequency-weighted acceleration (m/s^2, shape (n,)) of samples (m/s^2, shape (n,)) at
    `sample_rate` Hz."""
    n = acceleration.size
    spectrum = np.fft.rfft(acceleration - acceleration.mean())
    f = np.fft.rfftfreq(n, d=1.0 / sample_rate)
    result: FloatArray = np.fft.irfft(spectrum * weighting_response(f, name), n)
    return result


def weighted_rms(acceleration: FloatArray, sample_rate: float, name: WeightingName) -> float:
    """Frequency-weighted r.m.s. acceleration a_w (m/s^2) of samples (m/s^2, shape (n,)) at
    `sample_rate` Hz."""
    weighted = weighted_acceleration(acceleration, sample_rate, name)
    return float(np.sqrt(np.mean(weighted**2)))
