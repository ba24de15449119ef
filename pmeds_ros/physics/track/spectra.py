"""Track irregularity spectra: one-sided spatial PSDs by name, in one registry (the
profiles sampled from them and the excitation each magnet unit sees are in
`irregularity.py`).

Conventions (every PSD in this module):
- one-sided, in the spatial angular frequency Omega (rad/m): the variance of a profile is
  the integral of S(Omega) dOmega over Omega > 0;
- vertical profile (m, + up) and lateral alignment (m, + left): S in m^2/(rad/m);
- cross-level as an angle theta (rad, + when the left side of the track is higher):
  S in rad^2/(rad/m). A point at lateral position y (m, + left of the centreline) is raised
  by y * theta. Spectra published as the elevation difference of the rails
  dz = z_left - z_right (FRA, cm; TB/T 3352, mm) are converted with theta = dz / (2 b),
  2 b = CROSS_LEVEL_BASE = 1.5 m, so S_theta = S_dz / (2 b)^2. The German cross-level
  spectrum in Zhai's form (with b^-2, b = 0.75 m) is already such an angle.

A new spectrum is one function (here or in a module of its own) and one `register_psd`
call; scenarios then name it.

Sources of the coefficient tables, and what was confirmed against public copies:
- German high-speed low / high interference (vertical, alignment, cross-level): Zhai,
  Vehicle-Track Coupled Dynamics (Springer, 2020), ch. 2. A_v, A_a, Omega_c, Omega_r,
  Omega_s, b = 0.75 m and the cross-level form A_v b^-2 Omega_c^2 Omega^2 / (...) agree with
  independent public implementations; the original DB document was not available.
- US FRA classes 1-6 (Hamid & Yang 1981; Garg & Dukkipati 1984; tabulated in Zhai 2020):
  A_v for all six classes, Omega_c = 0.8245 rad/m, k = 0.25, the vertical formula and the
  1.524-304.8 m (5-1000 ft) band were confirmed in public code; A_a and Omega_s and the
  cross-level factor 4 k A_v are the commonly reproduced values, NOT confirmed here.
- Chinese ballastless high-speed track, TB/T 3352-2014 (300-350 km/h lines): breakpoints,
  A and n of vertical (高低), alignment (轨向) and cross-level (水平) identical in three
  independent public implementations; the standard itself was not available. It states
  the spectrum does not apply below 2 m; above 120 m it is a power-law extrapolation.

Maglev guideways:
- Electrodynamic (EDS) guideway roughness, Wolfson Magnetic Levitation Group, "The
  Electrodynamic System of Levitation and LSM Propulsion", internal report, Department of
  Engineering, University of Warwick, 24 February 1978, Sec. 5 "Track roughness", p. 8: the
  input spectrum "from a rough track" phi(w) = A U / w^2, U the vehicle speed (m/s),
  A = 1.5 x 10^-6 m (as printed). Read from the scanned page of a public copy
  (github.com/guyabel/personal-site-ed, static/pdf/0678_001.pdf). The report does not
  state the unit of w nor whether phi is one-sided; it is read here as one-sided in the
  temporal angular frequency w (rad/s), phi in m^2/(rad/s) (were w in Hz and phi per Hz,
  S would be 2 pi times larger). In space this is S(Omega) = A / Omega^2, the classic
  guideway-roughness form, independent of speed. The report gives no wavelength band, and
  its "better fit" A U / (w0^2 + w^2) has no published w0, so only A / Omega^2 is
  registered, for the vertical profile (the report's heave model; it turns the same model
  through a right angle for lateral motion but does not say the lateral input is the same
  spectrum). It diverges at long wavelengths: only band-limited use makes sense.
- NOT registered: Shi, Fang, Wang & Zhao, "Measurements and analysis of track irregularities
  on high speed maglev lines", J. Zhejiang Univ. Sci. A 15(6), 2014, 385-394 (Shanghai
  Transrapid line; a 7-parameter PSD fitted to the stator-plane and guidance-plane
  irregularity, Sec. 6). Only its abstract and introduction were available; the fitted
  formula and its coefficients could not be read, so no spectrum is registered for it.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Literal

import numpy as np

from pmeds_ros.physics.arrays import FloatArray

Psd = Callable[[FloatArray], FloatArray]
Direction = Literal["vertical", "lateral", "cross_level"]
DIRECTIONS: tuple[Direction, ...] = ("vertical", "lateral", "cross_level")

HALF_GAUGE = 0.75  # m, b: half the distance between the rails' running circles (Zhai)
CROSS_LEVEL_BASE = 2.0 * HALF_GAUGE  # m, 2 b: the base over which an elevation difference is an angle

# Wavelength band (m) over which each family was fitted; informative, not enforced.
VALID_WAVELENGTHS: dict[str, tuple[float, float]] = {
    "fra": (1.524, 304.8),
    "chinese_ballastless": (2.0, 200.0),
}

# German high-speed spectra: Omega_c, Omega_r, Omega_s in rad/m, A in m^2 rad/m.
_GERMAN = {
    "low": {"omega_c": 0.8246, "omega_r": 0.0206, "omega_s": 0.4380, "a_v": 4.032e-7, "a_a": 2.119e-7},
    "high": {"omega_c": 0.8246, "omega_r": 0.0206, "omega_s": 0.4380, "a_v": 1.080e-6, "a_a": 6.125e-7},
}

# US FRA track classes: (A_v, A_a) in cm^2 rad/m, Omega_s in rad/m; Omega_c = 0.8245 rad/m, k = 0.25.
# The classic PSDs are in cm^2/(rad/m); _CM2 converts them to m^2/(rad/m).
_FRA = {
    1: (1.2107, 3.3634, 0.6046),
    2: (1.0181, 1.2107, 0.9308),
    3: (0.6816, 0.4128, 0.8520),
    4: (0.5376, 0.3027, 1.1312),
    5: (0.2095, 0.0762, 0.8209),
    6: (0.0339, 0.0339, 0.4380),
}
_FRA_OMEGA_C = 0.8245  # rad/m
_FRA_K = 0.25
_CM2 = 1e-4  # m^2 per cm^2

# TB/T 3352-2014: S(f) = A / f^n, f in 1/m, S in mm^2/(1/m); segment i covers
# breaks[i-1] <= f < breaks[i]. Cross-level is the rail elevation difference in mm.
_CHINESE: dict[str, tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]] = {
    "vertical": (
        (0.0187, 0.0474, 0.1533),
        (1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4),
        (3.3891, 1.9271, 1.3643, 3.4516),
    ),
    "lateral": ((0.0450, 0.1234), (3.9513e-3, 1.1047e-2, 7.5633e-4), (1.8670, 1.5354, 2.8171)),
    "cross_level": ((0.0258, 0.1163), (3.6148e-3, 4.3685e-2, 4.5867e-3), (1.7278, 1.0461, 2.0939)),
}
_MM2 = 1e-6  # m^2 per mm^2

# Warwick 1978 (EDS guideway), Sec. 5: phi(w) = A U / w^2, A in m, U in m/s, w in rad/s,
# phi in m^2/(rad/s).
_WARWICK_A = 1.5e-6  # m


def _check_direction(direction: str) -> None:
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")


def german(level: str, direction: str) -> Psd:
    """German high-speed PSD, `level` "low" or "high" interference, `direction`:
    "vertical" (A_v) or "lateral" (alignment, A_a), m^2/(rad/m):
        S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2));
    "cross_level", the angle in rad^2/(rad/m) (Zhai's form, b = HALF_GAUGE):
        S(Omega) = A_v b^-2 Omega_c^2 Omega^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)(Omega^2 + Omega_s^2)).
    Omega in rad/m, any shape; the result has the same shape."""
    _check_direction(direction)
    p = _GERMAN[level]
    a = p["a_a"] if direction == "lateral" else p["a_v"]
    wc2, wr2, ws2 = p["omega_c"] ** 2, p["omega_r"] ** 2, p["omega_s"] ** 2

    def psd(omega: FloatArray) -> FloatArray:
        w2 = np.asarray(omega, dtype=float) ** 2
        result: FloatArray = a * wc2 / ((w2 + wr2) * (w2 + wc2))
        if direction == "cross_level":
            result = result * w2 / ((w2 + ws2) * HALF_GAUGE**2)
        return result

    return psd


def fra(track_class: int, direction: str) -> Psd:
    """US FRA PSD of track class 1-6, converted to SI. In the classic units (A in cm^2 rad/m,
    S in cm^2/(rad/m)):
        vertical  S_v = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)),
        lateral   S_a = k A_a Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2))  (alignment),
        cross-level (rail elevation difference) S_c = 4 k A_v Omega_c^2 / ((Omega^2 + Omega_c^2)(Omega^2 + Omega_s^2));
    returned in m^2/(rad/m) (vertical, lateral) and rad^2/(rad/m) (cross-level angle,
    S_c / CROSS_LEVEL_BASE^2). Omega in rad/m, any shape; the result has the same shape."""
    _check_direction(direction)
    a_v, a_a, omega_s = _FRA[track_class]
    wc2, ws2 = _FRA_OMEGA_C**2, omega_s**2

    def psd(omega: FloatArray) -> FloatArray:
        w2 = np.asarray(omega, dtype=float) ** 2
        if direction == "cross_level":
            result: FloatArray = 4.0 * _FRA_K * a_v * wc2 / ((w2 + wc2) * (w2 + ws2)) * _CM2 / CROSS_LEVEL_BASE**2
        else:
            a = a_v if direction == "vertical" else a_a
            result = _FRA_K * a * wc2 / (w2 * (w2 + wc2)) * _CM2
        return result

    return psd


def chinese_ballastless(direction: str) -> Psd:
    """TB/T 3352-2014 ballastless high-speed track PSD, piecewise S(f) = A_i / f^n_i in the
    standard's units (f in 1/m, S in mm^2/(1/m)), returned in the module's convention:
    S_Omega(Omega) = S_f(Omega / 2 pi) / (2 pi), m^2/(rad/m) for "vertical" and "lateral"
    (alignment), rad^2/(rad/m) for "cross_level" (the elevation difference over
    CROSS_LEVEL_BASE). Omega in rad/m, > 0, any shape; the result has the same shape."""
    _check_direction(direction)
    breaks, coefficients, exponents = (np.asarray(v) for v in _CHINESE[direction])
    scale = _MM2 / (2.0 * np.pi) / (CROSS_LEVEL_BASE**2 if direction == "cross_level" else 1.0)

    def psd(omega: FloatArray) -> FloatArray:
        f = np.asarray(omega, dtype=float) / (2.0 * np.pi)
        segment = np.searchsorted(breaks, f, side="right")
        result: FloatArray = scale * coefficients[segment] / f ** exponents[segment]
        return result

    return psd


def warwick_temporal(omega_t: FloatArray, speed: float) -> FloatArray:
    """The Warwick (1978) EDS guideway input spectrum in the report's own form, for a vehicle
    at `speed` U (m/s): phi(w) = A U / w^2, m^2/(rad/s), at the temporal angular frequency
    w (rad/s, > 0). Any shape; the result has the same shape."""
    w = np.asarray(omega_t, dtype=float)
    result: FloatArray = _WARWICK_A * speed / w**2
    return result


def warwick_eds_guideway() -> Psd:
    """Warwick (1978) EDS guideway roughness in the module's convention, m^2/(rad/m):
        S(Omega) = A / Omega^2,  A = 1.5e-6 m.
    Omega in rad/m, > 0, any shape; the result has the same shape."""

    def psd(omega: FloatArray) -> FloatArray:
        w = np.asarray(omega, dtype=float)
        # phi(w) dw = S(Omega) dOmega with w = U Omega (rad/s = m/s * rad/m), so
        # S(Omega) = U phi(U Omega) = U * A U / (U Omega)^2 = A / Omega^2: the speed cancels.
        result: FloatArray = _WARWICK_A / w**2
        return result

    return psd


PSDS: dict[str, Callable[[], Psd]] = {
    **{f"german_{level}_{d}": partial(german, level, d) for level in ("low", "high") for d in DIRECTIONS},
    **{f"fra_class_{c}_{d}": partial(fra, c, d) for c in _FRA for d in DIRECTIONS},
    **{f"chinese_ballastless_{d}": partial(chinese_ballastless, d) for d in DIRECTIONS},
}


def register_psd(name: str, factory: Callable[[], Psd]) -> None:
    """Make a spectrum available to scenarios by `name` (track.vertical, track.lateral or
    track.cross_level): `factory()` returns S(Omega), one-sided, Omega in rad/m, in this
    module's units. The name must end in _vertical, _lateral or _cross_level, the direction
    it may be used for."""
    if not any(name.endswith("_" + d) for d in DIRECTIONS):
        raise ValueError(f"PSD name {name!r} must end in _vertical, _lateral or _cross_level")
    if name in PSDS:
        raise ValueError(f"a PSD named {name!r} is registered already")
    PSDS[name] = factory


def psd(name: str) -> Psd:
    """The registered spectrum `name`."""
    if name not in PSDS:
        raise ValueError(f"unknown PSD {name!r}; registered: {', '.join(sorted(PSDS))}")
    return PSDS[name]()


register_psd("warwick_eds_guideway_vertical", warwick_eds_guideway)
