"""The paper's figure families from a sweep's rows: Figs 21-25 as PNG."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt
import numpy as np

from pmeds_ros.analysis.point_rows import body_centre, body_rear, shown_bogies
from pmeds_ros.physics.ride.metrics import GRADES, PEAK_LIMIT, RMS_LIMIT

Rows = Sequence[dict[str, Any]]
# the car body's point in the figures is its centre (`point_rows.body_centre`); its rear is drawn dashed in Fig 21
DESIGN_COLOURS = {"damped": "tab:blue", "original": "tab:orange"}
LOAD_STYLES = {"empty": ":", "rated": "-", "overload": "--"}
BOGIE_MARKERS = ("o", "s", "^")  # the bogies of `point_rows.shown_bogies`, front first
LABELS = {"damped": "optimised (damped)", "original": "original"}


def series(rows: Rows, location: str, metric: str, **match: str) -> tuple[np.ndarray, np.ndarray]:
    """(speeds, values) of one location and metric over the rows matching `match`."""
    sel = [r for r in rows if r["location"] == location and all(r[k] == v for k, v in match.items())]
    sel.sort(key=lambda r: r["speed"])
    return np.array([r["speed"] for r in sel]), np.array([r[metric] for r in sel])


def draw(ax: Any, rows: Rows, location: str, metric: str, fmt: str, scale: float = 1.0, **style: Any) -> None:
    """One curve over speed, with 95 % error bars where the rows carry `<metric>_ci95`
    (several track realisations, `analysis.intervals`)."""
    match = {k: style.pop(k) for k in ("design", "load")}
    v, y = series(rows, location, metric, **match)
    if not v.size:
        return
    key = f"{metric}_ci95"
    ci = series(rows, location, key, **match)[1] if rows and key in rows[0] else np.full(v.size, np.nan)
    if np.all(np.isnan(ci)):
        ax.plot(v, y * scale, fmt, **style)
    else:
        ax.errorbar(v, y * scale, yerr=ci * scale, fmt=fmt, capsize=2, **style)


def main_load(rows: Rows) -> str:
    loads = {r["load"] for r in rows}
    return "rated" if "rated" in loads else sorted(loads)[0]


def _grade_bands(ax: Any) -> None:
    lower = 0.0
    colours = ("#d9f2d9", "#fff3cc", "#ffe0cc")
    for (limit, name), colour in zip(GRADES, colours, strict=True):
        ax.axhspan(lower, limit, color=colour, alpha=0.6, zorder=0)
        ax.text(0.01, limit - 0.03, name, transform=ax.get_yaxis_transform(), fontsize=7, va="top")
        lower = limit


def fig21(rows: Rows, directory: Path) -> Path:
    load = main_load(rows)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=100)
    for design, colour in DESIGN_COLOURS.items():
        for point, style in ((body_centre(rows), "-"), (body_rear(rows), "--")):
            for ax, metric in zip(
                axes, ("sperling_vertical", "rms_vertical_acceleration", "peak_vertical_acceleration"), strict=True
            ):
                label = f"{LABELS[design]}, {point}"
                draw(ax, rows, point, metric, style, design=design, load=load, marker=".", color=colour, label=label)
    _grade_bands(axes[0])
    axes[1].axhline(RMS_LIMIT, color="red", lw=0.8, label=f"limit {RMS_LIMIT}")
    axes[2].axhline(PEAK_LIMIT, color="red", lw=0.8, label=f"limit {PEAK_LIMIT}")
    for ax, title in zip(
        axes,
        ("vertical ride index W", "RMS vertical acceleration, m/s^2", "peak vertical acceleration, m/s^2"),
        strict=True,
    ):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("speed, m/s")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=6)
    fig.suptitle(f"Car body at varying speeds, {load} load (cf. the paper's Fig. 21)", fontsize=10)
    return _save(fig, directory / "fig21_car_body_vs_speed.png")


def _bogie_figure(rows: Rows, metrics: Sequence[tuple[str, str]], title: str, path: Path, scale: float = 1.0) -> Path:
    load = main_load(rows)
    fig, axes = plt.subplots(1, len(metrics), figsize=(5.5 * len(metrics), 4), dpi=100, squeeze=False)
    for ax, (metric, label) in zip(axes[0], metrics, strict=True):
        for design, colour in DESIGN_COLOURS.items():
            for bogie, marker in zip(shown_bogies(rows), BOGIE_MARKERS, strict=False):
                label = f"{LABELS[design]}, {bogie}"
                draw(
                    ax,
                    rows,
                    bogie,
                    metric,
                    "-",
                    scale,
                    design=design,
                    load=load,
                    marker=marker,
                    color=colour,
                    label=label,
                )
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("speed, m/s")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=6)
    fig.suptitle(f"{title}, {load} load", fontsize=10)
    return _save(fig, path)


def fig22(rows: Rows, directory: Path) -> Path:
    metrics = [
        ("rms_vertical_acceleration", "RMS vertical acceleration, m/s^2"),
        ("peak_vertical_acceleration", "peak vertical acceleration, m/s^2"),
    ]
    return _bogie_figure(
        rows,
        metrics,
        "Bogies 1, 4, 8 at varying speeds (cf. the paper's Fig. 22)",
        directory / "fig22_bogies_vs_speed.png",
    )


def fig23(rows: Rows, directory: Path) -> Path:
    metrics = [("max_vertical_displacement", "maximum vertical displacement, mm")]
    return _bogie_figure(
        rows, metrics, "Bogie displacement (cf. the paper's Fig. 23)", directory / "fig23_bogie_displacement.png", 1e3
    )


def _load_figure(
    rows: Rows, locations: Sequence[str], metrics: Sequence[tuple[str, str]], title: str, path: Path
) -> Path:
    fig, axes = plt.subplots(
        len(locations), len(metrics), figsize=(4.6 * len(metrics), 3.6 * len(locations)), dpi=100, squeeze=False
    )
    loads = sorted({r["load"] for r in rows}, key=list(LOAD_STYLES).index)
    for i, location in enumerate(locations):
        for j, (metric, label) in enumerate(metrics):
            ax = axes[i][j]
            for design, colour in DESIGN_COLOURS.items():
                for load in loads:
                    label = f"{LABELS[design]}, {load}"
                    style = LOAD_STYLES[load]
                    draw(
                        ax,
                        rows,
                        location,
                        metric,
                        style,
                        design=design,
                        load=load,
                        marker=".",
                        color=colour,
                        label=label,
                    )
            if metric == "sperling_vertical":
                _grade_bands(ax)
            ax.set_title(f"{location}: {label}", fontsize=9)
            ax.set_xlabel("speed, m/s")
            ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=6)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def fig24(rows: Rows, directory: Path) -> Path:
    metrics = [
        ("sperling_vertical", "W"),
        ("rms_vertical_acceleration", "RMS, m/s^2"),
        ("peak_vertical_acceleration", "peak, m/s^2"),
    ]
    return _load_figure(
        rows,
        [body_centre(rows)],
        metrics,
        "Car body under varying loads (cf. the paper's Fig. 24)",
        directory / "fig24_car_body_loads.png",
    )


def fig25(rows: Rows, directory: Path) -> Path:
    metrics = [("rms_vertical_acceleration", "RMS, m/s^2"), ("peak_vertical_acceleration", "peak, m/s^2")]
    return _load_figure(
        rows,
        [shown_bogies(rows)[0], shown_bogies(rows)[-1]],
        metrics,
        "Bogies 1 and 8 under varying loads (cf. the paper's Fig. 25)",
        directory / "fig25_bogie_loads.png",
    )


def all_figures(rows: Rows, directory: Path) -> list[Path]:
    return [f(rows, directory) for f in (fig21, fig22, fig23, fig24, fig25)]


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
