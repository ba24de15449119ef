"""Monte Carlo statistics of a sweep: the 95 % interval is Student's t
(checked against scipy's own interval and against its coverage on known data), per-case
means, and the seed's claims judged against the intervals on constructed seeds whose
answer is known by construction."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from pmeds_ros.analysis.intervals import case_means, half_width, interval_claims
from pmeds_ros.analysis.point_rows import role_columns
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS
from pmeds_ros.physics.vehicles.vehicle import Part, PointRole


def test_half_width_is_students_t_interval() -> None:
    x = [1.0, 1.4, 0.7, 1.1, 0.9]
    low, high = stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=stats.sem(x))
    assert half_width(x) == pytest.approx((high - low) / 2, rel=1e-12)
    assert math.isnan(half_width([1.0]))


def test_the_interval_covers_the_true_mean_95_percent_of_the_time() -> None:
    rng = np.random.default_rng(7)
    trials, covered = 4000, 0
    for _ in range(trials):
        x = rng.normal(3.0, 0.5, 3)  # three realisations, as the study
        covered += abs(float(np.mean(x)) - 3.0) <= half_width(list(x))
    assert covered / trials == pytest.approx(0.95, abs=0.015)


ROLES = {  # the role columns (`point_rows.role_columns`) of the car's points in these rows
    "body_centre": role_columns(PointRole(Part.CAR_BODY, place="centre")),
    "body_rear": role_columns(PointRole(Part.CAR_BODY, place="rear")),
    **{f"bogie{b}": role_columns(PointRole(Part.BOGIE, bogie=b)) for b in (1, 4, 8)},
}


def rows_of(w_damped: float, w_orig: float, spread: float, seeds: int = 3) -> list[dict[str, object]]:
    """Per-seed rows of a two-speed, three-load study in which every metric is `w_damped`
    (damped) or `w_orig` (original) plus a seed's common track effect (the same for both
    designs), bogie RMS falling with the load's lightness, and everything rising with speed."""
    rng = np.random.default_rng(1)
    track = {s: rng.normal(0.0, spread) for s in range(1, seeds + 1)}
    rows = []
    loads = {"empty": -0.2, "rated": 0.0, "overload": 0.2}
    for seed, speed, (load, dl), design in itertools.product(
        track, (50.0, 110.0), loads.items(), ("damped", "original")
    ):
        base = (w_damped if design == "damped" else w_orig) + track[seed] + 0.004 * speed
        for location in ("body_centre", "body_rear", "bogie1", "bogie4", "bogie8"):
            value = base - dl if location.startswith("body") else base + dl  # payload: body lower, bogie higher
            metrics = {name: value for name in METRIC_FIELDS}
            metrics["max_vertical_displacement"] = 0.002 - 1e-6 * speed
            metrics["rms_vertical_acceleration"] = value / 100.0
            metrics["peak_vertical_acceleration"] = value / 10.0
            role = ROLES[location]
            rows.append(
                {"speed": speed, "load": load, "design": design, "seed": seed, "location": location, **role, **metrics}
            )
    return rows


def verdicts(rows: list[dict[str, object]]) -> dict[str, str]:
    lines = interval_claims(rows, "rated")
    return {line.split(" | ")[0].lstrip("| "): line.split(" | ")[-1].rstrip(" |") for line in lines[2:]}


def test_claims_against_the_intervals_on_constructed_seeds() -> None:
    good = verdicts(rows_of(1.5, 1.8, spread=0.05))
    assert good["Fig. 21: damped car body W < 2.5 at every speed"] == "holds within the interval"
    assert good["Fig. 21: the damped car body rides better than the original (W)"].startswith("holds")
    assert good["Fig. 22: the plates lower bogie1's RMS"].startswith("holds")
    assert good["Fig. 21: the original's peak acceleration grows with speed"] == "holds within the interval"
    assert good["Fig. 23: bogie displacement falls with speed (bogie1)"] == "holds within the interval"
    assert good["Fig. 24: more payload, lower car body W (overload against rated)"].startswith("holds")
    assert good["Fig. 25: less mass, lower bogie RMS (empty against rated)"].startswith("holds")
    bad = verdicts(rows_of(2.9, 2.7, spread=0.05))
    assert bad["Fig. 21: damped car body W < 2.5 at every speed"] == "does not hold within the interval"
    assert bad["Fig. 21: the damped car body rides better than the original (W)"].startswith("does not hold")
    # a track effect much larger than the margin: W near the limit is undecided
    near = verdicts(rows_of(2.2, 2.7, spread=1.0))
    assert near["Fig. 21: damped car body W < 2.5 at every speed"].startswith("undecided")
    # the paired difference is exact by construction (the same track for both designs)
    assert near["Fig. 21: the damped car body rides better than the original (W)"].startswith("holds")
    single = verdicts(rows_of(1.5, 1.8, spread=0.05, seeds=1))
    assert all(v.startswith("one realisation") for v in single.values())


def test_case_means_average_over_the_seeds() -> None:
    rows = rows_of(1.5, 1.8, spread=0.3)
    means = case_means(rows)
    assert len(means) == len(rows) // 3
    m = next(
        r for r in means if (r["speed"], r["load"], r["design"], r["location"]) == (50.0, "rated", "damped", "bogie1")
    )
    values = [r["sperling_vertical"] for r in rows if (r["speed"], r["load"], r["design"], r["location"], r["seed"] > 0)
              == (50.0, "rated", "damped", "bogie1", True)]  # fmt: skip
    assert m["n"] == 3 and m["sperling_vertical"] == pytest.approx(np.mean(values))
    assert m["sperling_vertical_ci95"] == pytest.approx(half_width(values))
