"""Track irregularity library: the PSD families against their published formulas, the
generated profiles against the PSDs, cross-level geometry, delays, seeding and measured
profiles from CSV."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError
from scipy.signal import welch

from pmeds_ros.physics.track.irregularity import TrackSpec, load_profile_csv, random_profile, unit_excitation
from pmeds_ros.physics.track.spectra import PSDS

TWO_PI = 2.0 * np.pi
BASE = 1.5  # m, 2 b: rail elevation difference -> cross-level angle (module convention)

# ---- the published tables, typed again from the sources -------------------------------

# German high-speed (Zhai 2020), SI: A in m^2 rad/m, Omega in rad/m, b = 0.75 m.
GERMAN = {"low": (4.032e-7, 2.119e-7), "high": (1.080e-6, 6.125e-7)}  # (A_v, A_a)
G_WC, G_WR, G_WS, G_B = 0.8246, 0.0206, 0.4380, 0.75

# FRA classes: (A_v, A_a) cm^2 rad/m, Omega_s rad/m; Omega_c = 0.8245 rad/m; k = 0.25.
FRA = {
    1: (1.2107, 3.3634, 0.6046),
    2: (1.0181, 1.2107, 0.9308),
    3: (0.6816, 0.4128, 0.8520),
    4: (0.5376, 0.3027, 1.1312),
    5: (0.2095, 0.0762, 0.8209),
    6: (0.0339, 0.0339, 0.4380),
}
FRA_WC, FRA_K = 0.8245, 0.25

# TB/T 3352-2014: S(f) = A / f^n, f in 1/m, S in mm^2/(1/m): (upper break, A, n) per segment.
CHINESE = {
    "vertical": [
        (0.0187, 1.0544e-5, 3.3891),
        (0.0474, 3.5588e-3, 1.9271),
        (0.1533, 1.9784e-2, 1.3643),
        (9.9, 3.9488e-4, 3.4516),
    ],
    "lateral": [(0.0450, 3.9513e-3, 1.8670), (0.1234, 1.1047e-2, 1.5354), (9.9, 7.5633e-4, 2.8171)],
    "cross_level": [(0.0258, 3.6148e-3, 1.7278), (0.1163, 4.3685e-2, 1.0461), (9.9, 4.5867e-3, 2.0939)],
}


def german_reference(level: str, direction: str, w: np.ndarray) -> np.ndarray:
    """m^2/(rad/m), or rad^2/(rad/m) for the cross-level angle."""
    a_v, a_a = GERMAN[level]
    if direction == "cross_level":
        return a_v * G_WC**2 * w**2 / ((w**2 + G_WR**2) * (w**2 + G_WC**2) * (w**2 + G_WS**2)) / G_B**2
    a = a_v if direction == "vertical" else a_a
    return a * G_WC**2 / ((w**2 + G_WR**2) * (w**2 + G_WC**2))


def fra_reference_cm2(track_class: int, direction: str, w: np.ndarray) -> np.ndarray:
    """cm^2/(rad/m); cross-level is the rail elevation difference."""
    a_v, a_a, ws = FRA[track_class]
    if direction == "cross_level":
        return 4 * FRA_K * a_v * FRA_WC**2 / ((w**2 + FRA_WC**2) * (w**2 + ws**2))
    a = a_v if direction == "vertical" else a_a
    return FRA_K * a * FRA_WC**2 / (w**2 * (w**2 + FRA_WC**2))


def chinese_reference_mm2(direction: str, f: float) -> float:
    """mm^2/(1/m) at spatial frequency f (1/m); cross-level is the rail elevation difference."""
    for upper, a, n in CHINESE[direction]:
        if f < upper:
            return float(a / f**n)
    raise AssertionError(f)


# ---- registry and configuration ------------------------------------------------------


def test_registry_holds_every_family() -> None:
    for old in ("german_low_vertical", "german_high_vertical", "german_low_lateral", "german_high_lateral"):
        assert old in PSDS
    assert len(PSDS) == 2 * 3 + 6 * 3 + 3 + 1  # German, FRA, Chinese, and the Warwick EDS guideway


def test_config_validation_lists_the_names() -> None:
    adapter = TypeAdapter(TrackSpec)
    spec = adapter.validate_python(
        {"vertical": "fra_class_4_vertical", "cross_level": "chinese_ballastless_cross_level"}
    )
    assert spec.cross_level == "chinese_ballastless_cross_level"
    with pytest.raises(ValidationError) as err:
        adapter.validate_python({"cross_level": "fra_class_7_cross_level"})
    assert "fra_class_6_cross_level" in str(err.value) and "german_high_cross_level" in str(err.value)


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"profile_csv": "p.csv"}, "profile_csv"),  # vertical defaults to a PSD
        ({"profile_csv": "p.csv", "vertical": "none", "cross_level": "german_low_cross_level"}, "cross_level"),
        ({"wavelength_min": 120.0, "wavelength_max": 120.0}, "wavelength_max"),
        ({"wavelength_min": 0.15, "sample_spacing": 0.05}, "quarter"),
        ({"vertical": "german_low_cross_level"}, "not a vertical PSD"),
        ({"cross_level": "fra_class_4_vertical"}, "not a cross_level PSD"),
        ({"lateral": "chinese_ballastless_vertical"}, "not a lateral PSD"),
    ],
)
def test_track_spec_rejects(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TrackSpec(**kwargs)


def test_track_spec_accepts_a_measured_profile() -> None:
    spec = TrackSpec(vertical="none", profile_csv="profiles/line.csv")
    assert spec.profile_csv == "profiles/line.csv"


# ---- the PSD formulas, independently -----------------------------------------------


@pytest.mark.parametrize("level", ["low", "high"])
@pytest.mark.parametrize("direction", ["vertical", "lateral", "cross_level"])
def test_german_formulas(level: str, direction: str) -> None:
    w = np.array([0.01, 0.05, 0.3, 1.0, 3.0, 6.0])
    np.testing.assert_allclose(
        PSDS[f"german_{level}_{direction}"]()(w), german_reference(level, direction, w), rtol=1e-12
    )


def test_german_hand_value() -> None:
    # 4.032e-7 * 0.8246^2 / ((1 + 0.0206^2)(1 + 0.8246^2)) at Omega = 1 rad/m
    assert float(PSDS["german_low_vertical"]()(np.array(1.0))) == pytest.approx(1.6313e-7, rel=1e-4)


@pytest.mark.parametrize("track_class", range(1, 7))
@pytest.mark.parametrize("direction", ["vertical", "lateral", "cross_level"])
def test_fra_formulas(track_class: int, direction: str) -> None:
    w = np.array([0.021, 0.1, 0.5, 1.0, 2.0, 4.0])
    expected = fra_reference_cm2(track_class, direction, w) * 1e-4  # cm^2 -> m^2
    if direction == "cross_level":
        expected /= BASE**2  # elevation difference -> angle
    np.testing.assert_allclose(PSDS[f"fra_class_{track_class}_{direction}"]()(w), expected, rtol=1e-12)


def test_fra_hand_value() -> None:
    # class 4 vertical at Omega = 0.5: 0.25 * 0.5376 * 0.8245^2 / (0.25 (0.25 + 0.8245^2)) = 0.39305 cm^2/(rad/m)
    assert float(PSDS["fra_class_4_vertical"]()(np.array(0.5))) == pytest.approx(0.39305e-4, rel=1e-4)


@pytest.mark.parametrize("direction", ["vertical", "lateral", "cross_level"])
def test_chinese_formulas(direction: str) -> None:
    psd = PSDS[f"chinese_ballastless_{direction}"]()
    for f in (0.006, 0.012, 0.03, 0.04, 0.07, 0.1, 0.2, 0.45):
        expected = chinese_reference_mm2(direction, f) / TWO_PI * 1e-6  # mm^2/(1/m) -> m^2/(rad/m)
        if direction == "cross_level":
            expected /= BASE**2
        assert float(psd(np.array(TWO_PI * f))) == pytest.approx(expected, rel=1e-12), f


def test_chinese_hand_value() -> None:
    # vertical at f = 0.1 1/m: 1.9784e-2 / 0.1^1.3643 = 0.45773 mm^2/(1/m)
    value = float(PSDS["chinese_ballastless_vertical"]()(np.array(TWO_PI * 0.1)))
    assert value * TWO_PI * 1e6 == pytest.approx(0.45773, rel=1e-4)


@pytest.mark.parametrize("direction", ["vertical", "lateral", "cross_level"])
def test_chinese_segments_meet_at_the_breakpoints(direction: str) -> None:
    psd = PSDS[f"chinese_ballastless_{direction}"]()
    for upper, _, _ in CHINESE[direction][:-1]:
        below, above = psd(np.array(TWO_PI * upper * (1 - 1e-9))), psd(np.array(TWO_PI * upper * (1 + 1e-9)))
        assert float(above / below) == pytest.approx(1.0, abs=0.01), upper  # a typo in A or n would jump


# ---- generated profiles against the PSDs --------------------------------------------

GERMAN_BANDS = ((1.0, 120.0), [(64, 32), (16, 8), (4, 2), (2, 1.2)])
FRA_BANDS = ((1.524, 304.8), [(128, 64), (32, 16), (8, 4), (3, 2)])
CHINESE_BANDS = ((2.0, 200.0), [(128, 64), (32, 16), (8, 4), (4, 2.5)])
FAMILIES = [
    *[(f"german_{lv}_{d}", GERMAN_BANDS) for lv in ("low", "high") for d in ("vertical", "lateral", "cross_level")],
    *[(f"fra_class_{c}_{d}", FRA_BANDS) for c in (4, 6) for d in ("vertical", "lateral", "cross_level")],
    *[(f"chinese_ballastless_{d}", CHINESE_BANDS) for d in ("vertical", "lateral", "cross_level")],
]


def band_ratios(
    z: np.ndarray, spacing: float, psd: Any, bands: Sequence[tuple[float, float]], nperseg: int = 2**14
) -> list[float]:
    """Welch PSD of `z` (one-sided, per rad/m) over the target, averaged in each band (m)."""
    f, p = welch(z, fs=1.0 / spacing, nperseg=nperseg)  # per (cycle/m)
    omega, measured = TWO_PI * f, p / TWO_PI
    ratios = []
    for long, short in bands:
        inside = (omega >= TWO_PI / long) & (omega < TWO_PI / short)
        assert inside.sum() >= 8
        ratios.append(float(np.mean(measured[inside]) / np.mean(psd(omega[inside]))))
    return ratios


@pytest.mark.parametrize("name,bands", FAMILIES)
def test_profile_psd_matches_target(
    name: str, bands: tuple[tuple[float, float], Sequence[tuple[float, float]]]
) -> None:
    band, octaves = bands
    psd = PSDS[name]()
    spacing = 0.1
    z = random_profile(psd, 80_000.0, spacing, band, 11)
    for (long, short), ratio in zip(octaves, band_ratios(z, spacing, psd, octaves), strict=True):
        assert ratio == pytest.approx(1.0, abs=0.05), (name, long, short)


def test_unit_excitation_psd_end_to_end() -> None:
    """Through unit_excitation: the centre unit's vertical and lateral, and the cross-level
    angle from the left-right difference, have the Chinese spectra."""
    spec = TrackSpec(
        vertical="chinese_ballastless_vertical",
        lateral="chinese_ballastless_lateral",
        cross_level="chinese_ballastless_cross_level",
        wavelength_min=2.0,
        wavelength_max=200.0,
        ramp_length=0.0,
    )
    speed, dt, n = 100.0, 0.001, 800_000  # 80 km sampled every 0.1 m
    e = unit_excitation(spec, speed, dt, n, np.zeros(3), seed=4, lateral_positions=np.array([0.0, 0.75, -0.75]))
    theta = (e.vertical[:, 1] - e.vertical[:, 2]) / 1.5
    octaves = CHINESE_BANDS[1]
    for direction, z in (("vertical", e.vertical[:, 0]), ("lateral", e.lateral[:, 0]), ("cross_level", theta)):
        ratios = band_ratios(z, speed * dt, PSDS[f"chinese_ballastless_{direction}"](), octaves)
        # the longest octave holds few Welch bins: over 8 seeds its ratio scattered by 3.3 %
        # (unbiased, mean 0.994), so it gets 3 sigma; the others scatter by <= 1.7 %
        assert ratios == pytest.approx([1.0] * len(octaves), abs=0.05) or (
            abs(ratios[0] - 1.0) < 0.10 and ratios[1:] == pytest.approx([1.0] * (len(octaves) - 1), abs=0.05)
        ), (direction, ratios)


# ---- seeding, independence, delay, cross-level geometry ----------------------------

ALL_THREE = TrackSpec(
    vertical="german_low_vertical", lateral="german_low_lateral", cross_level="german_low_cross_level", ramp_length=0.0
)


def test_seeded_reproducible() -> None:
    positions, y = np.array([0.0, -3.0, -9.0]), np.array([0.7, -0.7, 0.0])
    a = unit_excitation(ALL_THREE, 60.0, 0.001, 2000, positions, 3, lateral_positions=y)
    b = unit_excitation(ALL_THREE, 60.0, 0.001, 2000, positions, 3, lateral_positions=y)
    c = unit_excitation(ALL_THREE, 60.0, 0.001, 2000, positions, 4, lateral_positions=y)
    for field in ("vertical", "vertical_velocity", "lateral", "lateral_velocity"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        assert getattr(a, field).shape == (2001, 3)
        assert not np.allclose(getattr(a, field), getattr(c, field))


def test_directions_have_independent_phases() -> None:
    speed, dt, n = 100.0, 0.01, 40_000  # 40 km, 1 m per step
    y = np.array([0.0, 0.75, -0.75])
    alone = unit_excitation(TrackSpec(ramp_length=0.0), speed, dt, n, np.zeros(3), 8, lateral_positions=y)
    e = unit_excitation(ALL_THREE, speed, dt, n, np.zeros(3), 8, lateral_positions=y)
    np.testing.assert_array_equal(e.vertical[:, 0], alone.vertical[:, 0])  # switching others on changes nothing
    theta = (e.vertical[:, 1] - e.vertical[:, 2]) / 1.5
    vertical, lateral = e.vertical[:, 0], e.lateral[:, 0]
    assert np.std(lateral) > 0 and np.std(theta) > 0
    # same spectral shape for vertical and lateral: shared phases would make them proportional
    assert abs(np.corrcoef(vertical, lateral)[0, 1]) < 0.15
    assert abs(np.corrcoef(vertical, theta)[0, 1]) < 0.15
    assert abs(np.corrcoef(lateral, theta)[0, 1]) < 0.15


def test_each_unit_is_delayed_by_its_distance() -> None:
    positions = np.array([0.0, -2.5, -7.3])
    y = np.full(3, 0.6)  # same lateral position, so the cross-level part is delayed too
    e = unit_excitation(ALL_THREE, 50.0, 0.001, 1000, positions, 2, lateral_positions=y)
    for unit, lag in ((1, 50), (2, 146)):  # 2.5 m and 7.3 m at 50 m/s = 50 and 146 steps of 1 ms
        for field in ("vertical", "vertical_velocity", "lateral", "lateral_velocity"):
            a = getattr(e, field)
            np.testing.assert_allclose(a[lag:, unit], a[:-lag, 0], atol=1e-9 * np.abs(a).max(), err_msg=field)


def test_cross_level_raises_left_and_lowers_right() -> None:
    y = np.array([0.75, -0.75, 0.0, 0.3])
    e = unit_excitation(ALL_THREE, 80.0, 0.001, 3000, np.zeros(4), 6, lateral_positions=y)
    vertical_only = unit_excitation(TrackSpec(ramp_length=0.0), 80.0, 0.001, 3000, np.zeros(4), 6)
    np.testing.assert_array_equal(e.vertical[:, 2], vertical_only.vertical[:, 2])  # centreline: no cross-level
    theta = (e.vertical[:, 0] - e.vertical[:, 1]) / 1.5
    assert np.abs(theta).max() > 1e-5
    np.testing.assert_allclose(e.vertical[:, 0] - e.vertical[:, 2], 0.75 * theta, atol=1e-15)
    np.testing.assert_allclose(e.vertical[:, 3] - e.vertical[:, 2], 0.3 * theta, atol=1e-15)
    np.testing.assert_allclose(e.vertical[:, 1] - e.vertical[:, 2], -0.75 * theta, atol=1e-15)
    np.testing.assert_array_equal(e.lateral[:, 0], e.lateral[:, 1])  # cross-level leaves the alignment alone


def test_positive_cross_level_lifts_the_left_unit(tmp_path: Path) -> None:
    x = np.arange(0.0, 200.0, 0.5)
    write_csv(tmp_path / "tilt.csv", x, 0 * x, 0 * x, np.full_like(x, 0.002))
    spec = TrackSpec(vertical="none", ramp_length=0.0, profile_csv="tilt.csv")
    e = unit_excitation(
        spec, 40.0, 0.001, 2000, np.zeros(2), 0, lateral_positions=np.array([0.6, -0.6]), base_dir=tmp_path
    )
    np.testing.assert_allclose(e.vertical[:, 0], +0.6 * 0.002, rtol=1e-12)  # left up
    np.testing.assert_allclose(e.vertical[:, 1], -0.6 * 0.002, rtol=1e-12)  # right down


def test_lateral_positions_must_match_units() -> None:
    with pytest.raises(ValueError, match="lateral_positions"):
        unit_excitation(ALL_THREE, 50.0, 0.001, 10, np.zeros(3), 0, lateral_positions=np.zeros(2))


def test_a_full_car_gets_one_column_per_unit() -> None:
    positions, y = -np.linspace(0.0, 25.0, 48), np.tile([0.9, -0.9], 24)
    spec = TrackSpec(
        vertical="fra_class_6_vertical", lateral="fra_class_6_lateral", cross_level="fra_class_6_cross_level"
    )
    e = unit_excitation(spec, 80.0, 0.001, 10_000, positions, 1, lateral_positions=y)
    assert e.vertical.shape == e.lateral_velocity.shape == (10_001, 48)
    assert np.all(np.isfinite(e.vertical)) and np.ptp(e.vertical[-1]) > 0


# ---- measured profiles ---------------------------------------------------------------


def write_csv(path: Path, x: np.ndarray, v: np.ndarray, lat: np.ndarray, cl: np.ndarray | None = None) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = [x, v, lat] + ([] if cl is None else [cl])
    header = "position,vertical,lateral" + ("" if cl is None else ",cross_level")
    np.savetxt(path, np.column_stack(columns), delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def test_csv_round_trip_gives_the_sinusoids(tmp_path: Path) -> None:
    x = np.arange(0.0, 1200.0, 0.1)
    a, b, c = 0.004, 0.003, 0.0015  # m, m, rad

    def vertical(s: np.ndarray) -> np.ndarray:
        return a * np.sin(TWO_PI * s / 12.5)

    def lateral(s: np.ndarray) -> np.ndarray:
        return b * np.cos(TWO_PI * s / 17.0)

    def theta(s: np.ndarray) -> np.ndarray:
        return c * np.sin(TWO_PI * s / 23.0)

    write_csv(tmp_path / "profiles" / "sine.csv", x, vertical(x), lateral(x), theta(x))
    speed, dt, n = 60.0, 0.002, 8000  # 960 m
    positions, y = np.array([0.0, -3.2]), np.array([0.8, -0.8])
    spec = TrackSpec(vertical="none", ramp_length=0.0, profile_csv="profiles/sine.csv")
    e = unit_excitation(spec, speed, dt, n, positions, 0, lateral_positions=y, base_dir=tmp_path)
    t = np.arange(n + 1) * dt
    for unit, behind in ((0, 0.0), (1, 3.2)):
        s = speed * t - behind
        on = s >= 0.0
        expected_v = np.where(on, vertical(s) + y[unit] * theta(s), 0.0)
        expected_rate = np.where(
            on,
            speed * TWO_PI * (a / 12.5 * np.cos(TWO_PI * s / 12.5) + y[unit] * c / 23.0 * np.cos(TWO_PI * s / 23.0)),
            0.0,
        )
        np.testing.assert_allclose(e.vertical[:, unit], expected_v, atol=1e-9)
        np.testing.assert_allclose(e.lateral[:, unit], np.where(on, lateral(s), 0.0), atol=1e-9)
        np.testing.assert_allclose(e.vertical_velocity[:, unit], expected_rate, atol=1e-5)
        lateral_rate = np.where(on, -speed * TWO_PI * b / 17.0 * np.sin(TWO_PI * s / 17.0), 0.0)
        np.testing.assert_allclose(e.lateral_velocity[:, unit], lateral_rate, atol=1e-5)
    s = speed * t
    # with a ramp the measured profile fades in: raised cosine over 20 m
    ramped = unit_excitation(
        TrackSpec(vertical="none", profile_csv="profiles/sine.csv"), speed, dt, n, positions, 0, base_dir=tmp_path
    )
    r = np.where(s < 20.0, 0.5 - 0.5 * np.cos(np.pi * np.clip(s, 0, 20) / 20.0), 1.0)
    np.testing.assert_allclose(ramped.vertical[:, 0], r * vertical(s), atol=1e-9)


def test_left_right_difference_is_y_difference_times_angle(tmp_path: Path) -> None:
    x = np.arange(0.0, 400.0, 0.05)
    angle = 0.001 * np.sin(TWO_PI * x / 31.0) + 0.0004 * np.cos(TWO_PI * x / 7.0)
    write_csv(tmp_path / "p.csv", x, 0.002 * np.sin(TWO_PI * x / 9.0), 0 * x, angle)
    y = np.array([0.9, -0.4, 0.25])
    spec = TrackSpec(vertical="none", ramp_length=0.0, profile_csv=str(tmp_path / "p.csv"))  # absolute path
    e = unit_excitation(spec, 50.0, 0.001, 6000, np.zeros(3), 0, lateral_positions=y)
    s = 50.0 * np.arange(6001) * 0.001
    theta = 0.001 * np.sin(TWO_PI * s / 31.0) + 0.0004 * np.cos(TWO_PI * s / 7.0)
    per_y = (e.vertical[:, 0] - e.vertical[:, 1]) / (y[0] - y[1])  # the angle the units see
    np.testing.assert_allclose(per_y, theta, atol=2e-9)  # the measured angle, to the interpolation's accuracy
    for i, j in ((0, 2), (2, 1)):
        np.testing.assert_allclose(e.vertical[:, i] - e.vertical[:, j], (y[i] - y[j]) * per_y, atol=1e-15)


def test_profile_without_cross_level_column(tmp_path: Path) -> None:
    x = np.arange(0.0, 10.0, 1.0)
    profile = load_profile_csv(write_csv(tmp_path / "p.csv", x, 0.001 * x, -0.002 * x))
    assert profile.cross_level is None
    np.testing.assert_array_equal(profile.position, x)
    np.testing.assert_allclose(profile.lateral, -0.002 * x)


BAD_CSVS = {
    "missing column": ("position,vertical\n0,0\n1,0\n2,0\n3,0\n", "missing column"),
    "not increasing": ("position,vertical,lateral\n0,0,0\n1,0,0\n1,0,0\n2,0,0\n", "increasing"),
    "decreasing": ("position,vertical,lateral\n0,0,0\n2,0,0\n1,0,0\n3,0,0\n", "increasing"),
    "nan": ("position,vertical,lateral\n0,0,0\n1,nan,0\n2,0,0\n3,0,0\n", "NaN"),
    "text": ("position,vertical,lateral\n0,0,0\n1,x,0\n2,0,0\n3,0,0\n", "not a number"),
    "ragged": ("position,vertical,lateral\n0,0,0\n1,0\n2,0,0\n3,0,0\n", "expected 3"),
    "few rows": ("position,vertical,lateral\n0,0,0\n1,0,0\n", "too short"),
    "no header": ("0,0,0\n1,0,0\n2,0,0\n3,0,0\n", "missing column"),
    "unknown column": ("position,vertical,lateral,roll\n0,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n", "unknown"),
    "empty": ("\n", "empty"),
}


@pytest.mark.parametrize("case", BAD_CSVS)
def test_bad_csv_names_the_file(tmp_path: Path, case: str) -> None:
    text, problem = BAD_CSVS[case]
    path = tmp_path / f"{case.replace(' ', '_')}.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=problem) as err:
        load_profile_csv(path)
    assert str(path) in str(err.value)


def test_missing_csv_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(ValueError) as err:
        load_profile_csv(tmp_path / "nowhere.csv")
    assert str(tmp_path / "nowhere.csv") in str(err.value)


def test_profile_too_short_for_the_run(tmp_path: Path) -> None:
    x = np.arange(0.0, 100.0, 0.5)  # 99.5 m
    path = write_csv(tmp_path / "profiles" / "short.csv", x, 0 * x, 0 * x)
    with pytest.raises(ValueError, match="needs 150 m") as err:
        load_profile_csv(path, min_length=150.0)
    assert str(path) in str(err.value)
    spec = TrackSpec(vertical="none", profile_csv="profiles/short.csv")
    with pytest.raises(ValueError, match="needs 200 m") as err:  # 4 s at 50 m/s
        unit_excitation(spec, 50.0, 0.001, 4000, np.zeros(2), 0, base_dir=tmp_path)
    assert str(path) in str(err.value)
    unit_excitation(spec, 50.0, 0.001, 1990, np.zeros(2), 0, base_dir=tmp_path)  # 99.5 m is enough
