"""A hostile pass over the rig as a user and a stranger in its ROS domain would try it:
signals, pauses up to the stall timeout, foreign publishers on every topic, a full disk,
bad bags, hostile YAML and bad options. Each attempt runs the real command line; the
verdict checks three things the rig promises whatever happens:

- no wrong number with exit 0: a run that exits 0 printed the same summary as an
  undisturbed run of the same scenario (and its bag is complete);
- no traceback in anything printed;
- nothing left running: no node process of the attempt's ROS domain outlives it.

Not a test (it takes about 20 minutes); run it by hand and read its table:

    python tests/faults/hostile_pass.py [--only NAME ...] [--keep DIR]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pmeds_ros.bagio import bag_problem
from tests.conftest import node_pids, wait_for_step

PYTHON = sys.executable
RUN = ["run.duration=10"]  # the single unit, long enough to be disturbed mid-run
PLAY = [PYTHON, "-m", "pmeds_ros.cli", "play"]
NODES = ("dynamics", "force", "track", "metrics", "recorder")


@dataclass
class Outcome:
    code: int
    out: str
    domain: int | None = None
    bag: Path | None = None
    expect_summary: bool = False  # exit 0 must then print the reference summary


def summary_of(text: str) -> list[str]:
    """The printed ride table (its header and rows), or [] if none."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("location"):
            rows = [line]
            for row in lines[i + 1 :]:
                if not row or row.startswith("("):
                    break
                rows.append(row)
            return rows
    return []


def cli(*args: str, env: dict[str, str] | None = None, timeout: float = 600) -> Outcome:
    result = subprocess.run(
        [PYTHON, "-m", "pmeds_ros.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
        check=False,
    )
    return Outcome(result.returncode, result.stdout + result.stderr)


def free_domain() -> int:
    return random.randint(60, 101)


def start(*args: str, domain: int) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [PYTHON, "-m", "pmeds_ros.cli", "run", *args, "--domain-id", str(domain)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def wait_for_nodes(domain: int, count: int = 5, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while len(node_pids(domain, "pmeds_ros.nodes")) < count and time.monotonic() < deadline:
        time.sleep(0.2)


def wait_for_stepping(domain: int, run: subprocess.Popen[str]) -> None:
    """Until the run has reached step 300 (a probe on /pmeds/run_status)."""
    wait_for_step(domain, run, 300)


def finish(process: subprocess.Popen[str], domain: int, bag: Path | None, summary: bool) -> Outcome:
    out, _ = process.communicate(timeout=900)
    return Outcome(process.returncode, out, domain, bag, summary)


# ---- the attempts ---------------------------------------------------------------------------


def signal_orchestrator(signum: int) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        domain = free_domain()
        run = start(*RUN, "--bag-dir", str(work), "--name", "r", domain=domain)
        wait_for_stepping(domain, run)
        run.send_signal(signum)
        return finish(run, domain, work / "r", False)

    return attempt


def kill_node(node: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        domain = free_domain()
        run = start(*RUN, "--bag-dir", str(work), "--name", "r", domain=domain)
        wait_for_stepping(domain, run)
        for pid in node_pids(domain, f"pmeds_ros.nodes.{node}"):
            os.kill(pid, signal.SIGKILL)
        out = finish(run, domain, work / "r", False)
        if out.code != 0 and node not in out.out:
            out.out += f"\n[hostile pass] the failure does not name the killed node {node}"
            out.code = -1000
        return out

    return attempt


def pause_node(node: str, seconds: float, *extra: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        domain = free_domain()
        run = start("run.duration=20", *extra, "--bag-dir", str(work), "--name", "r", domain=domain)
        wait_for_stepping(domain, run)
        pids = node_pids(domain, f"pmeds_ros.nodes.{node}")
        for pid in pids:
            os.kill(pid, signal.SIGSTOP)
        time.sleep(seconds)
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
        return finish(run, domain, work / "r", True)

    return attempt


INTRUDER = r"""
import sys, time, rclpy
from pmeds_ros.interface.topics import BY_PATH
from pmeds_ros.nodes.base import message_class, qos_profile
topic = BY_PATH[sys.argv[1]]
rclpy.init()
node = rclpy.create_node("intruder")
cls = message_class(topic.type)
msg = cls()
for field, value in (("final", True), ("step", 999000), ("n_steps", 10), ("state", 2), ("consumer", "metrics")):
    if hasattr(msg, field):
        setattr(msg, field, value)
if hasattr(msg, "sperling_vertical"):
    msg.location = ["body", "magnet"]
    for name in ("sperling_vertical", "rms_vertical_acceleration", "peak_vertical_acceleration"):
        setattr(msg, name, [0.123, 0.123])
pub = node.create_publisher(cls, topic.path, qos_profile(topic.qos))
print("ready", flush=True)
while True:
    pub.publish(msg)
    rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.05)
"""


def foreign_publisher(path: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        domain = free_domain()
        env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
        intruder = subprocess.Popen([PYTHON, "-c", INTRUDER, path], env=env, stdout=subprocess.PIPE, text=True)
        try:
            assert intruder.stdout is not None
            intruder.stdout.readline()
            run = start("run.duration=3", "--bag-dir", str(work), "--name", "r", domain=domain)
            return finish(run, domain, work / "r", True)
        finally:
            intruder.kill()
            intruder.wait()

    return attempt


def replay_beside(work: Path) -> Outcome:
    """`pmeds-ros play` of another run's bag, ride metrics only, into the run's domain."""
    other = cli("run", "run.duration=2", "vehicle.damped=false", "--bag-dir", str(work), "--name", "other", "--quiet")
    if other.code != 0:
        return other
    domain = free_domain()
    run = start("run.duration=3", "--bag-dir", str(work), "--name", "r", domain=domain)
    wait_for_nodes(domain)
    play = subprocess.Popen(
        [*PLAY, str(work / "other"), "--topics", "/pmeds/ride_metrics", "--domain-id", str(domain), "--rate", "0.5"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        return finish(run, domain, work / "r", True)
    finally:
        play.kill()
        play.wait()


def full_disk(work: Path) -> Outcome:
    """The bag on a 12 MiB tmpfs (in a user and mount namespace of its own) that a filler
    fills once the run is going: room enough at the preflight, none a few seconds on."""
    probe = subprocess.run(["unshare", "-rm", "true"], capture_output=True, check=False)
    if probe.returncode != 0:
        return Outcome(0, "[hostile pass] skipped: unshare -rm is not allowed here")
    small = work / "small"
    script = (
        f"mkdir -p {small} && mount -t tmpfs -o size=12m tmpfs {small} && "
        f"(sleep 8; dd if=/dev/zero of={small}/filler bs=1M count=64 2>/dev/null) & "
        f"{PYTHON} -m pmeds_ros.cli run run.duration=30 --bag-dir {small} --name r; "
        f'code=$?; wait; {PYTHON} -c "from pathlib import Path; import sys; '
        f"from pmeds_ros.bagio import bag_problem; "
        f"print('[hostile pass] bag problem:', bag_problem(Path(sys.argv[1])))\" {small}/r; exit $code"
    )
    result = subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, check=False)
    out = Outcome(result.returncode, result.stdout + result.stderr)
    if "bag problem: None" in out.out or "disk" not in out.out:
        out.out += "\n[hostile pass] the bag is not marked incomplete for a full disk"
        out.code = -1000
    return out


def reference_bag(work: Path) -> Path:
    bag = work / "ref"
    if not bag.exists():
        result = cli("run", "run.duration=2", "--bag-dir", str(work), "--name", "ref", "--quiet")
        assert result.code == 0, result.out
    return bag


def bad_bag(kind: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        source = reference_bag(work.parent / "shared")
        bag = work / "bad"
        shutil.copytree(source, bag, ignore=shutil.ignore_patterns("analysis"))
        mcap = next(bag.glob("*.mcap"))
        data = bytearray(mcap.read_bytes())
        if kind == "flipped":
            middle = len(data) // 2
            data[middle : middle + 8] = bytes(b ^ 0xFF for b in data[middle : middle + 8])
        elif kind == "truncated":
            data = data[: len(data) // 2]
        elif kind == "eight bytes":
            data = data[:8]
        elif kind == "length":
            data[8 + 1 : 8 + 9] = (2**63 - 1).to_bytes(8, "little")
        elif kind == "no metadata":
            (bag / "metadata.yaml").unlink()
        mcap.write_bytes(bytes(data))
        analysed = cli("analyze", str(bag))
        played = cli("play", str(bag), "--domain-id", str(free_domain()), timeout=120)
        code = analysed.code if analysed.code != 0 else played.code
        if analysed.code == 0 or played.code == 0:
            code = 0  # a corrupted bag accepted: a wrong number may follow
        return Outcome(code, analysed.out + played.out)

    return attempt


def hostile_yaml(text: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        scenario = work / "hostile.yaml"
        scenario.write_text(text)
        out = cli("run", str(scenario), "--bag-dir", str(work), "--name", "r", timeout=120)
        if len(out.out) > 20_000:
            out.out = out.out[:2000] + f"\n[hostile pass] the error is {len(out.out)} characters long"
            out.code = -1000
        return out

    return attempt


def options(*args: str) -> Callable[[Path], Outcome]:
    def attempt(work: Path) -> Outcome:
        out = cli(*args, "--bag-dir", str(work / "bags"), timeout=120)
        if out.code != 2:
            out.out += f"\n[hostile pass] expected exit 2 before any node, got {out.code}"
            out.code = -1000 if out.code == 0 else out.code
        return out

    return attempt


ALIAS_BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True)
)
DEEP = "run:\n  duration: " + "[" * 5000 + "]" * 5000 + "\n"
HUGE = "run:\n  name: " + "x" * 20_000_000 + "\n"

ATTEMPTS: dict[str, Callable[[Path], Outcome]] = {
    **{f"orchestrator {s.name}": signal_orchestrator(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)},
    "orchestrator SIGKILL": signal_orchestrator(signal.SIGKILL),
    **{f"SIGKILL {n}": kill_node(n) for n in NODES},
    **{f"pause {n} 25 s": pause_node(n, 25) for n in NODES},
    "pause recorder past a 10 s stall timeout": pause_node("recorder", 20, "--stall-timeout", "10"),
    **{
        f"stranger on {p}": foreign_publisher(p)
        for p in (
            "/clock",
            "/pmeds/unit_kinematics",
            "/pmeds/track_excitation",
            "/pmeds/magnet_forces",
            "/pmeds/vehicle_state",
            "/pmeds/ride_metrics",
            "/pmeds/run_config",
            "/pmeds/run_status",
            "/pmeds/consumer_progress",
        )
    },
    "replayed ride metrics beside a run": replay_beside,
    "full disk": full_disk,
    **{f"bad bag: {k}": bad_bag(k) for k in ("flipped", "truncated", "eight bytes", "length", "no metadata")},
    **{f"stranger (again) on /pmeds/ride_metrics {i}": foreign_publisher("/pmeds/ride_metrics") for i in range(2)},
    "yaml alias bomb": hostile_yaml(ALIAS_BOMB),
    "yaml nested 5000 deep": hostile_yaml(DEEP),
    "yaml 20 MB value": hostile_yaml(HUGE),
    "yaml not a mapping": hostile_yaml("- 1\n- 2\n"),
    "yaml nan duration": hostile_yaml("run:\n  duration: .nan\n"),
    "--rate nan": options("run", "--rate", "nan"),
    "--rate inf": options("run", "--rate", "inf"),
    "--name ''": options("run", "--name", ""),
    "--name of 300 characters": options("run", "--name", "n" * 300),
    "--thin-state 0": options("run", "--thin-state", "0"),
    "play --domain-id 500": options("play", "bags/none", "--domain-id", "500"),
}


def verdict(name: str, outcome: Outcome, reference: list[str]) -> list[str]:
    """What went wrong, in words; [] if the attempt held."""
    wrong = []
    if "Traceback" in outcome.out:
        wrong.append("a traceback was printed")
    if outcome.bag is not None:
        logs = sorted(outcome.bag.parent.glob(f"{outcome.bag.name}.run/*.log"))
        shown = [log.name for log in logs if "Traceback" in log.read_text(errors="replace")]
        if shown:
            wrong.append(f"a traceback in {', '.join(shown)}")
    if outcome.code == -1000:
        wrong.append(outcome.out.splitlines()[-1])
    if outcome.domain is not None:
        deadline = time.monotonic() + 5
        while node_pids(outcome.domain, "pmeds_ros.nodes") and time.monotonic() < deadline:
            time.sleep(0.2)
        left = node_pids(outcome.domain, "pmeds_ros.nodes")
        if left:
            wrong.append(f"nodes left running: {left}")
            for pid in left:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
    if outcome.code == 0 and outcome.expect_summary:
        printed = summary_of(outcome.out)
        if printed != reference[: len(printed)] or not printed:
            wrong.append("exit 0 with a summary unlike the undisturbed run's")
        if outcome.bag is not None and bag_problem(outcome.bag) is not None:
            wrong.append(f"exit 0 with an incomplete bag: {bag_problem(outcome.bag)}")
    return wrong


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="*", help="run only the attempts whose name contains one of these")
    parser.add_argument("--keep", type=Path, help="keep the attempts' folders here")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    root = Path(args.keep or tempfile.mkdtemp(prefix="hostile-"))
    references = {}
    for duration in ("3", "20"):
        ref = cli("run", f"run.duration={duration}", "--bag-dir", str(root / "shared"), "--name", f"clean{duration}")
        assert ref.code == 0, ref.out
        references[duration] = summary_of(ref.out)
    chosen = [n for n in ATTEMPTS if not args.only or any(o in n for o in args.only)]
    failures = 0
    print(f"{'attempt':<45} {'exit':>5} {'s':>6}  verdict")
    for i, name in enumerate(chosen):
        work = root / f"{i:02d}"
        work.mkdir(parents=True)
        started = time.monotonic()
        try:
            outcome = ATTEMPTS[name](work)
        except Exception as exc:  # the pass goes on; the attempt counts as failed
            outcome = Outcome(-1000, f"[hostile pass] the attempt itself failed: {exc!r}")
        (work / "output.txt").write_text(outcome.out)
        reference = references["20" if name.startswith("pause") else "3"]
        wrong = verdict(name, outcome, reference)
        failures += bool(wrong)
        last = next((line for line in reversed(outcome.out.splitlines()) if line.strip()), "")
        said = "; ".join(wrong) if wrong else "held: " + last[:110]
        print(f"{name:<45} {outcome.code:>5} {time.monotonic() - started:>6.1f}  {said}", flush=True)
    print(f"{len(chosen)} attempts, {failures} failed; outputs in {root}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
