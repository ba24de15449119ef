"""`pmeds-ros design` as a user runs it, and the block-count choice it documents."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np
import pytest

from pmeds_ros.config import load_electromagnetics
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.heave_dynamics import heave_damping_limit, heave_nodes
from pmeds_ros.physics.electromagnetics.levitation import track_forces
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.electromagnetics.sway_dynamics import plate_sway_damping_limit
from tests.conftest import cli, replace_array


def test_default_block_count_is_the_smallest_meeting_the_design_load(model: Electromagnetics) -> None:
    def capacity(n: int) -> float:
        a = replace_array(model.array, n_blocks=n)
        return track_forces(a, model.track.plate(), model.design_gap, model.design_speed).lift / STANDARD_GRAVITY

    n = model.array.n_blocks
    assert capacity(n) >= model.design_load > capacity(n - 1)


@pytest.mark.slow
def test_design_command_writes_plots_tables_and_summary(tmp_path: Path) -> None:
    out = tmp_path / "design"
    result = cli("design", "--only", "blocks", "--out", str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "smallest block count reaching 2000 kg" in result.stdout
    assert "small-speed damping coefficient" in result.stdout
    png = (out / "block_count.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    rows = list(csv.reader((out / "block_count.csv").open()))
    assert rows[0][0] == "blocks per array" and len(rows) == 1 + 14
    capacities = [float(r[1]) for r in rows[1:]]
    assert all(b > a for a, b in itertools.pairwise(capacities))
    assert "## Key numbers" in (out / "summary.md").read_text()


@pytest.mark.slow
def test_bad_config_is_one_clear_error_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "em.yaml"
    bad.write_text("array: {n_blocks: 6}\n")
    result = cli("design", "--config", str(bad), "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert f"{bad}: array.block_length: Field required" in result.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_design_heave_figure_is_the_heave_damping_against_speed(tmp_path: Path) -> None:
    """`design --only heave`: the figure and table of c_L against speed; the table's values
    are the physics core's at those points (its physics is tested in test_heave_dynamics),
    positive at walking speed and negative at operating speed, as derived there."""
    out = tmp_path / "design"
    result = cli("design", "--only", "heave", "--out", str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "turns negative near" in result.stdout
    assert (out / "heave_damping_vs_speed.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.reader((out / "heave_damping_vs_speed.csv").open()))
    header, table = rows[0], [[float(x) for x in r] for r in rows[1:]]
    model = load_electromagnetics()
    column = header.index(f"gap {model.design_gap * 1e3:g} mm")
    speeds = [r[0] for r in table]
    for speed in (speeds[0], 110.0 if 110.0 in speeds else speeds[-1]):
        row = table[speeds.index(speed)]
        c_lift, _ = heave_damping_limit(model.array, model.track.plate(), model.design_gap, speed)
        assert row[column] == pytest.approx(c_lift, rel=1e-6)
    assert table[0][column] > 0 > table[-1][column]


@pytest.mark.slow
def test_design_sway_figure_is_the_sway_damping_against_speed(tmp_path: Path) -> None:
    """`design --only sway`: the figure and table of c_Y against speed, the physics core's
    values (tested in test_sway_dynamics); negative at operating speed."""
    out = tmp_path / "design"
    result = cli("design", "--only", "sway", "--out", str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "c_Y = " in result.stdout
    assert (out / "sway_damping_vs_speed.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.reader((out / "sway_damping_vs_speed.csv").open()))
    header, table = rows[0], [[float(x) for x in r] for r in rows[1:]]
    model = load_electromagnetics()
    column = header.index(f"gap {model.design_gap * 1e3:g} mm")
    nodes = heave_nodes(model.array, 0.015, model.spectral)
    for row in (table[0], table[-1]):
        c_sway = plate_sway_damping_limit(nodes, model.track.plate(), np.array([model.design_gap]), np.array([row[0]]))
        assert row[column] == pytest.approx(float(c_sway[0, 0]), rel=1e-5)  # the CSV keeps 6 digits
    assert table[-1][column] < 0
