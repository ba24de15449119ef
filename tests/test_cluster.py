"""A sweep on a real Dask cluster: `dask scheduler` and two `dask worker`
processes, started as a user would from the README; one worker is killed (SIGKILL) in the
middle of a case. The sweep completes with every case exactly once, leaves no process and
no partial bag behind, and its bags hold, bit for bit, the messages of the same cases run
with `pmeds-ros run` outside the cluster."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pmeds_ros.analysis.sweep import ATTEMPTS, load_sweep, sweep_runs
from pmeds_ros.bagio import bag_problem
from pmeds_ros.config import CONFIG_DIR
from pmeds_ros.interface.topics import RUN_STATUS
from tests.conftest import canonical_by_topic, cli

pytestmark = pytest.mark.graph  # real node processes: the slow tier

SWEEP = ["speeds=[50.0, 80.0]", "loads=[rated]", "designs=[damped, original]", "duration=1.5", "settle_time=0.3"]
DASK = str(Path(sys.prefix) / "bin" / "dask")


def processes_mentioning(text: str) -> list[int]:
    """PIDs of live processes whose command line contains `text`."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                state = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if text in cmdline and state != "Z":
                found.append(int(entry))
    return found


def test_a_sweep_survives_a_killed_worker_and_equals_runs_without_the_cluster(tmp_path: Path) -> None:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    scheduler_file = tmp_path / "scheduler.json"
    scheduler = subprocess.Popen(
        [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(scheduler_file)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    workers: list[subprocess.Popen[bytes]] = []
    out = tmp_path / "cluster"
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert scheduler_file.exists(), "the scheduler wrote no scheduler file"
        for name in ("a", "b"):
            command = [DASK, "worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1", "--no-nanny"]
            command += ["--name", name, "--no-dashboard", "--host", "127.0.0.1"]
            workers.append(subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        sweep = subprocess.Popen(
            [sys.executable, "-m", "pmeds_ros.cli", "sweep", *SWEEP, "--scheduler-file", str(scheduler_file),
             "--out", str(out), "--quiet"],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        # kill worker a while its case runs: its attempt folder has the case's .run folder
        victim = workers[0]
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and sweep.poll() is None:
            attempts = list((out / "runs" / ATTEMPTS).glob(f"*-{victim.pid}-*/*.run"))
            if attempts:
                break
            time.sleep(0.1)
        assert attempts, "worker a never started a case"
        time.sleep(2.0)  # well inside its case (about 10 s on this machine)
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=30)
        stdout, stderr = sweep.communicate(timeout=900)
    finally:
        for p in [*workers, scheduler]:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in [*workers, scheduler]:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
    assert sweep.returncode == 0, stdout + stderr
    assert "4 runs made on 1 host(s)" in stdout, stdout
    spec, scenario = load_sweep(CONFIG_DIR / "sweep.yaml", SWEEP)
    cases = sweep_runs(spec, scenario)
    names = sorted(p.name for p in (out / "runs").iterdir())
    assert names == sorted([c.name for c in cases] + [c.name + ".run" for c in cases])  # once each, nothing else
    assert all(bag_problem(out / "runs" / c.name) is None for c in cases)
    deadline = time.monotonic() + 30  # the killed case's nodes went with their worker
    while processes_mentioning(str(tmp_path)) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert processes_mentioning(str(tmp_path)) == []
    # the same cases outside the cluster: every message bit for bit, at the same log time.
    # Not the files: they interleave the topics in the order the recorder received them, the
    # run status carries the wall clock's real-time factor, and DDS leaves the CDR alignment
    # padding after a sequence's length uninitialised, so messages are compared in their
    # canonical CDR (rosbags' serialiser writes zero padding), every field bit for bit.
    reference = tmp_path / "reference"
    for c in cases:
        result = cli("run", str(c.scenario), *c.overrides, "--bag-dir", str(reference), "--name", c.name, "--quiet")
        assert result.returncode == 0, result.stdout + result.stderr
        got, want = canonical_by_topic(out / "runs" / c.name), canonical_by_topic(reference / c.name)
        assert set(got) == set(want)
        for topic in want:
            assert len(got[topic]) == len(want[topic]), (c.name, topic)
            if topic != RUN_STATUS.path:
                assert got[topic] == want[topic], (c.name, topic)
