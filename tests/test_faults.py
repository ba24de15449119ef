"""Fault injection: every way found to lose data, orphan a process or print a wrong
number, tried on the real rig; one test (or parametrised case) per finding of issue 14."""

from __future__ import annotations

import os
import signal
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from pmeds_ros.analysis.run_data import compare, load_run, offline_metrics
from pmeds_ros.bagio import bag_problem, typestore
from pmeds_ros.config import CONFIG_DIR
from pmeds_ros.interface.topics import RUN_STATUS
from tests.conftest import cli, node_pid, start_run, wait_for_step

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
