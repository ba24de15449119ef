"""The sweep's report: scenario, models and parameters, results next to the seed's
statements, with the figures (Markdown)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import Any, get_args

import numpy as np

from pmeds_ros.analysis.intervals import interval_claims
from pmeds_ros.analysis.point_rows import body_centre, body_rear, first_unit, locations, shown_bogies
from pmeds_ros.analysis.sweep import Load, SweepSpec
from pmeds_ros.analysis.sweep_figures import main_load, series
from pmeds_ros.analysis.tables import markdown_table
from pmeds_ros.physics.ride.metrics import PEAK_LIMIT, RMS_LIMIT, grade
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.track.irregularity import TrackSpec
from pmeds_ros.physics.vehicles.car import CarSpec
from pmeds_ros.physics.vehicles.vehicle import Part

Rows = Sequence[dict[str, Any]]
LOADS: tuple[str, ...] = get_args(Load)


def _range(values: np.ndarray, fmt: str = ".3g") -> str:
    return f"{values.min():{fmt}} to {values.max():{fmt}}" if values.size else "n/a"


def _rising(values: np.ndarray) -> bool:
    """Whether a series over speed rises: its last value above its first and most steps up."""
    return values.size >= 2 and bool(values[-1] > values[0]) and int(np.sum(np.diff(values) > 0)) * 2 >= values.size - 1


def _falling(values: np.ndarray) -> bool:
    return _rising(-values)


def _ratio(values: np.ndarray, seed: float) -> str:
    return _range(values / seed, ".2g") if values.size else "n/a"


def _holds(ok: bool | None) -> str:
    return "n/a" if ok is None else ("holds" if ok else "does not hold")


def _by_load(rows: Rows, location: str, metric: str, design: str) -> dict[str, np.ndarray]:
    """Per load, the metric over the speeds every load has."""
    per = {load: dict(zip(*series(rows, location, metric, design=design, load=load), strict=True)) for load in LOADS}
    per = {load: v for load, v in per.items() if v}
    speeds = sorted(set.intersection(*(set(v) for v in per.values()))) if per else []
    return {load: np.array([v[s] for s in speeds]) for load, v in per.items()}


def _ordered(per: dict[str, np.ndarray], order: tuple[str, ...]) -> bool | None:
    """Whether, at every common speed, the metric rises along the loads `order` (None if fewer than 2 loads)."""
    present = [per[load] for load in order if load in per]
    if len(present) < 2 or present[0].size == 0:
        return None
    return all(bool(np.all(lo < hi)) for lo, hi in itertools.pairwise(present))


def seed_comparison(rows: Rows, track: TrackSpec) -> list[str]:
    """Every number and trend the seed states in Sec. 4.2-4.3 (Figs 21-25) next to this
    sweep's, with the ratio where the seed gives a number, and why they differ (a
    Markdown table)."""
    load = main_load(rows)
    body, rear, bogies = body_centre(rows), body_rear(rows), shown_bogies(rows)
    excitation = (
        f"the excitation: {track.vertical} x {track.scale:g} (`track.scale`, fitted once to the single unit's "
        "Fig. 17 body peak); the seed's Fig. 20c profile is not given"
    )
    table: list[dict[str, str]] = []

    def add(claim: str, seed: str, rig: str, ratio: str, verdict: str, why: str = "") -> None:
        if verdict == "does not hold" and not why:
            why = "not explained yet: a finding of this sweep"
        table.append(
            {"seed": claim, "seed's value": seed, "rig": rig, "rig / seed": ratio, "verdict": verdict, "why": why}
        )

    _, w_damped = series(rows, body, "sperling_vertical", design="damped", load=load)
    _, w_orig = series(rows, body, "sperling_vertical", design="undamped", load=load)
    _, w_rear = series(rows, rear, "sperling_vertical", design="damped", load=load)
    ok = bool(w_damped.size) and bool(w_damped.max() < 2.5)
    add(
        f"Fig. 21: damped car body W < 2.5 at every speed ({load})",
        "< 2.5",
        f"centre {_range(w_damped)}, rear {_range(w_rear)}",
        _ratio(w_damped, 2.5),
        _holds(ok if w_damped.size else None),
        "" if ok else excitation,
    )
    _, rms_damped = series(rows, body, "rms_vertical_acceleration", design="damped", load=load)
    add(
        "Fig. 21: damped car body RMS",
        "0.02 m/s^2",
        f"{_range(rms_damped)} m/s^2",
        _ratio(rms_damped, 0.02),
        "level",
        excitation,
    )
    _, peak_orig = series(rows, body, "peak_vertical_acceleration", design="undamped", load=load)
    add(
        "Fig. 21: the original's peak acceleration grows with speed",
        "trend",
        f"{_range(peak_orig)} m/s^2 over speed",
        "",
        _holds(_rising(peak_orig) if peak_orig.size >= 2 else None),
    )
    if w_damped.size and w_orig.size == w_damped.size:
        change = 100.0 * (w_damped / w_orig - 1.0)
        better = bool(np.all(change < 0))
        add(
            "Fig. 21: the damped car body rides better than the original",
            "trend",
            f"centre W {_range(change, '+.1f')} % against the original",
            "",
            _holds(better),
            ""
            if better
            else "the plates damp the units' own mode (about 28 Hz), which the soft secondary suspension keeps "
            "from the car body",
        )
    for bogie in bogies:
        v, d = series(rows, bogie, "rms_vertical_acceleration", design="damped", load=load)
        _, u = series(rows, bogie, "rms_vertical_acceleration", design="undamped", load=load)
        if d.size and u.size == d.size:
            change = 100.0 * (d / u - 1.0)
            add(
                f"Fig. 22: the plates lower {bogie}'s RMS",
                "trend",
                f"{_range(change, '+.0f')} % over {v.min():g}-{v.max():g} m/s",
                "",
                _holds(bool(np.all(change < 0))),
            )
    _, b8 = series(rows, bogies[-1], "rms_vertical_acceleration", design="damped", load=load)
    add(
        "Fig. 22: bogie RMS grows with speed",
        "trend",
        f"{bogies[-1]} {_range(b8)} m/s^2",
        "",
        _holds(_rising(b8) if b8.size >= 2 else None),
    )
    _, disp = series(rows, bogies[0], "max_vertical_displacement", design="damped", load=load)
    add(
        "Fig. 23: bogie displacement",
        "< 2.5 mm",
        f"{bogies[0]} {_range(disp * 1e3)} mm",
        _ratio(disp, 0.0025),
        _holds(bool(disp.max() < 0.0025) if disp.size else None),
        "" if disp.size and disp.max() < 0.0025 else excitation,
    )
    add(
        "Fig. 23: bogie displacement falls with speed",
        "trend",
        f"{bogies[0]} {_range(disp * 1e3)} mm over speed",
        "",
        _holds(_falling(disp) if disp.size >= 2 else None),
    )
    per = _by_load(rows, body, "sperling_vertical", "damped")
    add(
        "Fig. 24: more payload, lower car body W",
        "trend",
        ", ".join(f"{k} {_range(v)}" for k, v in per.items()) or "n/a",
        "",
        _holds(_ordered(per, ("overload", "rated", "empty"))),
    )
    per = _by_load(rows, bogies[0], "rms_vertical_acceleration", "damped")
    add(
        "Fig. 25: less mass, lower bogie RMS",
        "trend",
        ", ".join(f"{k} {_range(v)}" for k, v in per.items()) or "n/a",
        "",
        _holds(_ordered(per, ("empty", "rated", "overload"))),
    )
    car_body = set(locations(rows, Part.CAR_BODY))
    peaks = np.array([r["peak_vertical_acceleration"] for r in rows if r["location"] in car_body])
    rmss = np.array([r["rms_vertical_acceleration"] for r in rows if r["location"] in car_body])
    if peaks.size:
        ok = bool(peaks.max() < PEAK_LIMIT and rmss.max() < RMS_LIMIT)
        add(
            "Sec. 4.3 car-body limits (every run and car-body point)",
            f"peak < {PEAK_LIMIT}, RMS < {RMS_LIMIT} m/s^2",
            f"largest peak {peaks.max():.3g}, RMS {rmss.max():.3g} m/s^2",
            f"{peaks.max() / PEAK_LIMIT:.2g} / {rmss.max() / RMS_LIMIT:.2g}",
            _holds(ok),
        )
    return [markdown_table(table)]


def results_table(rows: Rows) -> str:
    load = main_load(rows)
    by = {(r["speed"], r["design"], r["location"]): r for r in rows if r["load"] == load}
    body_point, bogies = body_centre(rows), shown_bogies(rows)
    nan = {
        name: float("nan") for name in ("sperling_vertical", "rms_vertical_acceleration", "max_vertical_displacement")
    }
    table = []
    points = (body_point, body_rear(rows), bogies[0], bogies[-1], first_unit(rows))
    for speed, design in sorted({(v, d) for v, d, location in by if location == body_point}):
        body, rear, b1, b8, unit = (by.get((speed, design, p), nan) for p in points)
        table.append(
            {
                "speed m/s": speed,
                "design": design,
                "body W": body["sperling_vertical"],
                "grade": grade(body["sperling_vertical"]),
                "body RMS": body["rms_vertical_acceleration"],
                "body peak": body.get("peak_vertical_acceleration", float("nan")),
                "rear W": rear["sperling_vertical"],
                f"{points[2]} RMS": b1["rms_vertical_acceleration"],
                f"{points[3]} RMS": b8["rms_vertical_acceleration"],
                f"{points[2]} disp mm": 1e3 * b1["max_vertical_displacement"],
                f"{points[4]} RMS": unit["rms_vertical_acceleration"],
            }
        )
    return markdown_table(table) if table else "(no runs at this load)"


def rows_with_seed(rows: Rows, seed: int) -> list[dict[str, Any]]:
    """Rows of a single realisation, as `interval_claims` takes them."""
    return [{**r, "seed": r.get("seed", seed)} for r in rows]


def write_report(
    path: Path,
    spec: SweepSpec,
    scenario: Scenario,
    rows: Rows,
    figures: Sequence[Path],
    wall_time: float,
    ran: int,
    skipped: int,
    per_seed: Rows | None = None,
) -> Path:
    """report.md. `rows`: per case (the means over the seeds when `per_seed` holds the
    rows of every seed, `analysis.intervals`)."""
    vehicle, track, run = scenario.vehicle, scenario.track, scenario.run
    if not isinstance(vehicle, CarSpec):
        raise ValueError("the sweep's report describes the full car (vehicle.model: car)")
    body, bogie, sec = vehicle.body, vehicle.bogie, vehicle.secondary.per_bogie
    lines = [
        f"# {spec.name}: the seed's parameter study (Fu et al. 2025, Sec. 4.3, Figs 21-25)",
        "",
        "## Scenario",
        "",
        f"- Speeds {', '.join(f'{v:g}' for v in spec.speeds)} m/s; loads {', '.join(spec.loads)}; "
        f"designs {', '.join(spec.designs)}: {len(spec.speeds) * len(spec.loads) * len(spec.designs)} runs "
        f"x {spec.seeds} seeds ({ran} run now, {skipped} complete from before); {spec.duration:g} s each, the first "
        f"{spec.settle_time:g} s left out of the metrics.",
        f"- Track: vertical {track.vertical}, lateral {track.lateral}, cross level {track.cross_level}, "
        f"wavelengths {track.wavelength_min:g}-{track.wavelength_max:g} m, amplitude x {track.scale:g}, "
        + (
            f"seed {spec.seed} (the same track for every run)."
            if spec.seeds == 1
            else f"seeds {spec.seed}-{spec.seed + spec.seeds - 1}: {spec.seeds} independent realisations per case "
            "(the same realisations for every case); values are means over them with 95 % Student-t intervals."
        ),
        f"- Physics step {run.time_step * 1e3:g} ms, forces exchanged every {run.coupling_steps} steps; "
        "every run went through the ROS 2 node graph and was recorded to a bag beside this report.",
        f"- Wall time of this invocation on this machine: {wall_time:.0f} s for the {ran} runs it made.",
        "",
        "## Models and parameters",
        "",
        "- Car body and 8 bogies rigid, each with heave, sway, roll, pitch and yaw; 48 magnet units, each vertical "
        "relative to its bogie on its elastic element with the end-field damping plates (damped) or fixed to it "
        "(original). Lift, drag and lateral eddy damping per unit from the 2D-spectral electromagnetic model at the "
        "unit's gap and the run's speed (force tables); guidance wheels laterally.",
        f"- Car body {body.mass:g} kg (Table 5, rated; payload change per load {vehicle.payload_change} kg), "
        f"inertias {body.roll_inertia:g} / {body.pitch_inertia:g} / {body.yaw_inertia:g} kg m^2; bogie "
        f"{bogie.mass:g} kg; unit {vehicle.units.mass:g} kg on {vehicle.units.spring_stiffness:g} N/m.",
        f"- Secondary per bogie: stiffness {sec.longitudinal_stiffness:g} / {sec.lateral_stiffness:g} / "
        f"{sec.vertical_stiffness:g} N/m, damping {sec.longitudinal_damping:g} / {sec.lateral_damping:g} / "
        f"{sec.vertical_damping:g} N s/m (x / y / z).",
        "- Ride metrics: Sperling W (seed Eqs. 8-9) over 5 s windows, RMS and peak acceleration, maximum "
        f"displacement. The car body's point is `{body_centre(rows)}` (floor above the centre of gravity); "
        f"`{body_rear(rows)}` is over the last bogie.",
        "",
        "## Results next to the seed",
        "",
        f"The one fitted number is the irregularity's amplitude (`track.scale` {track.scale:g}, fitted on the "
        "single-unit rig to the seed's Fig. 17 body peak, 2.56 m/s^2, by `pmeds-ros run --fit-excitation`); every "
        "number below is a prediction. 'holds' / 'does not hold' is this sweep's verdict on the seed's statement.",
        "",
        *seed_comparison(rows, track),
        "",
        "### Against the 95 % intervals over the track realisations",
        "",
        *interval_claims(per_seed if per_seed is not None else rows_with_seed(rows, spec.seed), main_load(rows)),
        "",
        f"### {main_load(rows)} load",
        "",
        results_table(rows),
        "",
        "## Figures",
        "",
        *[f"![{p.stem}]({p.name})" for p in figures],
        "",
        "Every value of every run and point: `results.csv` / `results.json` beside this report.",
        "",
    ]
    path.write_text("\n".join(lines))
    return path
