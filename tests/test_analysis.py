"""Analysis from bags in real processes: offline metrics equal the live ones, playback
republishes every message in order with its stamps, and a small sweep end to end."""

from __future__ import annotations

import csv
import itertools
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from pmeds_ros.analysis.run_data import compare, load_run, offline_metrics
from pmeds_ros.bagio import bag_problem, bag_thinning
from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.interface.topics import TOPICS
from pmeds_ros.orchestrator import domain_lock
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.preflight import bag_bytes
from tests.conftest import cli

pytestmark = pytest.mark.graph  # real node processes: the slow tier

CAR = CONFIG_DIR / "vehicle.yaml"


@pytest.fixture(scope="module")
def car_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("analysis-bags")
    result = cli("run", str(CAR), "run.duration=1.5", "run.settle_time=0.3", "--bag-dir", str(folder), "--name", "car")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "car"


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


def recorded(bag: Path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = defaultdict(list)
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            out[conn.topic].append(bytes(raw))
    return out


def test_play_republishes_every_message_in_order_with_its_stamps(car_bag: Path) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from pmeds_ros.nodes.base import message_class, qos_profile

    expected = recorded(car_bag)
    with domain_lock(None) as domain:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain)
        node = Node("play_collector", context=context)
        received: dict[str, list[bytes]] = defaultdict(list)
        for t in TOPICS:
            if t.path in expected:
                node.create_subscription(
                    message_class(t.type),
                    t.path,
                    lambda data, topic=t.path: received[topic].append(bytes(data)),
                    qos_profile(t.qos),
                    raw=True,
                )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        play = subprocess.Popen(
            [sys.executable, "-m", "pmeds_ros.cli", "play", str(car_bag), "--rate", "0", "--domain-id", str(domain),
             "--wait-for-subscribers", "1"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 180
            total = sum(len(v) for v in expected.values())
            while sum(len(v) for v in received.values()) < total and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            out, err = play.communicate(timeout=60)
        finally:
            if play.poll() is None:
                play.kill()
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)
    assert play.returncode == 0, out + err
    assert f"published {total} messages" in out
    for topic, messages in expected.items():
        assert received[topic] == messages, topic  # every message, in order, byte for byte (stamps included)


def test_small_sweep_end_to_end_and_resumes(tmp_path: Path) -> None:
    args = ["sweep", "speeds=[50.0, 80.0]", "loads=[rated]", "duration=1.5", "settle_time=0.3"]
    result = cli(*args, "--out", str(tmp_path), "--workers", "2", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "4 runs made on 1 host(s)" in result.stdout and "0 complete from before" in result.stdout
    report = (tmp_path / "report.md").read_text()
    assert "Results next to the seed" in report and "fig21_car_body_vs_speed.png" in report
    for n in (21, 22, 23, 24, 25):
        assert len(list(tmp_path.glob(f"fig{n}_*.png"))) == 1
    with (tmp_path / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 * 59
    for speed in ("50.0", "80.0"):
        rms = {
            r["design"]: float(r["rms_vertical_acceleration"])
            for r in rows
            if r["speed"] == speed and r["location"] == "bogie1"
        }
        assert rms["damped"] < rms["undamped"]  # seed Fig. 22
    again = cli(*args, "--out", str(tmp_path), "--quiet")
    assert again.returncode == 0 and "0 runs made on 0 host(s)" in again.stdout
    assert "4 complete from before" in again.stdout


def test_the_sweep_reports_every_seed_statement_with_its_verdict_from_real_runs() -> None:
    """Rows of 8 short monolithic car runs (2 speeds x 2 loads x 2 designs): the report's
    seed table has a line per statement of Figs 21-25 and Sec. 4.3, and each verdict
    agrees with the rows it came from, recomputed here."""
    from pmeds_ros.analysis.report import seed_comparison
    from pmeds_ros.physics.simulation.monolithic import simulate_metrics

    rows = []
    scenario = None
    for speed, load, design in itertools.product((50.0, 110.0), ("empty", "rated"), ("damped", "undamped")):
        overrides = [f"run.speed={speed}", f"vehicle.load={load}", f"vehicle.damped={design == 'damped'}"]
        scenario = load_scenario(CONFIG_DIR / "vehicle.yaml", [*overrides, "run.duration=3", "run.settle_time=0.5"])[0]
        for location, m in simulate_metrics(scenario, load_tables(scenario.electromagnetics)).items():
            rows.append({"speed": speed, "load": load, "design": design, "location": location, **vars(m)})
    assert scenario is not None
    lines = seed_comparison(rows, scenario.track)[0].splitlines()
    by_claim = {line.split(" | ")[0].lstrip("| "): line for line in lines[2:]}
    assert len(by_claim) == 13
    for line in by_claim.values():
        assert any(f" | {v} | " in line for v in ("holds", "does not hold", "level", "n/a")), line

    def value(speed: float, load: str, design: str, location: str, metric: str) -> float:
        (r,) = [
            r for r in rows if (r["speed"], r["load"], r["design"], r["location"]) == (speed, load, design, location)
        ]
        return float(r[metric])

    w = [value(v, "rated", "damped", "body_centre", "sperling_vertical") for v in (50.0, 110.0)]
    fig21 = by_claim["Fig. 21: damped car body W < 2.5 at every speed (rated)"]
    assert ("does not hold" not in fig21) == (max(w) < 2.5)
    better = all(
        value(v, "rated", "damped", "body_centre", "sperling_vertical")
        < value(v, "rated", "undamped", "body_centre", "sperling_vertical")
        for v in (50.0, 110.0)
    )
    assert ("does not hold" not in by_claim["Fig. 21: the damped car body rides better than the original"]) == better
    lighter = all(
        value(v, "empty", "damped", "bogie1", "rms_vertical_acceleration")
        < value(v, "rated", "damped", "bogie1", "rms_vertical_acceleration")
        for v in (50.0, 110.0)
    )
    assert ("does not hold" not in by_claim["Fig. 25: less mass, lower bogie RMS"]) == lighter
    rms = [value(v, "rated", "damped", "body_centre", "rms_vertical_acceleration") for v in (50.0, 110.0)]
    assert f"{min(rms) / 0.02:.2g} to {max(rms) / 0.02:.2g}" in by_claim["Fig. 21: damped car body RMS"]
