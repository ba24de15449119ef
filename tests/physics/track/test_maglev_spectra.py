"""Maglev guideway spectra: the Warwick (1978) EDS guideway roughness against the report's own
formula, the conversion from its temporal form to the module's spatial one, and its r.m.s.
over the default wavelength band next to the German low-interference railway spectrum."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError
from scipy.integrate import quad

from pmeds_ros.physics.track.irregularity import TrackSpec
from pmeds_ros.physics.track.spectra import PSDS, psd, warwick_temporal

NAME = "warwick_eds_guideway_vertical"
TWO_PI = 2.0 * math.pi

# Wolfson Magnetic Levitation Group, University of Warwick (1978), Sec. 5, typed again from
# the report: phi(w) = A U / w^2, A = 1.5e-6 m, U in m/s, w in rad/s, phi in m^2/(rad/s).
A = 1.5e-6

# The rig's default band (TrackSpec.wavelength_min / wavelength_max), m.
LAMBDA_MIN, LAMBDA_MAX = 1.0, 120.0
OMEGA_LO, OMEGA_HI = TWO_PI / LAMBDA_MAX, TWO_PI / LAMBDA_MIN  # rad/m


def report_phi(w: float, speed: float) -> float:
    """The report's formula, written again here: m^2/(rad/s) at w rad/s, speed m/s."""
    return A * speed / w**2


def spatial(name: str, omega: float) -> float:
    return float(psd(name)(np.array(omega)))


def band_variance(name: str, lo: float = OMEGA_LO, hi: float = OMEGA_HI) -> float:
    """Integral of S(Omega) dOmega over [lo, hi] rad/m, m^2."""
    return float(quad(lambda w: spatial(name, w), lo, hi, limit=200, epsabs=0.0, epsrel=1e-12)[0])


# ---- the formula in the report's own units ------------------------------------------------


@pytest.mark.parametrize(
    ("speed", "w", "expected"),
    [
        # 1.5e-6 * 100 / 10^2
        (100.0, 10.0, 1.5e-6),
        # 1.5e-6 * 50 / (2 pi)^2 = 7.5e-5 / 39.4784176
        (50.0, TWO_PI, 1.8997722e-6),
        # 1.5e-6 * 120 / 0.5^2 = 1.8e-4 / 0.25
        (120.0, 0.5, 7.2e-4),
    ],
)
def test_report_formula_hand_values(speed: float, w: float, expected: float) -> None:
    assert report_phi(w, speed) == pytest.approx(expected, rel=1e-7)
    assert float(warwick_temporal(np.array(w), speed)) == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize(
    ("wavelength", "expected"),
    [
        # Omega = 1 rad/m: A / 1
        (TWO_PI, 1.5e-6),
        # 10 m: Omega = 0.62831853 rad/m, A / 0.39478418
        (10.0, 3.7995444e-6),
        # 100 m: Omega = 0.062831853 rad/m, A / 0.0039478418
        (100.0, 3.7995444e-4),
    ],
)
def test_spatial_hand_values(wavelength: float, expected: float) -> None:
    assert spatial(NAME, TWO_PI / wavelength) == pytest.approx(expected, rel=1e-7)


def test_shape_is_kept() -> None:
    omega = np.linspace(0.1, 6.0, 12).reshape(3, 4)
    assert psd(NAME)(omega).shape == (3, 4)
    assert warwick_temporal(omega, 80.0).shape == (3, 4)


# ---- the conversion: one variance whichever unit it is integrated in ----------------------


@pytest.mark.parametrize("speed", [5.0, 40.0, 120.0])
@pytest.mark.parametrize(("lam_min", "lam_max"), [(1.0, 120.0), (2.0, 50.0), (0.5, 3.0)])
def test_variance_is_the_same_in_every_unit(speed: float, lam_min: float, lam_max: float) -> None:
    lo, hi = TWO_PI / lam_max, TWO_PI / lam_min
    in_rad_per_m = band_variance(NAME, lo, hi)
    # the report's temporal form over the same band, w = U Omega (rad/s)
    in_rad_per_s = quad(lambda w: report_phi(w, speed), speed * lo, speed * hi, epsabs=0.0, epsrel=1e-12)[0]
    # cycles per metre: S_n(n) = 2 pi S(2 pi n), n = 1/lambda
    in_cycles_per_m = quad(
        lambda n: TWO_PI * spatial(NAME, TWO_PI * n), 1 / lam_max, 1 / lam_min, epsabs=0.0, epsrel=1e-12
    )[0]
    closed_form = A * (1.0 / lo - 1.0 / hi)  # integral of A / Omega^2
    for value in (in_rad_per_s, in_cycles_per_m, closed_form):
        assert value == pytest.approx(in_rad_per_m, rel=1e-9)


@pytest.mark.parametrize("speed", [1.0, 30.0, 250.0])
def test_spatial_is_the_speed_scaled_temporal_spectrum(speed: float) -> None:
    omega = np.array([0.05, 0.3, 1.0, 6.0])
    np.testing.assert_allclose(psd(NAME)(omega), speed * warwick_temporal(speed * omega, speed), rtol=1e-12)


# ---- r.m.s. over the default band ---------------------------------------------------------


def test_rms_over_the_default_band() -> None:
    maglev = math.sqrt(band_variance(NAME))
    german_low = math.sqrt(band_variance("german_low_vertical"))
    # A (lambda_max - lambda_min) / (2 pi) = 1.5e-6 * 119 / 6.2831853 = 2.84091e-5 m^2
    assert maglev == pytest.approx(5.33002e-3, rel=1e-5)
    assert german_low == pytest.approx(2.56967e-3, rel=1e-5)
    print(f"\nr.m.s. over [{LAMBDA_MIN:g}, {LAMBDA_MAX:g}] m wavelengths:")
    print(f"  {NAME}: {maglev * 1e3:.3f} mm")
    print(f"  german_low_vertical: {german_low * 1e3:.3f} mm")


# ---- registry and configuration -----------------------------------------------------------


def test_registered_for_the_vertical_profile_only() -> None:
    assert NAME in PSDS
    adapter = TypeAdapter(TrackSpec)
    assert adapter.validate_python({"vertical": NAME}).vertical == NAME
    with pytest.raises(ValidationError, match="not a lateral PSD"):
        adapter.validate_python({"lateral": NAME})
