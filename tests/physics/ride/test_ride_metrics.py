"""Ride metrics: Sperling index against its closed form, and the ISO 2631 / EN 12299
frequency weightings against the standards' tabulated values."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import pytest
from scipy.integrate import quad

from pmeds_ros.physics.ride.metrics import sperling_index, sperling_window, weighted_rms_acceleration
from pmeds_ros.physics.ride.weighting import (
    WeightingFilter,
    WeightingName,
    weighted_acceleration,
    weighted_rms,
    weighting_gain,
    weighting_response,
)

Direction = Literal["vertical", "lateral"]
NAMES: tuple[WeightingName, ...] = ("Wk", "Wd", "Wb")


def sperling_f(f: float, direction: Direction) -> float:
    """Sperling's F(f), written out here from its definition rather than taken from the module."""
    if direction == "vertical":
        return 0.325 * f**2 if f < 5.9 else 400.0 / f**2 if f < 20.0 else 1.0
    return 0.8 * f**2 if f < 5.4 else 650.0 / f**2 if f < 26.0 else 1.0


def sperling_closed_form(amplitude: float, f: float, direction: Direction) -> float:
    """W of a pure sinusoid of peak `amplitude` (m/s^2) at `f` (Hz)."""
    return float(3.57 * (amplitude**3 * sperling_f(f, direction) / f) ** 0.1)


# Every branch of both weightings, both sides of each branch edge, and the band's ends; on
# the 0.2 Hz bins of a 5 s window. test_rig_physics covers 2, 8, 30 Hz vertical and 3, 10 Hz lateral.
@pytest.mark.parametrize(
    "f,direction",
    [
        *((f, "vertical") for f in (0.6, 1.0, 3.0, 5.8, 6.0, 15.0, 19.8, 20.2, 40.0)),
        *((f, "lateral") for f in (0.6, 1.0, 5.2, 5.6, 8.0, 15.0, 25.8, 26.2, 30.0, 40.0)),
    ],
)
@pytest.mark.parametrize("rate", [1000.0, 256.0])
def test_sperling_closed_form_on_bins(f: float, direction: Direction, rate: float) -> None:
    amplitude = 0.7
    t = np.arange(round(15 * rate)) / rate  # three 5 s windows
    a = amplitude * np.sin(2 * np.pi * f * t + 0.9) + 9.81  # a phase and a gravity offset
    assert sperling_index(a, rate, direction) == pytest.approx(sperling_closed_form(amplitude, f, direction), rel=1e-9)


def test_sperling_at_the_nyquist_frequency() -> None:
    """A cosine at the Nyquist frequency (30 Hz at 60 Hz sampling) has amplitude |X|/n, not 2|X|/n."""
    rate, amplitude = 60.0, 0.5
    t = np.arange(300) / rate
    a = amplitude * np.cos(2 * np.pi * 30.0 * t)
    assert sperling_window(a, rate, "vertical") == pytest.approx(sperling_closed_form(amplitude, 30.0, "vertical"))


def test_sperling_outside_the_band_is_zero() -> None:
    rate = 1000.0
    t = np.arange(5000) / rate
    for f in (0.2, 45.0):
        assert sperling_index(np.sin(2 * np.pi * f * t), rate, "vertical") < 1e-2  # (~1e-13 leakage)^0.3


@pytest.mark.parametrize(
    "f,direction",
    [
        *((f, "vertical") for f in (1.1, 3.1, 5.9, 15.1, 30.1)),
        *((f, "lateral") for f in (1.1, 5.3, 8.1, 25.9, 39.9)),
    ],
)
def test_sperling_between_bins(f: float, direction: Direction) -> None:
    """Half a bin off (0.1 Hz in a 5 s window) the tone leaks into its neighbours. Parseval keeps
    sum A_i^2 = A^2, so sum A_i^3 <= A^3 and W stays below the closed form; the worst case,
    two bins of 2A/pi each plus side lobes, gives sum A_i^3 ~ 0.53 A^3, W ~ 0.94 of it (the
    slope of F/f across the leaked bins shifts this by well under 1 %). The
    windows of a 20 s record start at different phases, which does not change this."""
    rate, amplitude = 1000.0, 0.4
    t = np.arange(20000) / rate
    a = amplitude * np.sin(2 * np.pi * f * t + 0.3)
    ratio = sperling_index(a, rate, direction) / sperling_closed_form(amplitude, f, direction)
    assert 0.92 < ratio <= 1.0


def test_sperling_between_bins_matches_the_exact_dft() -> None:
    """The DFT of a sampled sinusoid in closed form (geometric series), summed as Sperling prescribes."""
    rate, amplitude, f, phase, n = 1000.0, 0.4, 2.37, 0.6, 5000
    a = amplitude * np.sin(2 * np.pi * f * np.arange(n) / rate + phase)
    k = np.arange(n // 2 + 1)
    nu = f * n / rate  # tone frequency in bins

    def geometric(x: npt.NDArray[Any]) -> npt.NDArray[Any]:  # sum over m < n of exp(2 pi i x m / n)
        result: npt.NDArray[Any] = (1 - np.exp(2j * np.pi * x)) / (1 - np.exp(2j * np.pi * x / n))
        return result

    # a sin(phi) = (a / 2i)(e^(i phi) - e^(-i phi)); removing the mean changes bin 0 only, outside the band
    spectrum = amplitude / 2j * (np.exp(1j * phase) * geometric(nu - k) - np.exp(-1j * phase) * geometric(-nu - k))
    fk = k * rate / n
    band = (fk >= 0.5) & (fk <= 40.0)
    peak = 2 * np.abs(spectrum[band]) / n
    weights = np.array([sperling_f(x, "vertical") / x for x in fk[band]])
    expected = float(np.sum(3.57**10 * peak**3 * weights) ** 0.1)
    assert sperling_window(a, rate, "vertical") == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("direction", ["vertical", "lateral"])
def test_sperling_of_two_sinusoids(direction: Direction) -> None:
    rate = 1000.0
    t = np.arange(10000) / rate
    (f1, a1), (f2, a2) = (1.4, 0.3), (12.6, 0.8)
    a = a1 * np.sin(2 * np.pi * f1 * t) + a2 * np.cos(2 * np.pi * f2 * t)
    w1, w2 = sperling_closed_form(a1, f1, direction), sperling_closed_form(a2, f2, direction)
    assert sperling_index(a, rate, direction) == pytest.approx((w1**10 + w2**10) ** 0.1, rel=1e-9)


def test_sperling_scales_as_amplitude_to_the_power_0_3() -> None:
    rng = np.random.default_rng(3)
    a = rng.standard_normal(12000)
    w = sperling_index(a, 400.0, "lateral")
    assert sperling_index(3.0 * a, 400.0, "lateral") == pytest.approx(3.0**0.3 * w, rel=1e-12)


# ISO 2631-1:1997 Table 3 (principal weightings, factor = table value / 1000), at the nominal
# one-third-octave frequencies 0.5-80 Hz, as transcribed in two public GitHub sources found with
# the code search (one covering 1-80 Hz, the other 0.5-80 Hz and itself flagged "not
# authoritative"); not checked against a printed copy. They agree on Wk, and on Wd up to 8 Hz;
# above, the second is 1 lower in the last digit at 12.5, 20, 25 Hz and up to 25 % lower above
# 31.5 Hz, and the first (used here) fits the Annex A formulas. The table is those formulas
# evaluated at the nominal frequencies (not the exact 10^(n/10)) and rounded to 3 digits.
NOMINAL = (0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80)
TABLE_3 = {
    "Wk": (0.418, 0.459, 0.477, 0.482, 0.484, 0.494, 0.531, 0.631, 0.804, 0.967, 1.039, 1.054,
           1.036, 0.988, 0.902, 0.768, 0.636, 0.513, 0.405, 0.314, 0.246, 0.186, 0.132),
    "Wd": (0.853, 0.944, 0.992, 1.011, 1.008, 0.968, 0.890, 0.776, 0.642, 0.512, 0.409, 0.323,
           0.253, None, 0.161, 0.125, 0.100, 0.0800, 0.0632, 0.0494, 0.0388, 0.0295, 0.0211),
}  # fmt: skip
# Wd at 10 Hz is left out: 0.212 is 5 % above the Annex A formula (0.2017) and off the 1/f trend
# of its neighbours (0.253 * 8/10 = 0.202), so it is taken as a misprint; 0.201 fits.


@pytest.mark.parametrize("name", ["Wk", "Wd"])
def test_weighting_gains_match_iso_2631_1_table_3(name: WeightingName) -> None:
    for f, factor in zip(NOMINAL, TABLE_3[name], strict=True):
        if factor is not None:
            # 1 %: rounding to 3 digits is at most 0.4 % of these factors
            assert float(weighting_gain(f, name)) == pytest.approx(factor, rel=0.01), f


# Values at the ISO 8041 reference frequency 100 rad/s (15.915 Hz) quoted by ZETLAB for its
# ISO 8041 filters (zetlab.com, "Frequency weighting functions"): Wb 0.8126 (ISO 2631-4), Wd 0.1261.
# With the Wb parameters sometimes quoted (Q4 0.63, Q5 = Q6 = 0.8) Wb would be 0.923 there.
@pytest.mark.parametrize("name,value", [("Wb", 0.8126), ("Wd", 0.1261)])
def test_weighting_at_the_iso_8041_reference_frequency(name: WeightingName, value: float) -> None:
    assert float(weighting_gain(100.0 / (2 * np.pi), name)) == pytest.approx(value, abs=6e-5)


def test_wb_asymptotes() -> None:
    """Far below f1, K (f5/f6)^2 (f/f1)^2; far above f2, K f4^2 f2^2 / (f3 f^3)."""
    assert float(weighting_gain(0.01, "Wb")) == pytest.approx(1.024 * (2.5 / 4.0) ** 2 * (0.01 / 0.4) ** 2, rel=0.01)
    assert float(weighting_gain(1e4, "Wb")) == pytest.approx(1.024 * 16.0 * 100.0**2 / 1e4**3, rel=0.01)


def test_gain_keeps_shape_and_blocks_dc() -> None:
    f = np.array([[0.0, 1.0, 2.0], [4.0, 8.0, 16.0]])
    for name in NAMES:
        gain = weighting_gain(f, name)
        assert gain.shape == f.shape
        assert gain[0, 0] == 0.0
    with pytest.raises(ValueError, match="unknown frequency weighting"):
        weighting_gain(1.0, "Wz")  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["Wk", "Wd", "Wb"])
@pytest.mark.parametrize("f", [0.5, 0.83, 1.37, 2.9, 6.1, 12.7, 23.3, 47.9, 63.0, 80.0])
def test_weighted_rms_of_a_sinusoid(name: WeightingName, f: float) -> None:
    """Off-bin tones too (bins of 0.05 Hz): leakage puts their power in bins whose gain
    differs little from |H(f)|."""
    rate, amplitude = 1000.0, 1.3
    t = np.arange(20000) / rate
    a = amplitude * np.sin(2 * np.pi * f * t + 0.4) + 9.81
    expected = float(weighting_gain(f, name)) * amplitude / np.sqrt(2)
    assert weighted_rms(a, rate, name) == pytest.approx(expected, rel=0.01)


def test_weighted_acceleration_of_a_sinusoid_is_the_filtered_sinusoid() -> None:
    """Steady state of the continuous filter: gain and phase of H at f (on a bin)."""
    rate, f = 500.0, 4.0
    t = np.arange(5000) / rate
    h = complex(weighting_response(f, "Wk"))
    expected = abs(h) * np.sin(2 * np.pi * f * t + np.angle(h))
    np.testing.assert_allclose(weighted_acceleration(np.sin(2 * np.pi * f * t), rate, "Wk"), expected, atol=1e-9)


@pytest.mark.parametrize("name", ["Wk", "Wd", "Wb"])
def test_weighted_rms_of_white_noise(name: WeightingName) -> None:
    """Parseval: a_w^2 = sigma^2 / (fs/2) * integral of |H|^2 over (0, fs/2). The relative
    scatter of a_w is 1 / (2 sqrt(B T)), B = (int |H|^2)^2 / int |H|^4 the noise bandwidth:
    over T = 600 s at most 0.8 % (Wd, B = 6 Hz), so 3 % is over 3.5 sigma."""
    rate, sigma = 1000.0, 0.5
    a = sigma * np.random.default_rng(11).standard_normal(600_000)
    power, _ = quad(lambda f: float(weighting_gain(f, name)) ** 2, 0.0, rate / 2, limit=200, points=(0.4, 2, 16, 100))
    assert weighted_rms(a, rate, name) == pytest.approx(sigma * np.sqrt(power / (rate / 2)), rel=0.03)


def test_weighted_rms_acceleration_defaults_to_en_12299() -> None:
    rate = 1000.0
    t = np.arange(10000) / rate
    a = np.sin(2 * np.pi * 16.0 * t)
    assert weighted_rms_acceleration(a, rate, "vertical") == pytest.approx(weighted_rms(a, rate, "Wb"))
    assert weighted_rms_acceleration(a, rate, "lateral") == pytest.approx(weighted_rms(a, rate, "Wd"))
    assert weighted_rms_acceleration(a, rate, weighting="Wk") == pytest.approx(weighted_rms(a, rate, "Wk"))


@pytest.mark.parametrize("name", ["Wb", "Wd", "Wk"])
@pytest.mark.parametrize("f,tolerance", [(0.5, 3e-3), (2.0, 1e-3), (8.0, 1e-3), (16.0, 1.5e-3), (40.0, 7e-3)])
def test_streaming_filter_has_the_weighting_gain(name: WeightingName, f: float, tolerance: float) -> None:
    """The first-order-hold filter against |H|: the linear interpolation between samples
    attenuates by about sinc^2(f / fs) (0.5 % at 40 Hz, 2.1 % at 80 Hz at 1 kHz)."""
    rate = 1000.0
    t = np.arange(round(40.0 * rate)) / rate
    y = WeightingFilter(name, rate, 1)(np.sin(2 * np.pi * f * t)[:, None])[:, 0]
    gain = np.sqrt(2.0 * np.mean(y[round(20.0 * rate) :] ** 2))  # after the 0.4 Hz high-pass settled
    assert gain == pytest.approx(float(weighting_gain(f, name)), rel=tolerance)


def test_streaming_filter_is_the_same_in_pieces() -> None:
    x = np.random.default_rng(3).standard_normal((20_000, 2))
    whole = WeightingFilter("Wb", 1000.0, 2)(x)
    pieces = WeightingFilter("Wb", 1000.0, 2)
    np.testing.assert_array_equal(np.concatenate([pieces(c) for c in np.array_split(x, 13)]), whole)
