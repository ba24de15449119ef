"""`pmeds-ros sweep [SWEEP.yaml]`: the seed's study (speed x load x design) through the
node graph, in parallel worker processes, resumable; then the figures (seed Figs 21-25),
a results table and a report."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import yaml
from tqdm import tqdm

from pmeds_ros.analysis.report import write_report
from pmeds_ros.analysis.sweep import collect, execute_sweep, load_sweep, lock_output, sweep_runs
from pmeds_ros.analysis.sweep_figures import all_figures
from pmeds_ros.analysis.tables import write_tables
from pmeds_ros.bagio import read_messages
from pmeds_ros.config import CONFIG_DIR, validate
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import RUN_CONFIG
from pmeds_ros.physics.scenario import Scenario

DEFAULT_SWEEP = CONFIG_DIR / "sweep.yaml"


HELP = "the seed's study: speed x load x design through the graph, in parallel, resumable; figures and report"
DESCRIPTION = (
    "Run every combination of the sweep file through the node graph (each run in its own ROS "
    "domain, --workers at a time; a run whose bag is complete is skipped), then write the seed's figure "
    "families (Figs 21-25) as PNG, a results table and report.md."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep", nargs="?", type=Path, default=DEFAULT_SWEEP, help="sweep YAML (default: %(default)s)")
    parser.add_argument(
        "overrides", nargs="*", metavar="KEY=VALUE", help="change the sweep, e.g. 'speeds=[50, 60]' duration=2"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="runs at the same time, each in its own ROS domain (default: the machine's cores, %(default)s)",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="folder for the bags and the report (default: bags/sweep-<name>)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def execute(args: argparse.Namespace) -> int:
    overrides = list(args.overrides)
    if "=" in str(args.sweep) and not args.sweep.exists():
        overrides.insert(0, str(args.sweep))
        args.sweep = DEFAULT_SWEEP
    spec, scenario = load_sweep(args.sweep, overrides)
    if args.workers < 1:
        raise SystemExit("pmeds-ros sweep: --workers must be >= 1")
    out = args.out if args.out is not None else Path("bags") / f"sweep-{spec.name}"
    runs = sweep_runs(spec, scenario)
    bag_dir = out / "runs"
    try:
        lock = lock_output(out)
    except RuntimeError as exc:
        print(f"pmeds-ros sweep: {exc}")
        return ExitCode.FAILED
    print(f"sweep {spec.name}: {len(runs)} runs of {spec.duration:g} s, {args.workers} at a time -> {out}")
    started = time.perf_counter()
    with tqdm(total=len(runs), unit="run", disable=args.quiet) as bar:

        def progress(name: str, ran: bool) -> None:
            bar.set_postfix_str(f"{name} {'done' if ran else 'complete, skipped'}")
            bar.update(1)

        try:
            ran, skipped = execute_sweep(runs, bag_dir, args.workers, progress)
        except RuntimeError as exc:
            print(f"pmeds-ros sweep: {exc}")
            return ExitCode.FAILED
    wall = time.perf_counter() - started
    rows = collect(runs, bag_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = write_tables(rows, out / "results", f"Sweep {spec.name}: final metrics of every run and point")
    written += all_figures(rows, out)
    config = next(m for _, _, m in read_messages(bag_dir / runs[0].name, [RUN_CONFIG.path]))
    recorded = validate(Scenario, yaml.safe_load(config.scenario), f"{bag_dir / runs[0].name} ({RUN_CONFIG.path})")
    report = write_report(out / "report.md", spec, recorded, rows, written[3:], wall, ran, skipped)
    print(f"{ran} runs made, {skipped} complete from before, {wall:.0f} s wall")
    print(f"report: {report}")
    for p in written:
        print(f"  {p}")
    lock.close()
    return ExitCode.OK
