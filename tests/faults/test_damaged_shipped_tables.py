"""A shipped force table that cannot be used is named in one warning line, and the cache
(or a build) serves instead: the rig never runs on a damaged shipped table, nor stops."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.physics.electromagnetics import table_cache
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from tests.faults.test_inputs import CORRUPTIONS, tiny_model


@pytest.mark.parametrize("damage", list(CORRUPTIONS), ids=list(CORRUPTIONS))
def test_a_damaged_shipped_table_is_named_once_and_built_instead(
    tmp_path: Path, damage: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    shipped, cache = tmp_path / "shipped", tmp_path / "cache"
    shipped.mkdir()
    monkeypatch.setattr(table_cache, "SHIPPED_TABLES", shipped)
    lift = load_tables(tiny_model(), shipped).data["lift"]  # a good table, as shipped
    path = shipped / table_cache.table_name(tiny_model())
    assert table_cache.load_tables(tiny_model(), cache).data["lift"].tobytes() == lift.tobytes()
    assert not cache.exists()  # the good shipped table served: nothing built
    path.write_bytes(CORRUPTIONS[damage](path.read_bytes()))
    tables = load_tables(tiny_model(), cache)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and f"shipped force table {path} cannot be used" in lines[0], lines
    np.testing.assert_array_equal(tables.data["lift"], lift)
    assert [p.name for p in cache.iterdir()] == [path.name]  # built into the cache
