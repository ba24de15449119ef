"""Fault injection: every way found to lose data, orphan a process or print a wrong
number, tried on the real rig; one test (or parametrised case) per way found."""

from __future__ import annotations

import os
import re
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
from pmeds_ros.interface.topics import CONSUMER_PROGRESS, RUN_CONFIG, RUN_STATUS
from pmeds_ros.orchestrator import run_files
from tests.conftest import by_topic, cli, node_pid, node_pids, start_run, wait_for_step

pytestmark = pytest.mark.graph  # real node processes: the slow tier

CAR = CONFIG_DIR / "vehicle.yaml"
# 4000 blocks: the run is still going when a consumer is paused (the probe that sees step
# 300 takes a few seconds), and a paused consumer soon falls 200 blocks behind
LONG_CAR = ["run.duration=40", "run.settle_time=1"]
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


def run_with_paused(
    tmp_path: Path, modules: tuple[str, ...], *extra: str, overrides: list[str] = LONG_CAR, seconds: float = 4.0
) -> tuple[int, str, Path]:
    """The car run with `modules` SIGSTOPped for `seconds` once it reaches step 300."""
    run, domain = start_run(str(CAR), *overrides, *extra, "--bag-dir", str(tmp_path), "--name", "car")
    try:
        wait_for_step(domain, run, 300)
        pids = [node_pid(domain, m) for m in modules]
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
        time.sleep(seconds)
        for pid in pids:
            os.kill(pid, signal.SIGCONT)
        out, err = run.communicate(timeout=900)
    finally:
        if run.poll() is None:
            run.kill()
    return run.returncode, out + err, tmp_path / "car"


@pytest.mark.parametrize("paused", [(METRICS,), (RECORDER,), (METRICS, RECORDER)], ids=lambda m: "+".join(m))
def test_paused_consumers_lose_nothing(reference_car: Path, tmp_path: Path, paused: tuple[str, ...]) -> None:
    """1: the live metrics equal the offline ones; 2: the bag equals an undisturbed run's."""
    code, out, bag = run_with_paused(tmp_path, paused)
    assert code == 0, out
    waited = (run_files(bag) / "dynamics.log").read_text()
    assert f"waiting for {CONSUMER_PROGRESS.path}" in waited  # the pause held the run back
    assert bag_problem(bag) is None
    assert_like_undisturbed(bag, reference_car)


def assert_like_undisturbed(bag: Path, reference: Path) -> None:
    """The live metrics in `bag` equal the offline ones, and its messages the undisturbed
    `reference` run's, topic by topic (run_status aside)."""
    run = load_run(bag)
    assert compare(offline_metrics(run), run.live_metrics) == 0.0
    got, expected = canonical_messages(bag), canonical_messages(reference)
    assert set(got) == set(expected)
    for topic in expected:
        if topic != RUN_STATUS.path:  # it carries the wall-clock real-time factor
            assert got[topic] == expected[topic], topic


def test_without_flow_control_a_consumer_that_falls_behind_fails_the_run(tmp_path: Path) -> None:
    # 6000 blocks, paused for 8 s: whenever the pause begins (the probe that sees step 300
    # takes a few seconds), the dynamics runs far more than 1000 blocks ahead during it
    code, out, bag = run_with_paused(
        tmp_path, (METRICS,), "--no-flow-control", overrides=["run.duration=60", "run.settle_time=1"], seconds=8.0
    )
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
def test_a_dead_orchestrator_leaves_no_node_and_frees_its_domain(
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


def test_the_domain_stays_locked_while_a_node_of_the_run_lives(tmp_path: Path) -> None:
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path), "--name", "a")
    try:
        wait_for_step(domain, run, 100)
        taken = cli("run", *UNIT_SHORT, "--domain-id", str(domain), "--bag-dir", str(tmp_path), "--name", "b")
    finally:
        run.send_signal(signal.SIGINT)
        run.communicate(timeout=60)
    assert taken.returncode == 1 and f"ROS domain {domain} is in use" in taken.stdout, taken.stdout + taken.stderr


SMALL_SWEEP = ["speeds=[50.0]", "loads=[rated]", "duration=2"]


def test_a_second_sweep_into_the_same_folder_is_refused(tmp_path: Path) -> None:
    first = subprocess.Popen(
        [sys.executable, "-m", "pmeds_ros.cli", "sweep", *SMALL_SWEEP, "--out", str(tmp_path), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not any((tmp_path / "runs").rglob("*.run")) and time.monotonic() < deadline:
            time.sleep(0.2)  # the first sweep is running its first case
        second = cli("sweep", *SMALL_SWEEP, "--out", str(tmp_path), "--quiet")
        out, err = first.communicate(timeout=600)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 1 and "another sweep is writing to" in second.stdout, second.stdout + second.stderr
    assert first.returncode == 0, out + err  # and the first one's work is intact
    assert all(bag_problem(p) is None for p in (tmp_path / "runs").iterdir() if p.suffix != ".run")


def test_ctrl_c_ends_compare_original_entirely(tmp_path: Path) -> None:
    run, domain = start_run("--compare-original", "run.duration=9", "--rate", "0.5", "--bag-dir", str(tmp_path))
    wait_for_step(domain, run, 100)
    run.send_signal(signal.SIGINT)
    out, err = run.communicate(timeout=120)
    assert run.returncode == 130, out + err
    assert "== original" not in out  # the second run never starts


def test_overrides_may_follow_options(tmp_path: Path) -> None:
    result = cli("run", "--quiet", *UNIT_SHORT, "--bag-dir", str(tmp_path), "run.seed=2", "--name", "late")
    assert result.returncode == 0, result.stdout + result.stderr
    config = by_topic(tmp_path / "late", [RUN_CONFIG.path])[RUN_CONFIG.path][0]
    assert config.seed == 2 and config.n_steps == 500
    wrong = cli("run", "--quiet", *UNIT_SHORT, "--no-such-option", "--bag-dir", str(tmp_path))
    assert wrong.returncode == 2 and "unrecognized arguments: --no-such-option" in wrong.stderr


def test_a_run_named_like_a_number_keeps_its_name(tmp_path: Path) -> None:
    """String parameters reach the nodes as YAML strings: rcl reads `-p run_name:=123` as an
    integer, which the dynamics' string parameter refused at start."""
    result = cli("run", "--quiet", *UNIT_SHORT, "--bag-dir", str(tmp_path), "--name", "123")
    assert result.returncode == 0, result.stdout + result.stderr
    config = by_topic(tmp_path / "123", [RUN_CONFIG.path])[RUN_CONFIG.path][0]
    assert config.run_name == "123"


# ---- checked before the first node starts, one line, no bag -------------

PROFILE_HEADER = "position,vertical,lateral\n"
PROFILES = {
    "nan": PROFILE_HEADER + "".join(f"{x},{'nan' if x == 3 else 0.001},0\n" for x in range(2000)),
    "backwards": PROFILE_HEADER + "".join(f"{x if x != 5 else 3},0.001,0\n" for x in range(2000)),
    "two_rows": PROFILE_HEADER + "0,0,0\n1,0,0\n",
}
BINARY = bytes(range(256)) * 8

PRE_START = [  # (command-line arguments after `run`, what the one line must say)
    (["track.vertical=none", "track.profile_csv=PROFILE:nan"], "track.profile_csv: "),
    (["track.vertical=none", "track.profile_csv=PROFILE:backwards"], "does not increase"),
    (["track.vertical=none", "track.profile_csv=PROFILE:two_rows"], "too short, 2 data row(s)"),
    (["track.vertical=none", "track.profile_csv=PROFILE:binary"], "track.profile_csv: "),
    (["vehicle.body_mass=30000"], "vehicle: no static trim: unit 0: a load of 294660 N is not carried"),
    (["run.duration=1e9"], "GB free in"),
    (["run.duration=.inf"], "run.duration: Input should be a finite number"),
    (
        ["run.time_step=1.0", "run.duration=10"],
        "run.time_step: 1 s is more than 1/10 of the period of the fastest mode",
    ),
    (["--bag-dir", "/proc/no-such-place"], "--bag-dir /proc/no-such-place: cannot create it"),
    (["--bag-dir", "FILE"], "exists and is not a folder"),
    (["--stall-timeout", "0"], "--stall-timeout 0: must be > 0 s"),
    (["--domain-id", "-1"], "--domain-id -1: use a ROS 2 domain ID in 0-101"),
    (["--domain-id", "200"], "--domain-id 200: use a ROS 2 domain ID in 0-101"),
    (["--domain-id", "232"], "--domain-id 232: use a ROS 2 domain ID in 0-101"),
    (["--name", "/abs/path"], "--name '/abs/path': a run name is one folder name inside --bag-dir"),
    (["--name", "../up"], "a run name is one folder name"),
    (["SCENARIO:latin1"], "not UTF-8 text"),
]


@pytest.mark.parametrize("args,expected", PRE_START, ids=[" ".join(a) for a, _ in PRE_START])
def test_bad_runs_stop_before_any_node_with_one_line(tmp_path: Path, args: list[str], expected: str) -> None:
    bags, stray = tmp_path / "bags", tmp_path / "a-file"
    stray.write_text("not a folder")
    profiles = {name: tmp_path / f"{name}.csv" for name in (*PROFILES, "binary")}
    for name, text in PROFILES.items():
        profiles[name].write_text(text)
    profiles["binary"].write_bytes(BINARY)
    scenario = tmp_path / "latin1.yaml"
    scenario.write_bytes("run: {name: caf\xe9}\n".encode("latin-1"))
    places = {"SCENARIO:latin1": str(scenario), "FILE": str(stray)}
    places.update({f"PROFILE:{name}": str(path) for name, path in profiles.items()})
    args = [re.sub(r"SCENARIO:\w+|FILE|PROFILE:\w+", lambda m: places[m.group(0)], a) for a in args]
    if "--bag-dir" not in args:
        args += ["--bag-dir", str(bags)]
    result = cli("run", *args, "--quiet", timeout=120)
    message = result.stdout + result.stderr
    assert result.returncode == 2, message
    lines = [line for line in result.stderr.splitlines() if line]
    assert len(lines) == 1 and expected in lines[0], message
    assert not bags.exists() or list(bags.iterdir()) == []  # no bag, no run folder: no node was started


@pytest.mark.parametrize("extra", [(), ("--scene",)], ids=["rig", "with scene"])
def test_a_lockstep_run_without_controller_says_so(tmp_path: Path, extra: tuple[str, ...]) -> None:
    """With the scene node too, which listens to vehicle_state: it is not taken for a controller."""
    result = cli(
        "run", *UNIT_SHORT, "--controller", "lockstep", "--ready-timeout", "40", "--bag-dir", str(tmp_path), "--quiet",
        *extra,
    )  # 40 s: time for the rig's own nodes to come up on a loaded machine  # fmt: skip
    assert result.returncode == 1
    assert "no controller appeared within 40 s: a lockstep run waits for one that publishes" in result.stdout


BAD_BAGS = ["missing", "empty", "truncated", "no_metadata", "no_mcap"]


@pytest.fixture(scope="module")
def cut_short(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run stopped with Ctrl-C at 3 s of its 9: a readable bag marked incomplete."""
    folder = tmp_path_factory.mktemp("cut-short")
    run, domain = start_run("run.duration=9", "--rate", "0.5", "--bag-dir", str(folder), "--name", "cut")
    wait_for_step(domain, run, 3000, timeout=300)
    run.send_signal(signal.SIGINT)
    run.communicate(timeout=120)
    assert run.returncode == 130
    return folder / "cut"


def broken_bag(kind: str, good: Path, tmp_path: Path) -> Path:
    bag = tmp_path / kind
    if kind == "missing":
        return bag
    bag.mkdir()
    if kind == "empty":
        return bag
    mcap = next(good.glob("*.mcap"))
    if kind != "no_mcap":
        data = mcap.read_bytes()
        (bag / mcap.name).write_bytes(data[: len(data) // 2] if kind == "truncated" else data)
    if kind != "no_metadata":
        (bag / "metadata.yaml").write_text((good / "metadata.yaml").read_text())
    return bag


@pytest.mark.parametrize("kind", BAD_BAGS)
def test_analyze_and_play_give_one_line_on_a_bad_bag(cut_short: Path, tmp_path: Path, kind: str) -> None:
    bag = broken_bag(kind, cut_short, tmp_path)
    for command in (["analyze", str(bag), "--no-plots"], ["play", str(bag), "--rate", "0", "--domain-id", "7"]):
        result = cli(*command, timeout=120)
        lines = [line for line in (result.stdout + result.stderr).splitlines() if line]
        assert result.returncode == 1 and len(lines) == 1 and str(bag) in lines[0], (command, result)
        assert "Traceback" not in result.stderr


def test_a_bag_cut_short_is_analysed_and_labelled_partial(cut_short: Path) -> None:
    result = cli("analyze", str(cut_short), "--no-plots")
    assert result.returncode == 1, result.stdout + result.stderr  # never a run's result
    assert "PARTIAL: " in result.stdout and "incomplete: interrupted" in result.stdout
    assert "offline metrics over steps 0.." in result.stdout
    assert (cut_short / "analysis" / "metrics.md").read_text().startswith("# PARTIAL ride metrics")
