"""The damping force on a design grid on Dask: every grid point of the
cluster's result equals the scalar force function of the physics core at that point, and
the grid's 22 degC, 6 mm slice equals the seed-figure study's map (Figs 12-13); the CLI
writes the grid and its figures."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from distributed import Client, LocalCluster

from pmeds_ros.config import load_electromagnetics
from pmeds_ros.design.grid import GridSpec, damping_grid
from pmeds_ros.design.studies import RECOMMENDED_THICKNESS, TABLE2_PLATES, DesignStudies
from pmeds_ros.physics.constants import REFERENCE_TEMPERATURE
from pmeds_ros.physics.electromagnetics.conductor import Plate
from pmeds_ros.physics.electromagnetics.end_damping import end_nodes
from pmeds_ros.physics.electromagnetics.plate_forces import plate_forces
from tests.conftest import cli

pytestmark = pytest.mark.graph  # real processes (a Dask cluster of worker processes): the slow tier

SPEC = GridSpec(
    thicknesses=[0.004, RECOMMENDED_THICKNESS],
    gaps=[0.002, 0.005, 0.011],
    speeds=[0.5, 5.0, 12.0],
    temperatures=[REFERENCE_TEMPERATURE, 90.0],
)


def test_the_grid_on_a_local_cluster_is_the_physics_cores_force_at_every_point() -> None:
    model = load_electromagnetics()
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        result = damping_grid(model.array, SPEC, client, model.spectral)
    assert result.force.shape == (2, 3, 3, 2)
    for i, thickness in enumerate(SPEC.thicknesses):
        plates = dataclasses.replace(TABLE2_PLATES, thickness=thickness)
        nodes = end_nodes(model.array, min(SPEC.gaps), plates.end_signs(), model.spectral)
        for l, sigma in enumerate(result.conductivities):
            for j, gap in enumerate(SPEC.gaps):
                for k, speed in enumerate(SPEC.speeds):
                    want = plate_forces(nodes, Plate(thickness=thickness, conductivity=sigma), gap, speed)[1]
                    assert result.force[i, j, k, l] == pytest.approx(want, rel=1e-10), (i, j, k, l)
    # thicker plate, hotter plate: the seed's trends hold on the grid at 5 m/s, 5 mm
    assert result.force[1, 1, 1, 0] > result.force[0, 1, 1, 0] and result.force[1, 1, 1, 1] < result.force[1, 1, 1, 0]
    # the 6 mm, 22 degC slice is the Figs 12-13 study's map (its own gap and speed grid)
    fig13 = DesignStudies(model).gap()[1]
    assert fig13.z is not None and fig13.y is not None
    compared = 0
    for j, gap in enumerate(SPEC.gaps):
        for k, speed in enumerate(SPEC.speeds[:2]):
            jj, kk = int(np.argmin(np.abs(fig13.y - gap * 1e3))), int(np.argmin(np.abs(fig13.x - speed)))
            if abs(fig13.y[jj] - gap * 1e3) < 1e-9 and abs(fig13.x[kk] - speed) < 1e-9:
                assert result.force[1, j, k, 0] == pytest.approx(fig13.z[jj, kk], rel=1e-9)
                compared += 1
    assert compared == 3  # 2, 5 and 11 mm at 5 m/s


def test_design_grid_cli_writes_the_grid_and_figures(tmp_path: Path) -> None:
    grid = tmp_path / "grid.yaml"
    grid.write_text(yaml.safe_dump(dataclasses.asdict(SPEC)))
    result = cli("design", "--grid", str(grid), "--workers", "2", "--out", str(tmp_path / "out"), "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "4 plates on an embedded local cluster of 2 workers" in result.stdout
    with np.load(tmp_path / "out" / "damping_grid.npz") as data:
        assert data["force"].shape == (2, 3, 3, 2) and list(data["gaps"]) == SPEC.gaps
    for name in ("grid_fig11_temperature", "grid_fig12_gap", "grid_fig13_gap_speed"):
        assert (tmp_path / "out" / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    bad = cli("design", "--grid", str(grid), "--scheduler", "tcp://a", "--scheduler-file", "f", "--out", str(tmp_path))
    assert bad.returncode == 1 and "give --scheduler or --scheduler-file, not both" in bad.stdout
