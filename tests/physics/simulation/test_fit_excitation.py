"""The one fitted number (`track.scale`, the irregularity's amplitude, to the seed's
Fig. 17 body peak) and the run that reports the others as predictions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.fit_excitation import FITTED, SEED_FIG17, fit_excitation, with_scale
from pmeds_ros.physics.track.irregularity import ExcitationSource, TrackSpec
from tests.conftest import cli

SPEC = TrackSpec(vertical="german_low_vertical", lateral="german_low_lateral", cross_level="german_low_cross_level")


def test_the_scale_multiplies_every_direction_exactly() -> None:
    units, sides = np.array([0.0, -3.0]), np.array([0.6, -0.6])
    one = ExcitationSource(SPEC, 80.0, 0.001, units, 3, sides).rows(0, 3000)
    two = ExcitationSource(dataclasses.replace(SPEC, scale=2.0), 80.0, 0.001, units, 3, sides).rows(0, 3000)
    for field in ("vertical", "vertical_velocity", "lateral", "lateral_velocity"):
        np.testing.assert_allclose(getattr(two, field), 2.0 * getattr(one, field), rtol=1e-15, atol=0.0)


def test_the_fit_reaches_the_seeds_body_peak() -> None:
    scenario = load_scenario(CONFIG_DIR / "single_unit.yaml", ["run.duration=20"])[0]
    tables = load_tables(scenario.electromagnetics)
    fit = fit_excitation(scenario, tables)
    point, metric = FITTED
    assert getattr(fit.metrics[point], metric) == pytest.approx(SEED_FIG17[FITTED], rel=2e-3)
    # the same scale, run again, gives the same peak (the fit is the run, not an estimate)
    again = load_scenario(CONFIG_DIR / "single_unit.yaml", ["run.duration=20", f"track.scale={fit.scale!r}"])[0]
    assert again == with_scale(scenario, fit.scale)
    assert fit.scale != 1.0 and fit.iterations <= 8


@pytest.mark.graph
def test_run_fit_excitation_reports_the_others_as_predictions(tmp_path: Path) -> None:
    result = cli("run", "run.duration=20", "--fit-excitation", "--bag-dir", str(tmp_path), "--name", "fit", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "fitted track.scale = " in result.stdout
    lines = [line for line in result.stdout.splitlines() if "rig/seed" in line]
    assert len(lines) == 4 and sum("(fitted)" in line for line in lines) == 1
    fitted = next(line for line in lines if "(fitted)" in line)
    assert "rig/seed  1.00" in fitted  # the graph reproduces the monolithic fit
    refused = cli("run", str(CONFIG_DIR / "vehicle.yaml"), "--fit-excitation", "--bag-dir", str(tmp_path))
    assert refused.returncode != 0 and "single-unit" in refused.stdout + refused.stderr
