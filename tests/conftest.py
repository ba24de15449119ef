"""Shared fixtures and helpers. Every test that starts ROS nodes runs them with LOCALHOST
discovery and a ROS domain of their own (held by the run's orchestrator)."""

from __future__ import annotations

import ast
import dataclasses
import os
import signal
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from pmeds_ros.config import load_electromagnetics
from pmeds_ros.physics.electromagnetics.conductor import Plate
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.model import Electromagnetics


@pytest.fixture(scope="session", autouse=True)
def _isolated() -> Iterator[None]:
    """Loopback discovery for every ROS process. Force tables come from the user's cache
    (built once, about a minute; keyed by the parameters and the electromagnetics code, so
    never stale); tests of the cache itself use folders of their own."""
    saved = {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE",)}
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    yield
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="session")
def model() -> Electromagnetics:
    return load_electromagnetics()


@pytest.fixture(scope="session")
def array(model: Electromagnetics) -> HalbachArray:
    return model.array


@pytest.fixture(scope="session")
def track(model: Electromagnetics) -> Plate:
    return model.track.plate()


def replace_array(array: HalbachArray, **changes: object) -> HalbachArray:
    return dataclasses.replace(array, **changes)  # type: ignore[arg-type]


# ---- the rig as a user runs it: CLI processes, their ROS domain, their bags ------------


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """`pmeds-ros ARGS` in a process of its own, to completion."""
    return subprocess.run(
        [sys.executable, "-m", "pmeds_ros.cli", *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def popen_cli(*args: str) -> subprocess.Popen[str]:
    """`pmeds-ros ARGS` started in a process of its own (stdout and stderr piped)."""
    return subprocess.Popen(
        [sys.executable, "-m", "pmeds_ros.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def start_run(*args: str) -> tuple[subprocess.Popen[str], int]:
    """`pmeds-ros run ARGS` started, and the ROS domain its orchestrator chose and holds for
    it (read from its first lines), so that no other run can take that domain meanwhile."""
    assert "--quiet" not in args and "--domain-id" not in args
    run = popen_cli("run", *args)
    assert run.stdout is not None
    for _ in range(5):
        line = run.stdout.readline()
        if "ROS_DOMAIN_ID=" in line:
            return run, int(line.split("ROS_DOMAIN_ID=")[1].split(",")[0])
    run.kill()
    out, err = run.communicate()
    raise AssertionError(f"the run printed no ROS_DOMAIN_ID line:\n{out}\n{err}")


def stop(process: subprocess.Popen[str], timeout: float = 120.0) -> tuple[str, str]:
    """SIGINT `process` and collect its output; fail (naming what it printed) if it does not stop."""
    process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        pytest.fail(
            f"the process did not stop within {timeout:g} s of SIGINT; it printed:\n{out[-2000:]}\n{err[-2000:]}"
        )


def _parameter_probe(domain: int, body: str) -> list[str]:
    """Run `body` in a fresh rclpy process of domain `domain` with node `n` and parameter
    client `c` (made by the body's first line's target); its printed lines."""
    code = "import rclpy\nfrom rclpy.parameter import Parameter, parameter_value_to_python\n"
    code += "from rclpy.parameter_client import AsyncParameterClient\nrclpy.init(); n = rclpy.create_node('probe')\n"
    code += body
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=90, check=False
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.strip().splitlines()


def get_parameter(domain: int, node: str, name: str) -> Any:
    """A node's parameter through the ROS parameter service (what `ros2 param get` does)."""
    lines = _parameter_probe(
        domain,
        f"c = AsyncParameterClient(n, '{node}'); c.wait_for_services(20.0)\n"
        f"f = c.get_parameters(['{name}']); rclpy.spin_until_future_complete(n, f, timeout_sec=20.0)\n"
        "print(repr(parameter_value_to_python(f.result().values[0])))\n",
    )
    return ast.literal_eval(lines[-1])


def set_parameter(domain: int, node: str, name: str, value: Any) -> SimpleNamespace:
    """The result of setting a node's parameter (what `ros2 param set` does): successful
    and reason."""
    lines = _parameter_probe(
        domain,
        f"c = AsyncParameterClient(n, '{node}'); c.wait_for_services(20.0)\n"
        f"f = c.set_parameters([Parameter('{name}', value={value!r})])\n"
        "rclpy.spin_until_future_complete(n, f, timeout_sec=20.0)\n"
        "r = f.result().results[0]; print(r.successful); print(repr(r.reason))\n",
    )
    return SimpleNamespace(successful=lines[-2] == "True", reason=ast.literal_eval(lines[-1]))


def raw_by_topic(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """A bag's serialised messages per topic as (log time ns, bytes), in time order: its
    content, whatever order the recorder received the topics in."""
    from rosbags.rosbag2 import Reader

    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            out[conn.topic].append((t, bytes(raw)))
    return {k: sorted(v) for k, v in out.items()}


def canonical_by_topic(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """`raw_by_topic` with each message in canonical CDR (deserialised and serialised again
    by rosbags, which zeroes the alignment padding DDS leaves uninitialised)."""
    from rosbags.rosbag2 import Reader

    from pmeds_ros.bagio import typestore

    store = typestore()
    out: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            message = store.deserialize_cdr(raw, conn.msgtype)
            out[conn.topic].append((t, bytes(store.serialize_cdr(message, conn.msgtype))))
    return {k: sorted(v) for k, v in out.items()}


def by_topic(bag: Path, topics: list[str] | None = None) -> dict[str, list[Any]]:
    """A bag's messages, deserialised, per topic in log-time order."""
    from pmeds_ros.bagio import read_messages

    messages: dict[str, list[Any]] = defaultdict(list)
    for topic, _, msg in read_messages(bag, topics):
        messages[topic].append(msg)
    return messages


def node_pids(domain: int, module_prefix: str) -> list[int]:
    """PIDs of the run's node processes in `domain` whose module starts with the prefix."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().split(b"\0")
            environ = Path(f"/proc/{entry}/environ").read_bytes().split(b"\0")
            state = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state == "Z":  # exited, not yet reaped
            continue
        modules = [a for a in cmdline if a.startswith(module_prefix.encode())]
        if modules and f"ROS_DOMAIN_ID={domain}".encode() in environ:
            found.append(int(entry))
    return found


def node_pid(domain: int, module: str) -> int:
    pids = node_pids(domain, module)
    assert len(pids) == 1, f"{module} in domain {domain}: {pids}"
    return pids[0]


def wait_for_step(domain: int, run: subprocess.Popen[str], step: int, timeout: float = 120.0) -> None:
    """Wait until the run in `domain` reports `step` on /pmeds/run_status (a ROS probe)."""
    import rclpy
    from pmeds_msgs.msg import RunStatus
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from pmeds_ros.interface.topics import DATA
    from pmeds_ros.nodes.base import qos_profile

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = Node("progress_probe", context=context)
    seen = [0]
    node.create_subscription(
        RunStatus, "/pmeds/run_status", lambda m: seen.__setitem__(0, max(seen[0], m.step)), qos_profile(DATA)
    )
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + timeout
        while seen[0] < step:
            assert run.poll() is None, "the run ended early"
            assert time.monotonic() < deadline, f"the run did not reach step {step}"
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


@pytest.fixture(scope="session")
def car_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short full-car run through the graph (1.5 s), recorded once for the tests that read a bag."""
    from pmeds_ros.config import CONFIG_DIR

    folder = tmp_path_factory.mktemp("analysis-bags")
    args = ("run", str(CONFIG_DIR / "vehicle.yaml"), "run.duration=1.5", "run.settle_time=0.3")
    result = cli(*args, "--bag-dir", str(folder), "--name", "car")
    assert result.returncode == 0, result.stdout + result.stderr
    return folder / "car"
