"""`pmeds-ros analyze` on real bags: offline metrics equal the live ones, plots and tables,
thinned bags, the preflight size estimate, and a folder that is not a bag."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from pmeds_ros.analysis.run_data import compare, load_run, offline_metrics
from pmeds_ros.bagio import bag_problem, bag_thinning
from pmeds_ros.config import CONFIG_DIR
from pmeds_ros.preflight import bag_bytes
from tests.conftest import cli

pytestmark = pytest.mark.graph  # real node processes: the slow tier

CAR = CONFIG_DIR / "vehicle.yaml"


def test_offline_metrics_equal_the_live_ones(car_bag: Path) -> None:
    run = load_run(car_bag)
    offline = offline_metrics(run)
    assert len(offline) == 59 and set(offline) == set(run.live_metrics)
    assert compare(offline, run.live_metrics) == 0.0  # same code, same data: bit for bit
    changed = {p: dict(m) for p, m in run.live_metrics.items()}
    changed["bogie1"]["rms_vertical_acceleration"] *= 1.001
    assert compare(offline, changed) == pytest.approx(0.001, rel=1e-3)  # and a difference is seen


def test_analyze_command_writes_plots_and_tables(car_bag: Path, tmp_path: Path) -> None:
    result = cli("analyze", str(car_bag), "--out", str(tmp_path))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "offline metrics equal the live metrics" in result.stdout
    for name in ("metrics.csv", "metrics.json", "metrics.md", "histories.png", "psd.png", "gaps_forces.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    with (tmp_path / "metrics.csv").open() as f:
        rows = {r["location"]: r for r in csv.DictReader(f)}
    live = load_run(car_bag).live_metrics
    assert float(rows["body_centre"]["sperling_vertical"]) == live["body_centre"]["sperling_vertical"]


def test_a_thinned_bag_says_so_and_analyze_reports_the_live_metrics(car_bag: Path, tmp_path: Path) -> None:
    """run --thin-state 10: one vehicle_state block in 10 is recorded, the bag is complete
    and says what was thinned, the live metrics are those of the full run, and analyze
    does not pretend to recompute them."""
    result = cli(
        "run", str(CAR), "run.duration=1.5", "run.settle_time=0.3", "--thin-state", "10",
        "--bag-dir", str(tmp_path), "--name", "thin", "--quiet",
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    bag = tmp_path / "thin"
    assert bag_problem(bag) is None
    assert "first block of every 10" in str(bag_thinning(bag))
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    with Reader(car_bag) as reader:
        full = {c.topic: c.msgcount for c in reader.connections}
    assert full["/pmeds/vehicle_state"] == 151 and counts["/pmeds/vehicle_state"] == 16  # blocks 0, 10, ... 150
    assert counts["/pmeds/magnet_forces"] == full["/pmeds/magnet_forces"]  # the other topics are whole
    assert load_run(bag).live_metrics == load_run(car_bag).live_metrics  # computed from every step, as unthinned
    analysis = cli("analyze", str(bag), "--out", str(tmp_path / "out"))
    assert analysis.returncode == 0, analysis.stdout + analysis.stderr
    assert "THINNED" in analysis.stdout and "cannot be recomputed" in analysis.stdout
    assert (tmp_path / "out" / "histories.png").stat().st_size > 0 and not (tmp_path / "out" / "psd.png").exists()


def test_the_preflight_estimate_of_the_bag_size_is_the_bag_size(car_bag: Path) -> None:
    """What the disk check before a run (preflight.bag_bytes) expects against the bag written."""
    run = load_run(car_bag)
    written = sum(f.stat().st_size for f in car_bag.iterdir())
    expected = bag_bytes(run.scenario, run.vehicle.n_dof, run.vehicle.n_units)
    assert expected == pytest.approx(written, rel=0.1), (expected, written)


def test_analyze_refuses_a_folder_that_is_not_a_bag(tmp_path: Path) -> None:
    result = cli("analyze", str(tmp_path))
    assert result.returncode != 0 and "not a rosbag2 bag" in result.stdout + result.stderr


def test_the_unit_share_summary_and_analysis_show_its_bogie(tmp_path: Path) -> None:
    """The unit share's points by role (car body, bogie, magnet unit): `run` prints its
    bogie, `analyze` plots it and its offline metrics equal the live ones."""
    result = cli(
        "run", str(CONFIG_DIR / "unit_share.yaml"), "run.duration=2", "run.settle_time=0.5",
        "--bag-dir", str(tmp_path), "--name", "share", "--quiet",
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    locations = [line.split()[0] for line in result.stdout.splitlines() if line[:1].isalpha()]
    start = locations.index("location")
    assert locations[start + 1 : start + 4] == ["body", "bogie", "magnet"]
    run = load_run(tmp_path / "share")
    assert list(run.points) == ["body", "bogie", "magnet"] and set(run.psd) == set(run.points)
    assert run.points["bogie"].vertical_acceleration.size > 0 and run.units == ("unit",)
    analysis = cli("analyze", str(tmp_path / "share"), "--out", str(tmp_path / "out"))
    assert analysis.returncode == 0, analysis.stdout + analysis.stderr
    assert "offline metrics equal the live metrics" in analysis.stdout
    for name in ("histories.png", "psd.png", "gaps_forces.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
