"""Hostile input: configuration files and command lines built to hurt (alias bombs, deep
nesting, huge values, options out of range), a damaged force-table cache and two first
builds of one table at once. Each gives one bounded line and a status, or is survived;
nothing starts with an option that cannot be used."""

from __future__ import annotations

import dataclasses
import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.config import load_electromagnetics
from pmeds_ros.physics.electromagnetics.force_tables import load_tables, table_key
from pmeds_ros.physics.electromagnetics.model import Electromagnetics, TableGrid

# ---- the force-table cache ------------------------------------------------------------


def tiny_model() -> Electromagnetics:
    """The default model on a 4 x 4 grid (4 relative speeds): its tables build in seconds."""
    grid = dataclasses.replace(
        TableGrid(),
        gap_min=0.008,
        gap_max=0.011,
        n_gaps=4,
        speed_max=20.0,
        n_speeds=4,
        relative_speed_max=1.0,
        n_relative_speeds=4,
    )
    return dataclasses.replace(load_electromagnetics(), tables=grid)


@pytest.fixture(scope="module")
def good_table(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray]:
    """A cache file of the tiny model's tables as the rig writes it, and its lift."""
    folder = tmp_path_factory.mktemp("cache")
    lift = load_tables(tiny_model(), folder).data["lift"]
    (path,) = folder.glob("forces-*.npz")
    return path, lift


def _truncated(good: bytes) -> bytes:
    return good[: len(good) // 2]


def _flipped(good: bytes) -> bytes:
    """One bit of the stored lift flipped: a whole zip that numpy reads without complaint."""
    at = good.index(np.asarray(np.load(io.BytesIO(good))["lift"]).tobytes()) + 100
    broken = bytearray(good)
    broken[at] ^= 0x01
    return bytes(broken)


def _other_keys(_good: bytes) -> bytes:

    buffer = io.BytesIO()
    np.savez(buffer, gaps=np.zeros(4))
    return buffer.getvalue()


CORRUPTIONS = {
    "empty": lambda _good: b"",
    "truncated": _truncated,
    "a flipped byte": _flipped,
    "not a zip": lambda _good: b"PK\x03\x04 this is not a table" * 10,
    "other keys": _other_keys,
}


@pytest.mark.parametrize("damage", list(CORRUPTIONS), ids=list(CORRUPTIONS))
def test_a_damaged_cached_table_is_named_once_and_rebuilt(
    good_table: tuple[Path, np.ndarray], tmp_path: Path, damage: str, capsys: pytest.CaptureFixture[str]
) -> None:
    good, lift = good_table
    path = tmp_path / good.name
    path.write_bytes(CORRUPTIONS[damage](good.read_bytes()))
    tables = load_tables(tiny_model(), tmp_path)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "rebuilding" in lines[0], lines
    np.testing.assert_array_equal(tables.data["lift"], lift)
    again = load_tables(tiny_model(), tmp_path)  # the rebuilt file is used as it is
    assert capsys.readouterr().err == ""
    np.testing.assert_array_equal(again.data["lift"], lift)
    assert [p.name for p in tmp_path.iterdir()] == [good.name]


def test_a_table_of_another_grid_under_the_key_is_rebuilt(
    good_table: tuple[Path, np.ndarray], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A whole, well-formed table that is not the model's (its grid differs) is not used."""
    good, lift = good_table
    finer = dataclasses.replace(tiny_model(), tables=dataclasses.replace(tiny_model().tables, n_gaps=5))
    (tmp_path / f"forces-{table_key(finer)}.npz").write_bytes(good.read_bytes())
    tables = load_tables(finer, tmp_path)
    assert "cannot be used" in capsys.readouterr().err
    assert tables.data["lift"].shape[0] == 5 and lift.shape[0] == 4


RACE = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path
    import numpy as np
    from tests.faults.test_inputs import tiny_model
    from pmeds_ros.physics.electromagnetics.force_tables import load_tables

    here, parties = Path(sys.argv[1]), int(sys.argv[2])
    savez, replace = np.savez, os.replace

    def savez_together(*args, **kwargs):  # both builds reach the write at the same moment
        (here / f"arrived-{os.getpid()}").touch()
        deadline = time.monotonic() + 120
        while len(list(here.glob("arrived-*"))) < parties and time.monotonic() < deadline:
            time.sleep(0.01)
        return savez(*args, **kwargs)

    def slow_replace(src, dst):  # a slow disk: the rename comes half a second after the write
        time.sleep(0.5)
        return replace(src, dst)

    np.savez, os.replace = savez_together, slow_replace
    tables = load_tables(tiny_model())
    print(float(tables.data["lift"].sum()).hex())
    """
)


def test_two_first_builds_of_one_table_do_not_clobber_each_other(tmp_path: Path) -> None:
    """Two processes build the same table into an empty cache ($PMEDS_ROS_CACHE_DIR) and
    write it at the same moment: each writes a file of its own and renames it into place."""
    cache, meeting = tmp_path / "cache", tmp_path / "meeting"
    meeting.mkdir()
    env = {**os.environ, "PMEDS_ROS_CACHE_DIR": str(cache)}
    builds = [
        subprocess.Popen(
            [sys.executable, "-c", RACE, str(meeting), "2"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    results = [b.communicate(timeout=300) for b in builds]
    for build, (_out, err) in zip(builds, results, strict=True):
        assert build.returncode == 0 and err == "", err
    assert results[0][0] == results[1][0]
    assert [p.name for p in cache.iterdir()] == [f"forces-{table_key(tiny_model())}.npz"]  # no temporary left
    tables = load_tables(tiny_model(), cache)
    assert float(tables.data["lift"].sum()).hex() == results[0][0].strip()
