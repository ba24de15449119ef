"""The force tables as a user meets them: loaded with a progress line when they must be
built, and the shipped tables of the shipped scenarios (checked and rebuilt here).

A model's tables (`physics/electromagnetics/force_tables.py`) are keyed by its parameters
and the electromagnetics code (`force_tables.table_key`). The models that the shipped
scenarios (`resources.SCENARIOS`) and the shipped study (`resources.SWEEP`) resolve to have
their tables shipped in the package (`resources.SHIPPED_TABLES`, one `forces-<key>.npz`
each, about 0.5 MB), so their first run builds nothing. A change to the electromagnetics
code changes every key: the shipped files are then stale, `tests/physics/test_shipped_tables.py`
fails until `pmeds-ros tables --ship` has rebuilt them, and until then a first run builds its
tables (about a minute), showing its progress.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pmeds_ros.physics.electromagnetics import table_cache
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, build_tables, table_key
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.resources import SCENARIOS, SHIPPED_TABLES, SWEEP


def progress_line(model: Electromagnetics, why: str) -> Callable[[int, int], None]:
    """A `build_tables` progress callback that keeps one line on stdout up to date:
    "building force tables forces-<key> (<why>): 40 %", ended with the build's time at 100 %."""
    head = f"building force tables {table_cache.table_name(model)} ({why})"
    started = time.monotonic()

    def show(done: int, total: int) -> None:
        if done < total:
            print(f"\r{head}: {100 * done // total:3d} %", end="", flush=True)
        else:
            print(f"\r{head}: done in {time.monotonic() - started:.0f} s", flush=True)

    return show


def load_tables_shown(model: Electromagnetics, quiet: bool = False, cache_dir: Path | None = None) -> ForceTables:
    """`table_cache.load_tables` with the progress line of a build on stdout (`progress_line`),
    none when `quiet`; a shipped or cached table prints nothing."""
    why = f"first use of this model, cached in {cache_dir or table_cache.default_cache_dir()}"
    return table_cache.load_tables(model, cache_dir, None if quiet else progress_line(model, why))


BUILT_WITH = "built_with"  # the entry of a shipped file naming the BLAS that built it (`blas_signature`)


def blas_signature() -> str:
    """The BLAS that numpy's products run on, as it decides their rounding: library, version,
    kernel architecture and threads (a product's sums are split by threads and kernels, so a
    table built on another is equal only to about 1e-15, not to the bit)."""
    from threadpoolctl import threadpool_info

    pools = [p for p in threadpool_info() if p.get("user_api") == "blas"]
    return "; ".join(
        f"{p.get('internal_api')} {p.get('version')} {p.get('architecture')}, {p.get('num_threads')} threads"
        for p in pools
    )


def shipped_models() -> dict[str, Electromagnetics]:
    """table key -> model, for every electromagnetics model that a shipped scenario or a case
    of the shipped study resolves to (the models whose tables ship)."""
    from pmeds_ros.analysis.sweep import load_sweep, sweep_runs  # Dask: only for this list
    from pmeds_ros.config import load_scenario

    models = [load_scenario(name)[0].electromagnetics for name in SCENARIOS]
    spec, scenario = load_sweep(SWEEP)
    models += [
        load_scenario(run.scenario, list(run.overrides))[0].electromagnetics for run in sweep_runs(spec, scenario)
    ]
    return {table_key(model): model for model in models}


@dataclass(frozen=True)
class ShippedState:
    """How the shipped tables stand against the current code and scenarios."""

    missing: list[str]  # file names of shipped models' tables that are not shipped (stale or never built)
    stale: list[str]  # shipped files that no shipped model's key names (left by older code)

    @property
    def current(self) -> bool:
        return not self.missing and not self.stale

    def describe(self) -> str:
        """One line: what is wrong and the command that rights it (or that all is well)."""
        if self.current:
            return f"shipped force tables are current ({SHIPPED_TABLES})"
        parts = [f"missing {', '.join(self.missing)}"] if self.missing else []
        parts += [f"stale {', '.join(self.stale)}"] if self.stale else []
        return (
            f"shipped force tables in {SHIPPED_TABLES} do not match the electromagnetics code and the shipped "
            f"scenarios ({'; '.join(parts)}): rebuild them with `pmeds-ros tables --ship`"
        )


def shipped_state(folder: Path = SHIPPED_TABLES) -> ShippedState:
    """Which shipped models' tables are missing from `folder`, and which files there are stale."""
    wanted = {f"forces-{key}.npz" for key in shipped_models()}
    present = {path.name for path in folder.glob("forces-*.npz")}
    return ShippedState(missing=sorted(wanted - present), stale=sorted(present - wanted))


def ship(folder: Path = SHIPPED_TABLES, quiet: bool = False) -> list[Path]:
    """Build the tables of every shipped model afresh (never from a cache) into `folder`, each
    with the BLAS that built it (`BUILT_WITH`), and delete the stale files there; the files
    written, one per model."""
    written = []
    for key, model in shipped_models().items():
        path = folder / f"forces-{key}.npz"
        progress = None if quiet else progress_line(model, f"to ship, in {folder}")
        data = build_tables(model, progress)
        data[BUILT_WITH] = np.array(blas_signature())
        table_cache.write_table(path, data)
        written.append(path)
    for stale in shipped_state(folder).stale:
        (folder / stale).unlink()
        if not quiet:
            print(f"removed stale {folder / stale}", file=sys.stderr)
    return written
