"""The force tables' on-disk cache: one `forces-<key>.npz` per table key
(`force_tables.table_key`) in the cache folder, `$PMEDS_ROS_CACHE_DIR` or else
~/.cache/pmeds-ros. The tables of the shipped scenarios' models ship with the package
(`resources.SHIPPED_TABLES`, same file names, written by `pmeds-ros tables --ship`): a model
whose key has a shipped file reads it and builds nothing (a shipped file that cannot be used
is named in a warning line like a cached one; the cache, then a build, serve instead).

A stored table is used only if it reads back whole: a file that is empty, truncated or
corrupt (numpy cannot load it, its digest of the arrays does not match, or its grid is
not the model's) is named in one warning line on stderr and rebuilt, never used. A build
writes a temporary file of its own in the cache folder (`tempfile.mkstemp`) and renames it
into place (`os.replace`), so two first builds of one table (a sweep's workers on a fresh
cache) never write the same file, and a reader never sees half a file.

This module is left out of the tables' key (`force_tables._source_hash`): how a table is
stored does not change what it holds, so a change here does not rebuild every table.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics import force_tables
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.resources import SHIPPED_TABLES

DIGEST = "_digest"  # the entry holding the sha256 of every other entry (name, dtype, shape, bytes)


def default_cache_dir() -> Path:
    """$PMEDS_ROS_CACHE_DIR, else ~/.cache/pmeds-ros."""
    env = os.environ.get("PMEDS_ROS_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "pmeds-ros"


def table_name(model: Electromagnetics) -> str:
    """The file name of `model`'s tables, in the cache and among the shipped ones."""
    return f"forces-{force_tables.table_key(model)}.npz"


def table_path(model: Electromagnetics, cache_dir: Path | None = None) -> Path:
    """The cache file of `model`'s tables (it may not exist)."""
    return (cache_dir or default_cache_dir()) / table_name(model)


def shipped_path(model: Electromagnetics) -> Path:
    """The shipped file of `model`'s tables (it exists only for the shipped scenarios' models
    of this code: `pmeds_ros/tables.py`)."""
    return SHIPPED_TABLES / table_name(model)


def digest(data: dict[str, FloatArray]) -> str:
    """sha256 (hex) of the arrays of `data` but `DIGEST`: names, dtypes, shapes and bytes."""
    h = hashlib.sha256()
    for name in sorted(data):
        if name == DIGEST:
            continue
        value = np.ascontiguousarray(data[name])
        h.update(f"{name}:{value.dtype.str}:{value.shape}:".encode())
        h.update(value.tobytes())
    return h.hexdigest()


def read_table(path: Path, model: Electromagnetics) -> force_tables.ForceTables:
    """The tables stored at `path`; ValueError (its reason, one line) if the file cannot
    be used: unreadable, truncated, corrupt, without a matching digest or of another grid."""
    try:
        with np.load(path, allow_pickle=False) as stored:
            data: dict[str, FloatArray] = {name: stored[name] for name in stored.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ValueError(f"numpy cannot load it ({type(exc).__name__}: {str(exc)[:120]})") from None
    if DIGEST not in data:
        raise ValueError("it has no digest of its arrays")
    if str(data.pop(DIGEST)) != digest(data):
        raise ValueError("its arrays do not match their digest")
    grid = model.tables
    for name, size in (("gaps", grid.n_gaps), ("speeds", grid.n_speeds), ("relative_speeds", grid.n_relative_speeds)):
        if name not in data or data[name].shape != (size,):
            raise ValueError(f"its {name} are not the model's grid of {size}")
    try:
        return force_tables.ForceTables(data)
    except (KeyError, ValueError, IndexError) as exc:
        raise ValueError(f"its arrays do not make tables ({type(exc).__name__}: {str(exc)[:120]})") from None


def write_table(path: Path, data: dict[str, FloatArray]) -> None:
    """Store `data` (with its digest) at `path`: written to a temporary file of this
    process's own in the same folder, then renamed over `path` (atomic)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as file:
            np.savez(file, **data, **{DIGEST: np.array(digest(data))})  # type: ignore[arg-type]
        os.chmod(tmp, 0o644)  # mkstemp makes it private; a cache file is readable like any other
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_tables(
    model: Electromagnetics,
    cache_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> force_tables.ForceTables:
    """The tables for `model`: the shipped file of its key, else the cache's, else built
    (`progress(done, total)` as `force_tables.build_tables`: called only by a build) and
    stored in the cache (an unusable file is named in one warning line and replaced)."""
    shipped = shipped_path(model)
    if shipped.exists():
        try:
            return read_table(shipped, model)
        except ValueError as exc:
            print(f"pmeds-ros: warning: shipped force table {shipped} cannot be used: {exc}", file=sys.stderr)
    path = table_path(model, cache_dir)
    if path.exists():
        try:
            return read_table(path, model)
        except ValueError as exc:
            print(f"pmeds-ros: warning: force table {path} cannot be used: {exc}; rebuilding it", file=sys.stderr)
    data = force_tables.build_tables(model, progress)
    try:
        write_table(path, data)
    except OSError as exc:  # a read-only or full cache: the tables serve this process alone
        print(
            f"pmeds-ros: warning: force table not cached, {path.parent}: {exc.strerror or exc}; "
            "each process builds its own (set PMEDS_ROS_CACHE_DIR to a folder that can be written)",
            file=sys.stderr,
        )
    return force_tables.ForceTables(data)
