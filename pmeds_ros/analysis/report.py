"""The sweep's report: scenario, models and parameters, results next to the seed's
statements, with the figures (Markdown)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pmeds_ros.analysis.sweep import SweepSpec
from pmeds_ros.analysis.sweep_figures import BODY, main_load, series
from pmeds_ros.analysis.tables import markdown_table
from pmeds_ros.physics.ride.metrics import PEAK_LIMIT, RMS_LIMIT, grade
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.vehicles.car import CarSpec

Rows = Sequence[dict[str, Any]]


def _range(values: np.ndarray, fmt: str = ".3g") -> str:
    return f"{values.min():{fmt}} to {values.max():{fmt}}" if values.size else "n/a"


def seed_comparison(rows: Rows) -> list[str]:
    """The seed's statements (Sec. 4.3) with what this sweep found."""
    load = main_load(rows)
    out = []
    _, w_damped = series(rows, BODY, "sperling_vertical", design="damped", load=load)
    _, w_rear = series(rows, "body_rear", "sperling_vertical", design="damped", load=load)
    _, rms_damped = series(rows, BODY, "rms_vertical_acceleration", design="damped", load=load)
    out.append(
        f"- Seed: the damped car's vertical ride index is below 2.5 (excellent) at every speed. Here, {load} load: "
        f"car-body centre W {_range(w_damped)}, rear {_range(w_rear)} "
        f"({'all' if w_damped.size and w_damped.max() < 2.5 else 'not all'} centre values below 2.5)."
    )
    out.append(
        f"- Seed: damped car-body RMS about 0.02 m/s^2. Here: centre {_range(rms_damped)} m/s^2 "
        f"({rms_damped.min() / 0.02:.0f}-{rms_damped.max() / 0.02:.0f} x the seed's)."
        if rms_damped.size
        else "- Seed: damped car-body RMS about 0.02 m/s^2. Here: no damped runs."
    )
    for bogie in ("bogie1", "bogie4", "bogie8"):
        v, d = series(rows, bogie, "rms_vertical_acceleration", design="damped", load=load)
        _, u = series(rows, bogie, "rms_vertical_acceleration", design="undamped", load=load)
        if d.size and u.size == d.size:
            change = 100.0 * (d / u - 1.0)
            out.append(
                f"- Seed Fig. 22: the optimised structure lowers the bogies' RMS. Here {bogie}: "
                f"{_range(change, '+.0f')} % against the original over {v.min():g}-{v.max():g} m/s."
            )
    _, disp = series(rows, "bogie1", "max_vertical_displacement", design="damped", load=load)
    out.append(
        f"- Seed Fig. 23: bogie displacements stay below 2.5 mm. Here bogie 1 (damped): {_range(disp * 1e3)} mm."
    )
    peaks = [r["peak_vertical_acceleration"] for r in rows if r["location"].startswith("body_")]
    rmss = [r["rms_vertical_acceleration"] for r in rows if r["location"].startswith("body_")]
    if peaks:
        out.append(
            f"- Car-body limits (peak < {PEAK_LIMIT}, RMS < {RMS_LIMIT} m/s^2): largest peak {max(peaks):.3g}, "
            f"largest RMS {max(rmss):.3g} m/s^2 over every run and car-body point."
        )
    return out


def results_table(rows: Rows) -> str:
    load = main_load(rows)
    by = {(r["speed"], r["design"], r["location"]): r for r in rows if r["load"] == load}
    nan = {
        name: float("nan") for name in ("sperling_vertical", "rms_vertical_acceleration", "max_vertical_displacement")
    }
    table = []
    for speed, design in sorted({(v, d) for v, d, location in by if location == BODY}):
        body, rear, b1, b8, unit = (
            by.get((speed, design, p), nan) for p in (BODY, "body_rear", "bogie1", "bogie8", "b1_fl")
        )
        table.append(
            {
                "speed m/s": speed,
                "design": design,
                "body W": body["sperling_vertical"],
                "grade": grade(body["sperling_vertical"]),
                "body RMS": body["rms_vertical_acceleration"],
                "body peak": body.get("peak_vertical_acceleration", float("nan")),
                "rear W": rear["sperling_vertical"],
                "bogie1 RMS": b1["rms_vertical_acceleration"],
                "bogie8 RMS": b8["rms_vertical_acceleration"],
                "bogie1 disp mm": 1e3 * b1["max_vertical_displacement"],
                "b1_fl RMS": unit["rms_vertical_acceleration"],
            }
        )
    return markdown_table(table) if table else "(no runs at this load)"


def write_report(
    path: Path,
    spec: SweepSpec,
    scenario: Scenario,
    rows: Rows,
    figures: Sequence[Path],
    wall_time: float,
    ran: int,
    skipped: int,
) -> Path:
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
        f"({ran} run now, {skipped} complete from before); {spec.duration:g} s each, the first "
        f"{spec.settle_time:g} s left out of the metrics.",
        f"- Track: vertical {track.vertical}, lateral {track.lateral}, cross level {track.cross_level}, "
        f"wavelengths {track.wavelength_min:g}-{track.wavelength_max:g} m, seed {spec.seed} (the same track for "
        "every run).",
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
        f"displacement. The car body's point is `{BODY}` (floor above the centre of gravity); `body_rear` is over "
        "bogie 8.",
        "",
        "## Results next to the seed",
        "",
        *seed_comparison(rows),
        "",
        "Where they differ: the seed's track excitation (its Fig. 20c) is not given in a form that can be reused; "
        "this sweep uses the German low-interference spectrum, under which the bogies move several millimetres, "
        "against the seed's < 2.5 mm, so the absolute levels are higher. The damping plates act on the magnet "
        "units' own mode (about 28 Hz): they calm the bogies clearly but hardly change what reaches the car body "
        "through the soft secondary suspension.",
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
