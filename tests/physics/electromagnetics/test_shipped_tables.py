"""The force tables that ship with the package (`pmeds_ros/tables.py`): they match the
current electromagnetics code and the shipped scenarios, a shipped model reads them and
builds nothing, each equals a fresh build to the bit, and a build stays within its memory."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.benchmarks.first_run import BUILD_MEMORY
from pmeds_ros.physics.electromagnetics import table_cache
from pmeds_ros.physics.electromagnetics.force_tables import table_key
from pmeds_ros.resources import SHIPPED_TABLES, SWEEP
from pmeds_ros.tables import BUILT_WITH, blas_signature, load_tables_shown, shipped_models, shipped_state
from tests.faults.test_inputs import tiny_model

REBUILD = "pmeds-ros tables --ship"  # the command each failure names
ROOT = Path(__file__).parents[3]  # the checkout: a build process imports its code


def test_the_shipped_tables_match_the_electromagnetics_code_and_the_shipped_scenarios() -> None:
    """A change to the electromagnetics code changes every key: the shipped files are then
    stale and this fails, naming the command that rebuilds them."""
    state = shipped_state()
    assert state.current, state.describe()
    assert REBUILD in shipped_state(Path("/nonexistent")).describe()


def test_the_shipped_scenarios_resolve_to_the_shipped_models() -> None:
    """Every shipped scenario and study case resolves to a model with a shipped table (one
    today: they all reference config/electromagnetics.yaml; `vehicle.damped` does not enter it)."""
    models = shipped_models()
    assert models and all(table_key(m) == key for key, m in models.items())
    assert {p.name for p in SHIPPED_TABLES.glob("forces-*.npz")} == {f"forces-{k}.npz" for k in models}


def test_a_shipped_model_reads_its_shipped_table_and_builds_nothing(tmp_path: Path) -> None:
    built: list[tuple[int, int]] = []
    for key, model in shipped_models().items():
        tables = table_cache.load_tables(model, tmp_path, progress=lambda done, total: built.append((done, total)))
        shipped = table_cache.read_table(SHIPPED_TABLES / f"forces-{key}.npz", model)
        for name, value in shipped.data.items():
            np.testing.assert_array_equal(tables.data[name], value, err_msg=name)
    assert built == [] and list(tmp_path.iterdir()) == []  # no build, nothing written to the cache


def test_a_build_shows_one_updating_line_and_quiet_shows_none(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    name = table_cache.table_name(tiny_model())
    load_tables_shown(tiny_model(), cache_dir=tmp_path / "a")
    out = capsys.readouterr().out
    head = f"building force tables {name} (first use of this model, cached in {tmp_path / 'a'})"
    steps = out.split("\r")[1:]
    assert steps[0] == f"{head}:   0 %" and steps[-1].startswith(f"{head}: done in ") and out.endswith(" s\n"), out
    assert out.count("\n") == 1  # one line, updated in place
    load_tables_shown(tiny_model(), cache_dir=tmp_path / "a")  # cached: nothing to say
    load_tables_shown(tiny_model(), quiet=True, cache_dir=tmp_path / "b")  # a build, quiet
    assert capsys.readouterr().out == "" and (tmp_path / "b" / name).exists()


def test_the_shipped_study_prepares_its_tables_without_a_build(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """`pmeds-ros sweep` loads every case's tables before the cases start (a build would show
    its progress there): the shipped study's are shipped, so nothing is built or printed."""
    from pmeds_ros.analysis.sweep import load_sweep, prepare_tables, sweep_runs

    monkeypatch.setenv("PMEDS_ROS_CACHE_DIR", str(tmp_path))
    spec, scenario = load_sweep(SWEEP)
    prepare_tables(sweep_runs(spec, scenario))
    assert capsys.readouterr().out == "" and list(tmp_path.iterdir()) == []


# builds a model's tables in a process of its own (never from a file), stores them, prints its peak RSS
# (VmHWM, `status.peak_rss`: ru_maxrss of a child started by a large pytest process carries the parent's peak)
_BUILD = """
import json, sys
import numpy as np
from pmeds_ros.interface.status import peak_rss
from pmeds_ros.physics.electromagnetics.force_tables import build_tables
from pmeds_ros.tables import shipped_models
data = build_tables(shipped_models()[sys.argv[1]])
np.savez(sys.argv[2], **data)
print(json.dumps({"peak_bytes": peak_rss()}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(shipped_models()))
def test_each_shipped_table_equals_a_fresh_build_within_the_memory_goal(key: str, tmp_path: Path) -> None:
    """A fresh build of each shipped model equals its shipped file to the bit where the BLAS is
    the one that built it (`tables.blas_signature`: the products' sums run in the same order;
    elsewhere to 1e-9 relative), and its process peaks below the benchmark's goal (151
    relative speeds at once took 2 GB)."""
    fresh = tmp_path / "fresh.npz"
    done = subprocess.run(
        [sys.executable, "-c", _BUILD, key, str(fresh)], capture_output=True, text=True, check=True, cwd=ROOT
    )
    peak_mb = json.loads(done.stdout.strip().splitlines()[-1])["peak_bytes"] / 1e6
    model = shipped_models()[key]
    shipped = table_cache.read_table(SHIPPED_TABLES / f"forces-{key}.npz", model).data
    same_blas = str(shipped.pop(BUILT_WITH)) == blas_signature()
    with np.load(fresh) as built:
        assert set(built.files) == set(shipped)
        for name in built.files:
            assert built[name].dtype == shipped[name].dtype and built[name].shape == shipped[name].shape, name
            if same_blas:  # the same products in the same order: the same bits
                assert built[name].tobytes() == shipped[name].tobytes(), name
            else:  # another BLAS kernel or thread count splits the sums otherwise (measured: 2e-12 at most)
                scale = float(np.max(np.abs(shipped[name]))) if shipped[name].size else 0.0
                np.testing.assert_allclose(built[name], shipped[name], rtol=1e-9, atol=1e-12 * scale, err_msg=name)
    assert peak_mb <= BUILD_MEMORY, f"the build of forces-{key} peaked at {peak_mb:.0f} MB"
