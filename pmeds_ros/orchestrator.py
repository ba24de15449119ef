"""The orchestrator of a run (plain Python): starts each node as its own process, waits
until all are connected, starts the dynamics, watches for failures, stops everything and
reports. Every node runs with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID
chosen for this run (both overridable), so parallel runs cannot cross-talk.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import IO, Any

import yaml

from pmeds_ros.bagio import final_metrics
from pmeds_ros.errors import RigError
from pmeds_ros.interface import status
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.nodes import BY_NAME, NODES
from pmeds_ros.interface.topics import BY_PATH, CONTROL_COMMAND, UNIT_KINEMATICS, VEHICLE_STATE
from pmeds_ros.nodes.supervision import PARENT_ENV
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS, PEAK_LIMIT, RMS_LIMIT, grade
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.preflight import RunPlace, check_run

DOMAIN_RANGE = range(1, 102)  # ROS 2 domain IDs that map to valid ports on Linux


class RunError(RigError):
    """A run that could not start or did not finish; the message says which node and why."""


@dataclass(frozen=True)
class DomainLease:
    domain: int
    fd: int  # the locked file; node processes inherit it, so the lock lasts until the last of them exits


@contextlib.contextmanager
def domain_lock(requested: int | None) -> Iterator[int]:
    """A ROS domain ID held while the block runs (see `domain_lease`)."""
    with domain_lease(requested) as lease:
        yield lease.domain


@contextlib.contextmanager
def domain_lease(requested: int | None) -> Iterator[DomainLease]:
    """A ROS domain ID for a run: `requested`, or a free one chosen at random, held by an
    exclusive flock so that parallel runs on this machine differ. The lock belongs to the
    open file, which the run's node processes inherit: it is released only when this
    process and every node have closed it, so a node that outlives its orchestrator
    (however that died) still keeps its domain from the next run."""
    candidates = [requested] if requested is not None else random.sample(list(DOMAIN_RANGE), len(DOMAIN_RANGE))
    for domain in candidates:
        path = Path(tempfile.gettempdir()) / f"pmeds-ros-domain-{domain}.lock"
        handle = path.open("w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            if requested is not None:
                raise RunError(f"ROS domain {requested} is in use by another pmeds-ros run on this machine") from None
            continue
        try:
            yield DomainLease(domain, handle.fileno())
        finally:
            handle.close()  # no LOCK_UN: that would release the nodes' share of the lock too
        return
    raise RunError("no free ROS domain ID in 1..101 on this machine")


@dataclass
class NodeProcess:
    name: str
    process: subprocess.Popen[str]
    log: Path
    ready: threading.Event = field(default_factory=threading.Event)
    # the latest progress line and how many came (the latest is all that is used: no list
    # that grows with the run's length)
    progress: status.Progress | None = None
    progress_count: int = 0
    waiting: status.Waiting | None = None  # what the dynamics reported waiting for last
    peak_rss: int | None = None  # bytes, from the node's last status line (status.PeakRss)
    reader: threading.Thread | None = None  # reads the node's stdout to its end


@dataclass
class RunOptions:
    rate: float = 0.0  # x real time; 0: as fast as possible
    domain_id: int | None = None
    discovery_range: str = "LOCALHOST"
    bag_dir: Path = Path("bags")
    name: str | None = None
    ready_timeout: float = 60.0  # s
    quiet: bool = False
    skyhook_gain: float | None = None  # N s/m: start the example controller node with the run
    stall_timeout: float = 30.0  # s wall without progress before the run is stopped as hung
    # the dynamics waits for the metrics node and the recorder (topics.CREDIT_BLOCKS); off
    # only to measure what it costs: a consumer that then falls behind fails the run
    flow_control: bool = True
    # record 1 vehicle_state block in this many (long runs); the metrics stay at full rate
    thin_state: int = 1
    # start the scene node: markers and car-body accelerations for RViz / Foxglove (recorded)
    scene: bool = False
    exaggeration: float = 20.0  # the scene's factor on displacements from trim


def run_files(bag: Path) -> Path:
    """The folder beside a bag with what produced it: the resolved scenario the nodes ran
    (scenario.yaml) and each node's log (<node>.log)."""
    return bag.with_name(bag.name + ".run")


@dataclass
class RunReport:
    bag: Path
    domain_id: int
    wall_time: float  # s
    metrics: dict[str, dict[str, float]]
    # every node of the run -> its process's peak resident set size in bytes, as the node
    # reported it at exit (status.PeakRss), or None if it exited without reporting it
    peak_rss: dict[str, int | None] = field(default_factory=dict)


def run(scenario: Scenario, resolved: dict[str, Any], options: RunOptions) -> RunReport:
    """Run the scenario through the node graph and record it; raises RunError on failure."""
    tables = load_tables(scenario.electromagnetics)  # build the cache once here, not in every node
    name = options.name or f"{scenario.run.name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    check_run(
        scenario,
        tables,
        RunPlace(
            options.bag_dir, name, options.domain_id, options.stall_timeout, options.ready_timeout, options.thin_state
        ),
    )
    bag = options.bag_dir / name
    run_dir = run_files(bag)
    for folder in (bag, run_dir):
        if folder.exists():
            raise RunError(f"{folder} exists already; choose another --name")
    options.bag_dir.mkdir(parents=True, exist_ok=True)
    with domain_lease(options.domain_id) as lease:
        domain = lease.domain
        if not options.quiet:
            print(
                f"ROS_DOMAIN_ID={domain}, discovery {options.discovery_range}; watch with: "
                f"pmeds-ros topic echo --domain-id {domain} {VEHICLE_STATE.path}",
                flush=True,
            )
        run_dir.mkdir()
        scenario_file = run_dir / "scenario.yaml"
        scenario_file.write_text(yaml.safe_dump(resolved, sort_keys=False))
        env = node_environment(domain, options.discovery_range)
        params = {
            "scenario": str(scenario_file.resolve()),
            "expected_subscribers": "2",  # kept for nodes started without graph
        }
        extra = {
            "recorder": {"bag": str(bag.resolve()), "state_every": str(options.thin_state)},
            "dynamics": {
                "autostart": "false",
                "rate": repr(float(options.rate)),
                "run_name": name,
                "consumers": ("metrics,recorder" + (",scene" if options.scene else ""))
                if options.flow_control
                else "''",  # YAML: an empty string
            },
        }
        if options.scene:
            extra["scene"] = {"exaggeration": repr(float(options.exaggeration))}
        if options.skyhook_gain is not None:
            extra["controller"] = {"gain": repr(float(options.skyhook_gain))}
        names = [n.name for n in NODES if not n.optional or n.name in extra]
        params["graph"] = ",".join(names)  # each publisher waits for every node that subscribes
        start = time.perf_counter()
        nodes = [_start(n, {**params, **extra.get(n, {})}, env, run_dir, lease.fd) for n in names]
        try:
            _wait_ready(nodes, options.ready_timeout, scenario.run.controller == "lockstep", domain)
            _named(nodes, "dynamics").process.send_signal(signal.SIGUSR1)
            _watch(nodes, scenario, options)
            _wait_recorder(nodes, 30.0)
        except BaseException:
            _stop(nodes)
            raise
        _stop(nodes)
        wall = time.perf_counter() - start
        _drain(nodes, 5.0)
    peak_rss = {n.name: n.peak_rss for n in nodes}
    return RunReport(bag=bag, domain_id=domain, wall_time=wall, metrics=final_metrics(bag), peak_rss=peak_rss)


def node_environment(domain: int, discovery_range: str) -> dict[str, str]:
    """The environment of every node process of a run."""
    env = {
        **os.environ,
        "ROS_DOMAIN_ID": str(domain),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": discovery_range,
        "PYTHONUNBUFFERED": "1",
        # one BLAS thread per node: five processes with spinning BLAS thread pools on a
        # few cores starve each other (measured: 6 ms instead of 0.1 ms per step)
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the discovery range rules
    return env


def _start(name: str, params: dict[str, str], env: dict[str, str], run_dir: Path, lock_fd: int) -> NodeProcess:
    spec = BY_NAME[name]
    args = [sys.executable, "-m", spec.module, "--ros-args"]
    for key, value in params.items():
        args += ["-p", f"{key}:={value}"]
    log = run_dir / f"{name}.log"
    with log.open("a") as stderr:  # append: the stdout reader adds the node's other output
        process = subprocess.Popen(
            args,
            stdout=subprocess.PIPE,
            stderr=stderr,
            stdin=subprocess.DEVNULL,
            text=True,
            env={**env, PARENT_ENV: str(os.getpid())},  # the node stops when this process dies
            pass_fds=(lock_fd,),  # the domain stays locked while the node lives
            start_new_session=True,  # Ctrl-C reaches the orchestrator, which stops the nodes in order
        )
    lower_priority(process.pid, spec.niceness)
    node = NodeProcess(name, process, log)
    node.reader = threading.Thread(target=_read_stdout, args=(node, process.stdout), daemon=True)
    node.reader.start()
    return node


def lower_priority(pid: int, niceness: int) -> None:
    """Raise a process's nice value by `niceness` (no-op for 0; best effort)."""
    if niceness:
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PROCESS, pid, os.getpriority(os.PRIO_PROCESS, pid) + niceness)


def _named(nodes: list[NodeProcess], name: str) -> NodeProcess:
    return next(n for n in nodes if n.name == name)


def _read_stdout(node: NodeProcess, stream: IO[str] | None) -> None:
    if stream is None:
        return
    with node.log.open("a") as log:
        for line in stream:
            report = status.parse(line)
            if isinstance(report, status.Ready):
                node.ready.set()
            elif isinstance(report, status.Progress):
                node.progress = report
                node.progress_count += 1
            elif isinstance(report, status.Waiting):
                node.waiting = report
                log.write(line)
            elif isinstance(report, status.PeakRss):
                node.peak_rss = report.rss
                log.write(line)
                log.flush()
            else:
                log.write(line)
                log.flush()


def _drain(nodes: list[NodeProcess], timeout: float) -> None:
    """After the nodes exited: wait (at most `timeout` s in all) until their stdout has been
    read to its end, so that their last status lines (the peak RSS) are in."""
    deadline = time.monotonic() + timeout
    for node in nodes:
        if node.reader is not None:
            node.reader.join(max(0.0, deadline - time.monotonic()))


def _tail(node: NodeProcess, lines: int = 12) -> str:
    try:
        text = node.log.read_text().strip().splitlines()
    except OSError:
        return ""
    return "\n".join(f"    {line}" for line in text[-lines:])


def _failed(node: NodeProcess) -> str:
    code = node.process.returncode
    how = f"signal {-code}" if code is not None and code < 0 else f"exit status {code}"
    tail = _tail(node)
    text = f"node {node.name} stopped with {how}" + (f"; its log ends:\n{tail}" if tail else "")
    return text + f"\n  (whole log: {node.log})"


def _wait_ready(nodes: list[NodeProcess], timeout: float, lockstep: bool, domain: int) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for node in nodes:
            if node.process.poll() is not None:
                raise RunError("while starting: " + _failed(node))
        if all(n.ready.is_set() for n in nodes):
            return
        time.sleep(0.05)
    missing = [n.name for n in nodes if not n.ready.is_set()]
    if lockstep and missing == ["dynamics"]:
        raise RunError(
            f"no controller appeared within {timeout:g} s: a lockstep run waits for one that publishes "
            f"{CONTROL_COMMAND.path} and listens to {UNIT_KINEMATICS.path} in ROS domain {domain}; start yours "
            "there, or use --start-skyhook GAIN, or --controller latest (or none)"
        )
    raise RunError(f"nodes not up after {timeout:g} s: {', '.join(missing)} (their topics did not connect)")


def _watch(nodes: list[NodeProcess], scenario: Scenario, options: RunOptions) -> None:
    dynamics, recorder = _named(nodes, "dynamics"), _named(nodes, "recorder")
    duration = scenario.run.duration
    shown = 0.0
    last = time.monotonic()
    seen, moved = 0, time.monotonic()
    while dynamics.process.poll() is None:
        for node in nodes:
            if node is not dynamics and node is not recorder and node.process.poll() is not None:
                raise RunError(_failed(node))
        if dynamics.progress_count != seen:
            seen, moved = dynamics.progress_count, time.monotonic()
        elif time.monotonic() - moved > options.stall_timeout:
            raise RunError(_stalled(dynamics, options.stall_timeout))
        if recorder.process.poll() is not None and recorder.process.returncode != 0:
            raise RunError(_failed(recorder))
        latest = dynamics.progress
        if latest is not None and not options.quiet and time.monotonic() - last > 0.5:
            shown = latest.time
            print(
                f"\r  t = {shown:7.2f} / {duration:g} s   real-time factor {latest.real_time_factor:6.2f}",
                end="",
                flush=True,
            )
            last = time.monotonic()
        time.sleep(0.05)
    if not options.quiet and shown:
        print()
    if dynamics.process.returncode != ExitCode.OK:
        raise RunError(_failed(dynamics))


def _stalled(dynamics: NodeProcess, timeout: float) -> str:
    t = dynamics.progress.time if dynamics.progress is not None else 0.0
    text = f"no progress for {timeout:g} s at simulated t = {t:g} s: a node hangs"
    if dynamics.waiting is not None:
        topic, step = dynamics.waiting.topic, dynamics.waiting.step
        who = dynamics.waiting.source or (BY_PATH[topic].publisher if topic in BY_PATH else "?")
        text += f"; the dynamics waits for {topic} of step {step} (from {who})"
    else:
        text += "; the dynamics itself stopped reporting"
    return text + "; every node was stopped"


def _wait_recorder(nodes: list[NodeProcess], timeout: float) -> None:
    """After the dynamics finished: wait until the recorder has every step and closed the
    bag, while watching the other nodes; name what the bag lacks if it does not finish."""
    recorder = _named(nodes, "recorder")
    deadline = time.monotonic() + timeout
    while recorder.process.poll() is None:
        for node in nodes:
            if node is not recorder and node.process.poll() not in (None, ExitCode.OK):
                raise RunError(_failed(node))
        if time.monotonic() > deadline:
            _stop(nodes)  # the recorder closes the bag and says what it lacks
            said = [line for line in _tail(recorder, 3).splitlines() if "bag incomplete" in line]
            said += [line for n in nodes for line in _tail(n, 5).splitlines() if "[ERROR]" in line or "[FATAL]" in line]
            raise RunError(
                f"the recorder did not finish writing the bag within {timeout:g} s after the last step"
                + "".join(f"\n{line}" for line in said)
            )
        time.sleep(0.05)
    if recorder.process.returncode != ExitCode.OK:
        raise RunError(_failed(recorder))


def _stop(nodes: list[NodeProcess]) -> None:
    """SIGINT every node still running, then SIGKILL what is left after 5 s."""
    for node in nodes:
        if node.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                node.process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 5.0
    for node in nodes:
        try:
            node.process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            node.process.kill()
            node.process.wait()


SUMMARY_UNITS = ("b1_fl", "b4_fl", "b8_fl")  # magnet units shown one by one (all are in the bag)


def summary(report: RunReport) -> str:
    """The ride summary as text: every point of a small rig; for the car the body points,
    bogies 1, 4 and 8, three magnet units and the worst of all units."""
    metrics = report.metrics
    units = [name for name in metrics if name.startswith("b") and name[1].isdigit()]
    shown = sorted(
        (name for name in metrics if name not in units and not _hidden_bogie(name)),
        key=lambda name: name.startswith("bogie"),  # car body first (stable: front, centre, rear)
    )
    rows = [(name, metrics[name]) for name in shown] + [(u, metrics[u]) for u in SUMMARY_UNITS if u in metrics]
    if units:
        worst = {key: max(metrics[u][key] for u in units) for key in METRIC_FIELDS}
        rows.append((f"units (max of {len(units)})", worst))
    head = (
        f"{'location':<18} {'W vert':>6} {'grade':<13} {'RMS z':>7} {'peak z':>7} {'disp z mm':>9} "
        f"{'Wb rms':>7} {'W lat':>6} {'RMS y':>7}"
    )
    lines = [head]
    for name, m in rows:
        w = m["sperling_vertical"]
        lines.append(
            f"{name:<18} {w:6.3f} {grade(w):<13} {m['rms_vertical_acceleration']:7.4f} "
            f"{m['peak_vertical_acceleration']:7.3f} {m['max_vertical_displacement'] * 1e3:9.3f} "
            f"{m['weighted_rms_vertical']:7.4f} {m['sperling_lateral']:6.3f} {m['rms_lateral_acceleration']:7.4f}"
        )
    lines.append(
        f"(accelerations in m/s^2; car-body limits, seed Sec. 4.3: peak < {PEAK_LIMIT} m/s^2, RMS < {RMS_LIMIT} m/s^2)"
    )
    return "\n".join(lines)


def _hidden_bogie(name: str) -> bool:
    return name.startswith("bogie") and name not in ("bogie1", "bogie4", "bogie8")
