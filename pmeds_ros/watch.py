"""The orchestrator's decisions while it starts, watches and ends a run: pure functions from
what it observed of the node processes (`Observed`, one per node, taken at one poll) to
keep waiting, done, or fail with a message. The polling loops, the clock and the logs are
the orchestrator's; nothing here waits, reads a file or touches a process.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from pmeds_ros.interface import status
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import BY_PATH, CONTROL_COMMAND, UNIT_KINEMATICS

DYNAMICS, RECORDER = "dynamics", "recorder"  # the node that owns simulated time; the bag's writer


@dataclass(frozen=True)
class Observed:
    """A node process as seen at one poll."""

    name: str
    returncode: int | None  # None while it runs
    ready: bool = False  # it reported status.Ready
    progress: status.Progress | None = None  # its latest progress line
    progress_count: int = 0  # progress lines so far
    waiting: status.Waiting | None = None  # what it reported waiting for last (the dynamics)
    stopped: bool = False  # its process is stopped (state T or t: SIGSTOP, a debugger)


@dataclass(frozen=True)
class Keep:
    """Nothing decided: poll again."""


@dataclass(frozen=True)
class Done:
    """What was waited for has happened."""


@dataclass(frozen=True)
class Fail:
    """The run fails with this message."""

    message: str


@dataclass(frozen=True)
class NodeFailed:
    """The run fails because node `node` stopped: the message is `context` and
    `failure(...)` of that node with its log's tail (which the caller reads)."""

    node: str
    context: str = ""


@dataclass(frozen=True)
class RecorderLate:
    """The recorder did not finish within `timeout` s: stop every node, then fail with
    `recorder_late(...)` of their logs' tails."""

    timeout: float


Decision = Keep | Done | Fail | NodeFailed | RecorderLate
KEEP, DONE = Keep(), Done()


def _named(nodes: Sequence[Observed], name: str) -> Observed:
    return next(n for n in nodes if n.name == name)


def failure(name: str, returncode: int | None, tail: str, log: Path) -> str:
    """A stopped node in words: how it stopped, the end of its log (indented lines, or "")
    and where the whole log is."""
    how = f"signal {-returncode}" if returncode is not None and returncode < 0 else f"exit status {returncode}"
    text = f"node {name} stopped with {how}" + (f"; its log ends:\n{tail}" if tail else "")
    return text + f"\n  (whole log: {log})"


def starting(nodes: Sequence[Observed], elapsed: float, timeout: float, lockstep: bool, domain: int) -> Decision:
    """While the nodes start (`elapsed` s of `timeout`): a node that stopped fails the run,
    all ready is done; past the timeout the missing nodes are named (only the dynamics
    missing in a lockstep run: no controller)."""
    if elapsed < timeout:
        for node in nodes:
            if node.returncode is not None:
                return NodeFailed(node.name, "while starting: ")
        return DONE if all(n.ready for n in nodes) else KEEP
    missing = [n.name for n in nodes if not n.ready]
    if lockstep and missing == [DYNAMICS]:
        return Fail(
            f"no controller appeared within {timeout:g} s: a lockstep run waits for one that publishes "
            f"{CONTROL_COMMAND.path} and listens to {UNIT_KINEMATICS.path} in ROS domain {domain}; start yours "
            "there, or use --start-skyhook GAIN, or --controller latest (or none)"
        )
    return Fail(f"nodes not up after {timeout:g} s: {', '.join(missing)} (their topics did not connect)")


@dataclass
class StallClock:
    """How long the dynamics' progress count has stood still (the orchestrator's wall clock, s).

    A node that resumes after being stopped restarts the clock: the graph then gets a whole
    stall timeout to catch up (a reliable writer resends what a paused reader missed at its
    next heartbeat, every 0.1 s in the rig's DDS profile, and a long backlog may take a few rounds), so a
    pause shorter than the stall timeout never ends the run, while a node stopped for longer
    still does, named (`stalled`)."""

    seen: int
    moved: float  # when it last changed
    stopped: frozenset[str] = frozenset()  # the nodes stopped at the last look

    def still(self, count: int, now: float, stopped: frozenset[str] = frozenset()) -> float:
        """Seconds without progress at `now`, given the progress count and the nodes
        stopped then (0 if it moved or a node resumed)."""
        if count != self.seen or self.stopped - stopped:
            self.seen, self.moved = count, now
        self.stopped = stopped
        return now - self.moved


def running(nodes: Sequence[Observed], still: float, stall_timeout: float) -> Decision:
    """While the dynamics steps: its exit ends the watch (done with exit status OK), any
    other node's exit but the recorder's fails the run, so does progress standing still
    for more than `stall_timeout` s, and the recorder's exit with an error."""
    dynamics, recorder = _named(nodes, DYNAMICS), _named(nodes, RECORDER)
    if dynamics.returncode is not None:
        return DONE if dynamics.returncode == ExitCode.OK else NodeFailed(DYNAMICS)
    for node in nodes:
        if node is not dynamics and node is not recorder and node.returncode is not None:
            return NodeFailed(node.name)
    if still > stall_timeout:
        return Fail(stalled(dynamics, stall_timeout, [n.name for n in nodes if n.stopped]))
    if recorder.returncode is not None and recorder.returncode != 0:
        return NodeFailed(RECORDER)
    return KEEP


def stalled(dynamics: Observed, timeout: float, stopped: Sequence[str] = ()) -> str:
    """A run without progress for `timeout` s: the nodes whose processes are `stopped`
    (those to blame, whatever the others wait for), and what the dynamics last said it
    waits for."""
    t = dynamics.progress.time if dynamics.progress is not None else 0.0
    text = f"no progress for {timeout:g} s at simulated t = {t:g} s: "
    if stopped:
        verb = "is" if len(stopped) == 1 else "are"
        text += f"{' and '.join(stopped)} {verb} stopped (process state T: SIGSTOP or a debugger)"
    else:
        text += "a node hangs"
    if dynamics.waiting is not None:
        topic, step = dynamics.waiting.topic, dynamics.waiting.step
        who = dynamics.waiting.source or (BY_PATH[topic].publisher if topic in BY_PATH else "?")
        text += f"; the dynamics waits for {topic} of step {step} (from {who})"
    else:
        text += "; the dynamics itself stopped reporting"
    return text + "; every node was stopped"


def finishing(nodes: Sequence[Observed], elapsed: float, timeout: float) -> Decision:
    """After the last step, while the recorder writes the rest of the bag (`elapsed` s of
    `timeout`): its exit is done (with exit status OK), another node's exit with an error
    fails the run, and so does the recorder not finishing in time."""
    recorder = _named(nodes, RECORDER)
    if recorder.returncode is not None:
        return DONE if recorder.returncode == ExitCode.OK else NodeFailed(RECORDER)
    for node in nodes:
        if node is not recorder and node.returncode not in (None, ExitCode.OK):
            return NodeFailed(node.name)
    return RecorderLate(timeout) if elapsed > timeout else KEEP


def recorder_late(timeout: float, recorder_tail: str, tails: Sequence[str]) -> str:
    """The recorder did not finish within `timeout` s: with what it said the bag lacks (in
    the last lines of its log, `recorder_tail`) and every error line of the nodes' logs'
    last lines (`tails`), once they were stopped."""
    said = [line for line in recorder_tail.splitlines() if "bag incomplete" in line]
    said += [line for tail in tails for line in tail.splitlines() if "[ERROR]" in line or "[FATAL]" in line]
    return f"the recorder did not finish writing the bag within {timeout:g} s after the last step" + "".join(
        f"\n{line}" for line in said
    )
