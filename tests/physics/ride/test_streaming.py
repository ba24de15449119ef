"""Streaming: ride metrics one window at a time, track excitation in chunks, the
monolithic runner block by block and the bag's PSDs in one pass; each checked against an
independent whole-record computation, for invariance to how the data is split, and for
memory that does not grow with the run."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest
from scipy.signal import welch

from pmeds_ros.analysis.run_data import StreamingWelch
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.ride.metrics import WINDOW, sperling_window
from pmeds_ros.physics.ride.streaming import RideAccumulator
from pmeds_ros.physics.ride.weighting import WeightingFilter, weighted_rms, weighting_gain
from pmeds_ros.physics.simulation.monolithic import simulate, simulate_metrics
from pmeds_ros.physics.track.irregularity import STEP_CHUNK, ExcitationSource, TrackSpec, unit_excitation
from pmeds_ros.physics.track.spectra import PSDS
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint, Part, PointRole

H = 0.002  # s
SETTLE = 1.0  # s


def points() -> dict[str, MeasuringPoint]:
    """Two points on three coordinates: one vertical only, one also lateral."""
    return {
        "a": MeasuringPoint(vertical=np.array([1.0, 0.0, 0.0]), lateral=np.zeros(3), role=PointRole(Part.CAR_BODY)),
        "b": MeasuringPoint(
            vertical=np.array([1.0, -0.5, 0.0]),
            lateral=np.array([0.0, 0.0, 1.0]),
            role=PointRole(Part.BOGIE, directions=("vertical", "lateral")),
        ),
    }


def history(seconds: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random-ish histories (rows, 3): coloured noise plus a sinusoid per coordinate."""
    rng = np.random.default_rng(seed)
    n = round(seconds / H) + 1
    t = np.arange(n) * H
    acc = np.cumsum(rng.standard_normal((n, 3)), axis=0) * 0.05
    acc -= np.convolve(acc[:, 0], np.ones(200) / 200, mode="same")[:, None]
    acc += np.sin(2 * np.pi * np.array([1.3, 4.0, 7.7]) * t[:, None])
    pos = np.cumsum(np.cumsum(acc, axis=0), axis=0) * H * H * 1e-3
    return pos, acc


def fed(pos: np.ndarray, acc: np.ndarray, splits: list[int]) -> RideAccumulator:
    ride = RideAccumulator(points(), H, SETTLE, 3)
    k = 0
    for rows in splits:
        ride.add(k, pos[k : k + rows], acc[k : k + rows])
        k += rows
    assert k == pos.shape[0]
    return ride


def test_metrics_do_not_depend_on_how_the_rows_arrive() -> None:
    pos, acc = history(23.4)
    whole = fed(pos, acc, [pos.shape[0]]).metrics()
    rng = np.random.default_rng(1)
    sizes: list[int] = []
    while sum(sizes) < pos.shape[0]:
        sizes.append(min(int(rng.integers(1, 700)), pos.shape[0] - sum(sizes)))
    split = fed(pos, acc, sizes).metrics()
    assert {p: asdict(m) for p, m in whole.items()} == {p: asdict(m) for p, m in split.items()}  # bit for bit


def test_metrics_equal_an_independent_whole_record_computation() -> None:
    pos, acc = history(23.4)
    m = fed(pos, acc, [997] * (pos.shape[0] // 997) + [pos.shape[0] % 997]).metrics()
    start, per = round(SETTLE / H), round(WINDOW / H)
    for name, point in points().items():
        a, z = (acc @ point.vertical)[start:], (pos @ point.vertical)[start:]
        windows = [a[i * per : (i + 1) * per] for i in range(a.size // per)]
        assert len(windows) == 4  # 22.4 s after settling: 4 whole windows and a part
        assert m[name].sperling_vertical == pytest.approx(
            np.mean([sperling_window(w, 1 / H, "vertical") for w in windows]), rel=1e-12
        )
        assert m[name].rms_vertical_acceleration == pytest.approx(np.sqrt(np.mean(a**2)), rel=1e-12)
        assert m[name].peak_vertical_acceleration == np.max(np.abs(a))
        assert m[name].max_vertical_displacement == np.max(np.abs(z))
        # the filter runs over the whole record from step 0; the metrics count it after settling
        weighted = WeightingFilter("Wb", 1 / H, 1)((acc @ point.vertical)[:, None])[start:, 0]
        assert m[name].weighted_rms_vertical == pytest.approx(np.sqrt(np.mean(weighted**2)), rel=1e-12)

    assert np.isnan(m["a"].sperling_lateral) and not np.isnan(m["b"].sperling_lateral)
    ay = (acc @ points()["b"].lateral)[start:]
    assert m["b"].rms_lateral_acceleration == pytest.approx(np.sqrt(np.mean(ay**2)), rel=1e-12)


def test_weighted_rms_of_a_multisine_is_the_weighting_gain() -> None:
    """a_w^2 = sum |H(f_i)|^2 A_i^2 / 2 for sinusoids of amplitudes A_i at f_i."""
    freqs, amps = np.array([0.7, 2.3, 6.1, 12.0, 31.0]), np.array([0.3, 0.2, 0.5, 0.4, 0.2])
    t = np.arange(round(60.0 / H) + 1) * H
    a = np.sin(2 * np.pi * freqs[None, :] * t[:, None] + np.arange(5)) @ amps
    acc = np.column_stack([a, np.zeros_like(a), np.zeros_like(a)])
    m = fed(np.zeros_like(acc), acc, [acc.shape[0]]).metrics()
    for name, weighting in (("Wb", "weighted_rms_vertical"),):
        expected = np.sqrt(np.sum((weighting_gain(freqs, name) * amps) ** 2) / 2)  # type: ignore[arg-type]
        assert getattr(m["a"], weighting) == pytest.approx(expected, rel=0.005)
    # the independent FFT computation of the exact H agrees as well
    assert m["a"].weighted_rms_vertical == pytest.approx(weighted_rms(a[round(SETTLE / H) :], 1 / H, "Wb"), rel=0.005)


def test_a_report_before_the_first_window_closes_is_the_open_window() -> None:
    pos, acc = history(3.0)
    m = fed(pos, acc, [pos.shape[0]]).metrics()
    a = (acc @ points()["a"].vertical)[round(SETTLE / H) :]
    assert m["a"].sperling_vertical == pytest.approx(sperling_window(a, 1 / H, "vertical"), rel=1e-12)


def test_memory_does_not_grow_with_the_run() -> None:
    def held(ride: RideAccumulator) -> int:
        return sum(v.nbytes for v in vars(ride).values() if isinstance(v, np.ndarray))

    short, long = fed(*history(12.0), [1000] * 6 + [1]), fed(*history(120.0), [1000] * 60 + [1])
    assert held(short) == held(long)
    assert len(long.totals["vertical"].sperling) == 23  # only a float per window and point is kept


def test_rows_must_follow_on() -> None:
    pos, acc = history(2.0)
    ride = RideAccumulator(points(), H, SETTLE, 3)
    ride.add(0, pos[:10], acc[:10])
    with pytest.raises(ValueError, match="must follow"):
        ride.add(11, pos[11:20], acc[11:20])
    with pytest.raises(ValueError, match="no steps after the settling time"):
        ride.metrics()


# ---- track excitation in chunks ----------------------------------------------------------

SPEC = TrackSpec(vertical="german_low_vertical", lateral="german_low_lateral", cross_level="german_low_cross_level")
UNITS, SIDES = np.array([0.0, -3.0, -20.0]), np.array([0.6, -0.6, 0.0])


def test_a_longer_run_extends_the_profile_without_changing_its_beginning() -> None:
    short = unit_excitation(SPEC, 80.0, 0.001, 2_500, UNITS, 7, lateral_positions=SIDES)
    long = unit_excitation(SPEC, 80.0, 0.001, 40_000, UNITS, 7, lateral_positions=SIDES)
    for field in ("vertical", "vertical_velocity", "lateral", "lateral_velocity"):
        np.testing.assert_array_equal(getattr(short, field), getattr(long, field)[:2501], err_msg=field)


def test_rows_are_the_same_however_they_are_asked_for() -> None:
    source = ExcitationSource(SPEC, 110.0, 0.001, UNITS, 3, SIDES)
    whole = source.rows(0, 5 * STEP_CHUNK)
    other = ExcitationSource(SPEC, 110.0, 0.001, UNITS, 3, SIDES)
    pieces, k = [], 0
    for count in (11, 990, 1, 1500, 11, 2487):  # across chunk boundaries
        pieces.append(other.rows(k, count))
        k += count
    for field in ("vertical", "vertical_velocity", "lateral", "lateral_velocity"):
        joined = np.concatenate([getattr(p, field) for p in pieces])
        np.testing.assert_array_equal(joined, getattr(whole, field), err_msg=field)


def test_generation_holds_a_bounded_window_of_the_track() -> None:
    source = ExcitationSource(SPEC, 110.0, 0.001, UNITS, 3, SIDES)
    for k in range(0, 200_000, 101):  # 22 km
        source.rows(k, 102)
    assert len(source.cache) <= 2
    for profile in source.profiles.values():
        assert len(profile.chunks) <= 2  # type: ignore[attr-defined]


def test_velocity_is_the_rate_of_the_profile() -> None:
    """The Hermite curve's slope against a central difference of its values at 1/10 the
    step: the excitation's velocity is the time derivative of its displacement."""
    spec = TrackSpec(vertical="german_low_vertical", ramp_length=0.0)
    dt = 1e-5
    e = unit_excitation(spec, 80.0, dt, 200_000, np.zeros(1), 2)  # 160 m
    rate = (e.vertical[2:, 0] - e.vertical[:-2, 0]) / (2 * dt)
    assert np.max(np.abs(rate - e.vertical_velocity[1:-1, 0])) < 1e-3 * np.max(np.abs(e.vertical_velocity))


def test_profile_values_match_the_spectrum_between_samples() -> None:
    """Sampled at a quarter of the profile spacing, the interpolated profile keeps the
    spectrum up to the shortest wavelength (octave 1-2 m within 5 %)."""
    spec = TrackSpec(vertical="german_low_vertical", ramp_length=0.0, sample_spacing=0.05)
    speed, dt, n = 12.5, 0.001, 1_600_000  # 20 km at 0.0125 m per step
    z = unit_excitation(spec, speed, dt, n, np.zeros(1), 5).vertical[:, 0]
    f, p = welch(z, fs=1 / (speed * dt), nperseg=2**16)
    omega, measured = 2 * np.pi * f, p / (2 * np.pi)
    inside = (omega >= 2 * np.pi / 2.0) & (omega < 2 * np.pi / 1.0)
    psd = PSDS["german_low_vertical"]()
    assert np.mean(measured[inside]) / np.mean(psd(omega[inside])) == pytest.approx(1.0, abs=0.05)


# ---- the monolithic runner and the bag's PSDs -----------------------------------------------


def test_streamed_monolithic_metrics_equal_the_whole_history_ones() -> None:
    scenario = load_scenario(CONFIG_DIR / "vehicle.yaml", ["run.duration=7.3", "run.speed=110"])[0]
    tables = load_tables(scenario.electromagnetics)
    streamed = simulate_metrics(scenario, tables)
    whole = simulate(scenario, tables).metrics()
    assert {p: asdict(m) for p, m in streamed.items()} == {p: asdict(m) for p, m in whole.items()}


@pytest.mark.parametrize("n", [1000, 4096, 50_001])
def test_streaming_welch_equals_scipy_on_the_whole_signal(n: int) -> None:
    x = np.random.default_rng(n).standard_normal(n)
    w = StreamingWelch(1000.0)
    for chunk in np.array_split(x, 37):
        w.add(chunk)
    f, p = w.result()
    f_ref, p_ref = welch(x, fs=1000.0, nperseg=min(4096, n))
    np.testing.assert_allclose(f, f_ref, rtol=1e-12)
    np.testing.assert_allclose(p, p_ref, rtol=1e-9)
