"""Fault injection: every way found to lose data, orphan a process or print a wrong
number, tried on the real rig; one test (or parametrised case) per finding of issue 14."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from pmeds_ros.analysis.run_data import compare, load_run, offline_metrics
from pmeds_ros.bagio import bag_problem, typestore
from pmeds_ros.config import CONFIG_DIR
from pmeds_ros.interface.topics import RUN_CONFIG, RUN_STATUS
from tests.conftest import by_topic, cli, node_pid, node_pids, start_run, wait_for_step

pytestmark = pytest.mark.graph  # real node processes: the slow tier

CAR = CONFIG_DIR / "vehicle.yaml"
# 2000 blocks: without flow control a consumer paused for a few seconds falls more than
# the topics' depth (1000 messages) behind the dynamics
LONG_CAR = ["run.duration=20", "run.settle_time=1"]
METRICS, RECORDER = "pmeds_ros.nodes.metrics_node", "pmeds_ros.nodes.recorder_node"


def canonical_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """(log time, message) per topic, each message serialised again by rosbags: DDS leaves
    alignment padding uninitialised (seen: 3 bytes after each array of the car's
    one-row last block differ between identical runs), so the bytes as recorded compare
    the padding too; a re-serialisation compares every field and zero padding."""
    store = typestore()
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            again = store.serialize_cdr(store.deserialize_cdr(raw, conn.msgtype), conn.msgtype)
            out[conn.topic].append((t, bytes(again)))
    return out


@pytest.fixture(scope="module")
def reference_car(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("reference")
    result = cli("run", str(CAR), *LONG_CAR, "--bag-dir", str(folder), "--name", "car", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "car"


def run_with_paused(tmp_path: Path, modules: tuple[str, ...], *extra: str) -> tuple[int, str, Path]:
    """The long car run with `modules` SIGSTOPped for 4 s once it reaches step 300."""
    run, domain = start_run(str(CAR), *LONG_CAR, *extra, "--bag-dir", str(tmp_path), "--name", "car")
    try:
        wait_for_step(domain, run, 300)
        pids = [node_pid(domain, m) for m in modules]
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
        time.sleep(4.0)
        for pid in pids:
            os.kill(pid, signal.SIGCONT)
        out, err = run.communicate(timeout=600)
    finally:
        if run.poll() is None:
            run.kill()
    return run.returncode, out + err, tmp_path / "car"


@pytest.mark.parametrize("paused", [(METRICS,), (RECORDER,), (METRICS, RECORDER)], ids=lambda m: "+".join(m))
def test_finding_1_2_paused_consumers_lose_nothing(
    reference_car: Path, tmp_path: Path, paused: tuple[str, ...]
) -> None:
    """1: the live metrics equal the offline ones; 2: the bag equals an undisturbed run's."""
    code, out, bag = run_with_paused(tmp_path, paused)
    assert code == 0, out
    assert bag_problem(bag) is None
    run = load_run(bag)
    assert compare(offline_metrics(run), run.live_metrics) == 0.0
    got, expected = canonical_messages(bag), canonical_messages(reference_car)
    assert set(got) == set(expected)
    for topic in expected:
        if topic != RUN_STATUS.path:  # it carries the wall-clock real-time factor
            assert got[topic] == expected[topic], topic


def test_finding_1_without_flow_control_a_consumer_that_falls_behind_fails_the_run(tmp_path: Path) -> None:
    code, out, bag = run_with_paused(tmp_path, (METRICS,), "--no-flow-control")
    assert code == 1, out
    # either the gap is seen when the metrics node resumes, or the run's end never reaches it
    assert ("steps" in out and "missing" in out) or "no final report" in out, out
    assert bag_problem(bag) is not None  # never counted as a complete bag


UNIT_SHORT = ["run.duration=0.5", "run.settle_time=0.1"]


@pytest.fixture(scope="module")
def reference_unit(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("reference-unit")
    result = cli("run", *UNIT_SHORT, "--bag-dir", str(folder), "--name", "unit", "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "unit"


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_finding_3_a_dead_orchestrator_leaves_no_node_and_frees_its_domain(
    reference_unit: Path, tmp_path: Path, signum: signal.Signals
) -> None:
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path), "--name", "killed")
    try:
        wait_for_step(domain, run, 300)
        run.send_signal(signum)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    if signum != signal.SIGKILL:
        assert run.returncode == 130, out + err  # like Ctrl-C
    deadline = time.monotonic() + 30
    while node_pids(domain, "pmeds_ros.nodes.") and time.monotonic() < deadline:
        time.sleep(0.2)
    assert node_pids(domain, "pmeds_ros.nodes.") == []  # every node died with its orchestrator
    assert "incomplete" in (bag_problem(tmp_path / "killed") or "")  # closed, readable, marked so
    again = cli("run", *UNIT_SHORT, "--domain-id", str(domain), "--bag-dir", str(tmp_path), "--name", "unit")
    assert again.returncode == 0, again.stdout + again.stderr  # the domain is free, and no orphan records into it
    got, expected = canonical_messages(tmp_path / "unit"), canonical_messages(reference_unit)
    assert {t: len(m) for t, m in got.items()} == {t: len(m) for t, m in expected.items()}
    for topic in expected:
        if topic != RUN_STATUS.path:
            assert got[topic] == expected[topic], topic


def test_finding_3_the_domain_stays_locked_while_a_node_of_the_run_lives(tmp_path: Path) -> None:
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path), "--name", "a")
    try:
        wait_for_step(domain, run, 100)
        taken = cli("run", *UNIT_SHORT, "--domain-id", str(domain), "--bag-dir", str(tmp_path), "--name", "b")
    finally:
        run.send_signal(signal.SIGINT)
        run.communicate(timeout=60)
    assert taken.returncode == 1 and f"ROS domain {domain} is in use" in taken.stdout, taken.stdout + taken.stderr


SMALL_SWEEP = ["speeds=[50.0]", "loads=[rated]", "duration=2"]


def test_finding_4_a_second_sweep_into_the_same_folder_is_refused(tmp_path: Path) -> None:
    first = subprocess.Popen(
        [sys.executable, "-m", "pmeds_ros.cli", "sweep", *SMALL_SWEEP, "--out", str(tmp_path), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not any((tmp_path / "runs").glob("*.run")) and time.monotonic() < deadline:
            time.sleep(0.2)  # the first sweep is running its first case
        second = cli("sweep", *SMALL_SWEEP, "--out", str(tmp_path), "--quiet")
        out, err = first.communicate(timeout=600)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 1 and "another sweep is writing to" in second.stdout, second.stdout + second.stderr
    assert first.returncode == 0, out + err  # and the first one's work is intact
    assert all(bag_problem(p) is None for p in (tmp_path / "runs").iterdir() if p.suffix != ".run")


def test_finding_5_ctrl_c_ends_compare_undamped_entirely(tmp_path: Path) -> None:
    run, domain = start_run("--compare-undamped", "run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path))
    wait_for_step(domain, run, 100)
    run.send_signal(signal.SIGINT)
    out, err = run.communicate(timeout=120)
    assert run.returncode == 130, out + err
    assert "== undamped" not in out  # the second run never starts


def test_finding_9_overrides_may_follow_options(tmp_path: Path) -> None:
    result = cli("run", "--quiet", *UNIT_SHORT, "--bag-dir", str(tmp_path), "run.seed=2", "--name", "late")
    assert result.returncode == 0, result.stdout + result.stderr
    config = by_topic(tmp_path / "late", [RUN_CONFIG.path])[RUN_CONFIG.path][0]
    assert config.seed == 2 and config.n_steps == 500
    wrong = cli("run", "--quiet", *UNIT_SHORT, "--no-such-option", "--bag-dir", str(tmp_path))
    assert wrong.returncode == 2 and "unrecognized arguments: --no-such-option" in wrong.stderr
