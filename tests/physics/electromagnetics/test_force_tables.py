"""Tabulated forces against the model, the on-disk cache and range checks."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.physics.electromagnetics.end_damping import damping_coefficient, end_damping_force
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, OutOfTableError, load_tables, table_key
from pmeds_ros.physics.electromagnetics.levitation import track_force_map, track_forces
from pmeds_ros.physics.electromagnetics.model import Electromagnetics, TableGrid

pytestmark = pytest.mark.slow  # long computations: outside the quick tier


@pytest.fixture(scope="module")
def small_model(model: Electromagnetics) -> Electromagnetics:
    """The default model with the default speed axis and node spacings but a narrow range
    of gaps and relative speeds, so the error measured is the default table's."""
    default = TableGrid()
    dg = (default.gap_max - default.gap_min) / (default.n_gaps - 1)
    du = default.relative_speed_max / (default.n_relative_speeds - 1)
    grid = dataclasses.replace(
        default, gap_min=0.008, gap_max=0.008 + 6 * dg, n_gaps=7, relative_speed_max=15 * du, n_relative_speeds=16
    )
    return dataclasses.replace(model, tables=grid)


@pytest.fixture(scope="module")
def tables(small_model: Electromagnetics, tmp_path_factory: pytest.TempPathFactory) -> ForceTables:
    return load_tables(small_model, tmp_path_factory.mktemp("cache"))


def test_table_error_against_the_model(small_model: Electromagnetics, tables: ForceTables) -> None:
    rng = np.random.default_rng(7)
    n = 6
    gaps = rng.uniform(tables.gaps[0], tables.gaps[-1], n)
    speeds = np.concatenate([rng.uniform(0.0, 20.0, n // 2), rng.uniform(20.0, tables.speeds[-1], n - n // 2)])
    rel = rng.uniform(-tables.relative_speeds[-1], tables.relative_speeds[-1], n)
    f = tables.evaluate(gaps, speeds, rel)
    plate = small_model.track.plate()
    assert small_model.damping_plates is not None
    for i in range(n):
        exact = track_forces(small_model.array, plate, gaps[i], speeds[i])
        assert f.lift[i] == pytest.approx(exact.lift, rel=1e-5, abs=0.01)
        assert f.drag[i] == pytest.approx(exact.drag, rel=1e-5, abs=0.01)
        m = track_force_map(small_model.array, plate, np.array([gaps[i]]), np.array([speeds[i]]))
        assert f.lift_dgap[i] == pytest.approx(m["lift_dgap"][0, 0], rel=1e-4, abs=1.0)
        assert f.lift_dspeed[i] == pytest.approx(m["lift_dspeed"][0, 0], rel=1e-3, abs=1.0)
        assert f.drag_dspeed[i] == pytest.approx(m["drag_dspeed"][0, 0], rel=1e-3, abs=1.0)
        assert f.damping[i] == pytest.approx(
            end_damping_force(small_model.array, small_model.damping_plates, rel[i]), rel=1e-5
        )
    c = damping_coefficient(small_model.array, small_model.damping_plates)
    near_rest = tables.evaluate(np.array([0.01]), np.array([5.0]), np.array([0.0]))
    assert -near_rest.damping_drelative_speed[0] == pytest.approx(c, rel=1e-6)


def test_fast_path_equals_general_path(tables: ForceTables) -> None:
    gaps = np.linspace(0.0085, 0.0135, 48)
    rel = np.linspace(-0.9, 0.9, 48)
    a = tables.evaluate(gaps, 7.3, rel)
    b = tables.evaluate(gaps, np.full(48, 7.3), rel)
    for name in ("lift", "lift_dgap", "lift_dspeed", "drag", "drag_dgap", "drag_dspeed", "lateral_damping", "damping"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=1e-9)


def test_out_of_range_is_an_error(tables: ForceTables) -> None:
    with pytest.raises(OutOfTableError, match="gap outside"):
        tables.evaluate(np.array([0.001]), 5.0, np.array([0.0]))
    with pytest.raises(OutOfTableError, match="speed outside"):
        tables.evaluate(np.array([0.01]), 500.0, np.array([0.0]))
    with pytest.raises(OutOfTableError, match="relative speed outside"):
        tables.evaluate(np.array([0.01]), 5.0, np.array([40.0]))


def test_cache_is_keyed_by_the_parameters(small_model: Electromagnetics, tmp_path: Path) -> None:
    first = load_tables(small_model, tmp_path)
    files = list(tmp_path.glob("forces-*.npz"))
    assert len(files) == 1 and table_key(small_model) in files[0].name
    again = load_tables(small_model, tmp_path)  # read back, not rebuilt
    np.testing.assert_array_equal(first.data["lift"], again.data["lift"])
    hotter = dataclasses.replace(small_model, track=dataclasses.replace(small_model.track, temperature=60.0))
    assert table_key(hotter) != table_key(small_model)
    warm = load_tables(hotter, tmp_path)
    assert len(list(tmp_path.glob("forces-*.npz"))) == 2
    assert warm.data["lift"][3, 5] < first.data["lift"][3, 5]  # hotter plate: lower conductivity, less lift here
