"""Monte Carlo over track realisations: per-case means with 95 % confidence intervals, and
the seed's claims tested against those intervals.

Each case (speed x load x design) is run over N independent track realisations (seeds).
The interval of a metric's mean is Student's t: mean +- t(0.975, N-1) s / sqrt(N), with s
the sample standard deviation over the realisations (the realisations are independent and
the metric's spread is taken as normal). Comparisons of the two designs are paired: both
designs of a seed run on the same track, so the interval is that of the mean difference.
With one realisation there is no interval (NaN), and a claim is only "one realisation".
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy import stats

from pmeds_ros.physics.ride.metrics import METRIC_FIELDS, PEAK_LIMIT, RMS_LIMIT

Rows = Sequence[dict[str, Any]]
CONFIDENCE = 0.95
BODY = "body_centre"


def half_width(values: Sequence[float]) -> float:
    """Half-width of the 95 % Student-t interval of the mean; NaN below two values."""
    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return math.nan
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))


def case_means(rows: Rows) -> list[dict[str, Any]]:
    """One row per case and point: every metric's mean over the seeds, its interval's
    half-width (`<metric>_ci95`) and the number of seeds `n`, in the rows' order."""
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        groups[(r["speed"], r["load"], r["design"], r["location"])].append(r)
    out = []
    for (speed, load, design, location), members in groups.items():
        row: dict[str, Any] = {"speed": speed, "load": load, "design": design, "location": location, "n": len(members)}
        for name in METRIC_FIELDS:
            values = [float(m[name]) for m in members]
            row[name] = float(np.mean(values))
            row[f"{name}_ci95"] = half_width(values)
        out.append(row)
    return out


def _verdict(low: float, high: float, limit: float, n: int) -> str:
    """Whether an interval [low, high] lies below `limit`."""
    if n < 2:
        return "one realisation: no interval"
    if high < limit:
        return "holds within the interval"
    if low >= limit:
        return "does not hold within the interval"
    return "undecided: the interval contains the limit"


def _by(rows: Rows, location: str, **match: Any) -> dict[tuple[float, int], dict[str, Any]]:
    return {
        (r["speed"], r["seed"]): r
        for r in rows
        if r["location"] == location and all(r[k] == v for k, v in match.items())
    }


def interval_claims(rows: Rows, load: str) -> list[str]:
    """A Markdown table of the seed's threshold and comparison claims (Fig. 21, Fig. 23,
    Sec. 4.3) against the 95 % intervals, from the per-seed rows at `load`."""
    lines = [
        f"| claim (load {load}) | worst case: mean [95 % interval] | verdict |",
        "| --- | --- | --- |",
    ]
    speeds = sorted({r["speed"] for r in rows if r["load"] == load})

    def worst(location: str, metric: str, design: str, limit: float, claim: str, scale: float = 1.0) -> None:
        per = _by(rows, location, design=design, load=load)
        if not per:
            return
        best: tuple[float, float, float, int, float] | None = None
        for v in speeds:
            values = [per[k][metric] * scale for k in per if k[0] == v]
            if values:
                m, h = float(np.mean(values)), half_width(values)
                high = m + (0.0 if math.isnan(h) else h)
                if best is None or high > best[1]:
                    best = (m - (0.0 if math.isnan(h) else h), high, m, len(values), v)
        if best is None:
            return
        low, high, m, n, v = best
        interval = f"{m:.3g} [{low:.3g}, {high:.3g}] at {v:g} m/s" if n > 1 else f"{m:.3g} at {v:g} m/s"
        lines.append(f"| {claim} | {interval} | {_verdict(low, high, limit, n)} |")

    worst(BODY, "sperling_vertical", "damped", 2.5, "Fig. 21: damped car body W < 2.5 at every speed")
    worst(BODY, "peak_vertical_acceleration", "damped", PEAK_LIMIT, f"Sec. 4.3: body peak < {PEAK_LIMIT} m/s^2")
    worst(BODY, "rms_vertical_acceleration", "damped", RMS_LIMIT, f"Sec. 4.3: body RMS < {RMS_LIMIT} m/s^2")
    worst("bogie1", "max_vertical_displacement", "damped", 2.5, "Fig. 23: bogie 1 moves < 2.5 mm", scale=1e3)
    # paired: the damped design's W minus the original's, seed by seed, at each speed
    damped, original = _by(rows, BODY, design="damped", load=load), _by(rows, BODY, design="undamped", load=load)
    for v in speeds:
        pairs = [(damped[k], original[k]) for k in damped if k[0] == v and k in original]
        if not pairs:
            continue
        d = [a["sperling_vertical"] - b["sperling_vertical"] for a, b in pairs]
        m, h = float(np.mean(d)), half_width(d)
        n = len(d)
        low, high = (m - h, m + h) if n > 1 else (m, m)
        interval = f"{m:+.3g} [{low:+.3g}, {high:+.3g}]" if n > 1 else f"{m:+.3g}"
        claim = f"Fig. 21: damped body W below the original's at {v:g} m/s (paired difference)"
        lines.append(f"| {claim} | {interval} | {_verdict(low, high, 0.0, n)} |")
    return lines
