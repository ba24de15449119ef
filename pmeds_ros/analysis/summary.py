"""The ride summary `pmeds-ros run` prints: chosen by the measuring points' roles, so it
shows what a vehicle model has (every point of a small rig; of the car its body points,
the bogies and magnet units of `spread`, and the worst of all units)."""

from __future__ import annotations

from collections.abc import Mapping

from pmeds_ros.physics.ride.metrics import METRIC_FIELDS, PEAK_LIMIT, RMS_LIMIT, grade
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint, Part, select_points, shown_bogies, shown_units

Metrics = Mapping[str, Mapping[str, float]]  # location -> metric field -> value


def summary_points(points: Mapping[str, MeasuringPoint]) -> tuple[list[str], list[str]]:
    """(the points shown one by one in order: car body, bogies, magnet units; the magnet
    units whose worst value is shown in one row, empty for a vehicle of one unit)."""
    units = select_points(points, Part.MAGNET_UNIT)
    shown = (
        select_points(points, Part.CAR_BODY) + shown_bogies(points) + (shown_units(points) if len(units) > 1 else units)
    )
    return shown, units if len(units) > 1 else []


def summary(metrics: Metrics, points: Mapping[str, MeasuringPoint]) -> str:
    """The ride summary as text, from a run's final metrics and its vehicle's measuring points."""
    shown, units = summary_points(points)
    rows: list[tuple[str, Mapping[str, float]]] = [(name, metrics[name]) for name in shown if name in metrics]
    if units:
        worst = {key: max(metrics[u][key] for u in units) for key in METRIC_FIELDS}
        rows.append((f"units (max of {len(units)})", worst))
    head = (
        f"{'location':<18} {'W vert':>6} {'grade':<13} {'RMS z':>7} {'peak z':>7} {'disp z mm':>9} "
        f"{'Wb rms':>7} {'W lat':>6} {'RMS y':>7}"
    )
    lines = [head]
    for name, m in rows:
        w = m["sperling_vertical"]
        lines.append(
            f"{name:<18} {w:6.3f} {grade(w):<13} {m['rms_vertical_acceleration']:7.4f} "
            f"{m['peak_vertical_acceleration']:7.3f} {m['max_vertical_displacement'] * 1e3:9.3f} "
            f"{m['weighted_rms_vertical']:7.4f} {m['sperling_lateral']:6.3f} {m['rms_lateral_acceleration']:7.4f}"
        )
    lines.append(
        f"(accelerations in m/s^2; car-body limits, the paper's Sec. 4.3: peak < {PEAK_LIMIT} m/s^2, "
        f"RMS < {RMS_LIMIT} m/s^2)"
    )
    return "\n".join(lines)
