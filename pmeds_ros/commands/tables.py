"""`pmeds-ros tables`: the force tables of the shipped scenarios' models, which ship with the
package (`pmeds_ros/tables.py`): say whether they match the code, or rebuild them."""

from __future__ import annotations

import argparse

from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.physics.electromagnetics import table_cache
from pmeds_ros.resources import SHIPPED_TABLES

HELP = "check the shipped force tables against the code, or rebuild them (--ship)"
DESCRIPTION = (
    "The magnet-plate force tables of the shipped scenarios' electromagnetics models ship with the package, so "
    "a first run builds nothing. They are keyed by the model and the electromagnetics code: after a change to "
    f"that code they are stale, and `pmeds-ros tables --ship` rebuilds them (about a minute per model) into "
    f"{SHIPPED_TABLES}, to be committed. Without --ship: say whether they are current (exit 1 if not) and where "
    "the cache of other models' tables is."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ship", action="store_true", help="rebuild the shipped tables from the current code (and drop stale ones)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def execute(args: argparse.Namespace) -> int:
    from pmeds_ros.tables import ship, shipped_state

    if args.ship:
        for path in ship(quiet=args.quiet):
            print(f"wrote {path}")
    state = shipped_state()
    print(state.describe())
    print(f"other models' tables are cached in {table_cache.default_cache_dir()} (PMEDS_ROS_CACHE_DIR)")
    return ExitCode.OK if state.current else ExitCode.FAILED
