"""`pmeds-ros analyze BAG [BAG ...]`: ride metrics recomputed offline from recorded runs
(the metrics node's code), checked against the live metrics in each bag, with plots and
summary tables."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from pmeds_ros.analysis.plots import plot_gaps_forces, plot_histories, plot_psds
from pmeds_ros.analysis.run_data import compare, load_run, offline_metrics
from pmeds_ros.analysis.tables import Row, write_tables
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.physics.ride.metrics import PointMetrics, grade

TOLERANCE = 1e-9  # relative: offline and live metrics come from the same code and data


HELP = "recompute a bag's ride metrics offline, check them against the live ones, plot and tabulate"
DESCRIPTION = (
    "Read bags with rosbags, recompute every ride metric with the metrics node's code (and check it "
    "equals the live metrics recorded in the bag; exit status 1 if not), write PNG plots (time histories, "
    "acceleration PSDs with the Sperling weighting, gaps and forces) and tables (CSV, JSON, Markdown)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", type=Path, help="bag folders written by `pmeds-ros run` (bags/<name>)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="where the plots and tables go (default: <bag>/analysis for one bag; bags/analysis for several)",
    )
    parser.add_argument("--no-plots", action="store_true", help="tables only")


def rows_of(run_name: str, metrics: dict[str, PointMetrics]) -> list[Row]:
    return [
        {"run": run_name, "location": point, **asdict(m), "grade_vertical": grade(m.sperling_vertical)}
        for point, m in metrics.items()
    ]


def execute(args: argparse.Namespace) -> int:
    all_rows: list[Row] = []
    code = 0
    for bag in args.bags:
        run = load_run(bag)
        offline = offline_metrics(run)
        difference = compare(offline, run.live_metrics)
        verdict = "equal the live metrics" if difference <= TOLERANCE else "DIFFER from the live metrics"
        print(f"{bag}: {len(offline)} points; offline metrics {verdict} (largest relative difference {difference:.1e})")
        if difference > TOLERANCE:
            code = ExitCode.FAILED
        out = (
            args.out if args.out is not None else (bag / "analysis" if len(args.bags) == 1 else bag.parent / "analysis")
        )
        target = out if len(args.bags) == 1 else out / bag.name
        target.mkdir(parents=True, exist_ok=True)
        rows = rows_of(run.name, offline)
        all_rows += rows
        written = write_tables(rows, target / "metrics", f"Ride metrics of {run.name} (offline, from {bag})")
        if not args.no_plots:
            written += [plot_histories(run, target), plot_psds(run, target), plot_gaps_forces(run, target)]
        print("  wrote " + ", ".join(str(p) for p in written))
    if len(args.bags) > 1:
        out = args.out if args.out is not None else args.bags[0].parent / "analysis"
        out.mkdir(parents=True, exist_ok=True)
        for p in write_tables(all_rows, out / "summary", f"Ride metrics of {len(args.bags)} runs"):
            print(f"wrote {p}")
    return code
