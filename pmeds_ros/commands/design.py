"""`pmeds-ros design`: run the paper's design studies, write figures, tables and a summary."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TypeVar

from tqdm import tqdm

from pmeds_ros.cluster import add_cluster_arguments, study_client
from pmeds_ros.commands.argument_types import output_folder, path
from pmeds_ros.config import CONFIG_DIR, DEFAULT_ELECTROMAGNETICS, load_electromagnetics, read_yaml, validate
from pmeds_ros.design.figures import plot, write_csv
from pmeds_ros.design.studies import DesignStudies, Study

T = TypeVar("T")

STUDY_GROUPS = ("blocks", "magnet", "plate", "conductivity", "gap", "heave", "sway")
DEFAULT_GRID_FILE = CONFIG_DIR / "design_grid.yaml"


HELP = "reproduce the paper's electromagnetic design studies (Figs 3-13) as PNG plots, CSV tables and a summary"
DESCRIPTION = (
    "Reproduce the paper's design studies: damping force versus magnet size (Figs 3-4), the "
    "levitation-to-damping ratio under the load constraint (Fig 5), damping force versus speed, plate thickness, "
    "conductivity, temperature and gap (Figs 6-13), the lift per block count, and the lift's heave damping "
    "and the lateral force's sway damping against speed. Prints where each optimum lies."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config", type=path, default=DEFAULT_ELECTROMAGNETICS, help="electromagnetics YAML (default: %(default)s)"
    )
    parser.add_argument(
        "--out",
        type=output_folder,
        default=Path("design"),
        help="folder for PNG, CSV and summary.md (default: %(default)s)",
    )
    parser.add_argument(
        "--only",
        choices=STUDY_GROUPS,
        action="append",
        help="run only these study groups (repeatable): blocks = capacity per block count; magnet = Figs 3-5; "
        "plate = Figs 6-8; conductivity = Figs 9-11; gap = Figs 12-13; heave = the lift's heave damping against "
        "speed; sway = the lateral force's sway damping against speed (neither is a seed figure). Default: all",
    )
    parser.add_argument(
        "--grid",
        nargs="?",
        const=DEFAULT_GRID_FILE,
        type=path,
        default=None,
        metavar="GRID.yaml",
        help="instead of the studies: the damping force over plate thickness x gap x speed x temperature on a Dask "
        f"cluster, one task per plate, and Figs 11-13 from it (default grid: {DEFAULT_GRID_FILE.name}); writes "
        "damping_grid.npz",
    )
    add_cluster_arguments(parser, os.cpu_count() or 1)
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _progress(quiet: bool):  # type: ignore[no-untyped-def]
    def wrap(items: Iterable[T], label: str) -> Iterable[T]:
        return items if quiet else tqdm(list(items), desc=label, leave=False, unit="pt")

    return wrap


def run_grid(args: argparse.Namespace) -> int:
    """`design --grid`: the damping grid on the cluster, its figures and damping_grid.npz."""
    import numpy as np

    from pmeds_ros.design.grid import GridSpec, damping_grid, grid_figures

    model = load_electromagnetics(args.config)
    spec = validate(GridSpec, read_yaml(args.grid), str(args.grid))
    n_tasks = len(spec.thicknesses) * len(spec.temperatures)
    start = time.perf_counter()
    try:
        with study_client(args) as (client, where):
            print(f"design grid {args.grid}: {n_tasks} plates on {where}", flush=True)
            result = damping_grid(model.array, spec, client, model.spectral)
    except (OSError, TimeoutError, ValueError) as exc:
        print(f"pmeds-ros design: Dask cluster: {exc}")
        return 1
    wall = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    np.savez(
        args.out / "damping_grid.npz",
        force=result.force,
        thicknesses=np.array(spec.thicknesses),
        gaps=np.array(spec.gaps),
        speeds=np.array(spec.speeds),
        temperatures=np.array(spec.temperatures),
        conductivities=result.conductivities,
    )
    lines = [f"# Damping force on a design grid ({args.grid.name})", "", f"{result.force.size} points, {wall:.0f} s"]
    for study in grid_figures(result):
        png = plot(study, args.out)
        write_csv(study, args.out)
        lines += ["", f"## {study.title}", "", f"![{study.name}]({png.name})", ""] + [f"- {f}" for f in study.findings]
        for f in study.findings:
            print(f"  {f}")
    (args.out / "grid_summary.md").write_text("\n".join(lines) + "\n")
    print(f"wrote damping_grid.npz, 3 figures and grid_summary.md to {args.out}/: {n_tasks} plates in {wall:.0f} s")
    return 0


def execute(args: argparse.Namespace) -> int:
    if args.grid is not None:
        return run_grid(args)
    model = load_electromagnetics(args.config)
    studies = DesignStudies(model, progress=_progress(args.quiet))
    groups = args.only or list(STUDY_GROUPS)
    start = time.perf_counter()
    results: list[Study] = []
    if "blocks" in groups:
        results.append(studies.block_count())
    if "magnet" in groups:
        results.extend(studies.magnet_dimensions())
    if "plate" in groups:
        results.extend(studies.plate_thickness())
    if "conductivity" in groups:
        results.extend(studies.conductivity())
    if "gap" in groups:
        results.extend(studies.gap())
    if "heave" in groups:
        results.append(studies.heave_damping())
    if "sway" in groups:
        results.append(studies.sway_damping())
    key = studies.key_numbers()
    args.out.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Design studies (seed Fu et al. 2025, Section 3)",
        "",
        f"Configuration: `{args.config}`",
        "",
        "## Key numbers",
        "",
    ]
    lines += [f"- {k}" for k in key]
    print("Key numbers:")
    for k in key:
        print(f"  {k}")
    for study in results:
        png = plot(study, args.out)
        write_csv(study, args.out)
        lines += ["", f"## {study.title}", "", f"![{study.name}]({png.name})", ""]
        lines += [f"- {f}" for f in study.findings]
        if study.findings:
            print(f"{study.name}:")
            for f in study.findings:
                print(f"  {f}")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {len(results)} figures, tables and summary.md to {args.out}/ in {time.perf_counter() - start:.0f} s")
    return 0
