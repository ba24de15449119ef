"""How a node process runs: rclpy set-up, the fast loop serving the node's data
subscriptions, the exit status, and the process's peak memory reported as it exits."""

from __future__ import annotations

import contextlib
import cProfile
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn, Protocol

import rclpy
from rclpy.callback_groups import CallbackGroup
from rclpy.event_handler import EventHandler
from rclpy.executors import (
    ConditionReachedException,
    Executor,
    ExternalShutdownException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
)
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.subscription import Subscription

from pmeds_ros.errors import RigError, UsageError
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.status import PeakRss, peak_rss, report
from pmeds_ros.nodes.base import RigNode
from pmeds_ros.nodes.supervision import PARENT_ENV, die_with_parent


class LoopOnly(CallbackGroup):
    """A callback group that no executor runs: its entities are served by a FastLoop."""

    def can_execute(self, entity: object) -> bool:
        return False

    def beginning_execution(self, entity: object) -> bool:
        return False

    def ending_execution(self, entity: object) -> None:
        pass


class FastLoop:
    """Spin a node with its data subscriptions served from a dedicated wait set.

    rclpy's executors rebuild their wait set in Python on every callback, which costs a few
    hundred microseconds per message; the lockstep exchanges several messages per block.
    This loop waits on the data subscriptions (and SIGINT) directly and takes their
    messages, the way rclpy's own `wait_for_message` does, and at least every
    `service_period` s lets the node's executor handle everything it has ready (parameter
    services, timers). Callbacks are the subscriptions' own, whichever path takes the message.
    `events` (the data subscriptions' matched events, `base.PublisherCheck`, which the node
    keeps out of its executor) are served here, before the data: a stranger's match is
    seen before its first sample is used. The data subscriptions are this loop's alone
    while it lives (`LoopOnly`): the node's executor, serving parameters and timers, would
    otherwise take a sample whose publisher's match this loop has not served yet (seen: a
    stranger's latched final report recorded while the recorder was starting).
    """

    def __init__(
        self,
        node: Node,
        subscriptions: Sequence[Subscription],
        service_period: float = 0.05,
        events: Sequence[EventHandler] = (),
    ):
        self.node = node
        self.subs = list(subscriptions)
        self.groups = [sub.callback_group for sub in self.subs]  # given back by destroy()
        self.only = LoopOnly()
        for sub in self.subs:
            self.only.add_entity(sub)
            sub.callback_group = self.only
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self.events = list(events)
        self.wait_set = rclpy_implementation.WaitSet(len(self.subs), 1, 0, 0, 0, len(self.events), node.context.handle)
        self.guard = SignalHandlerGuardCondition(context=node.context)
        self.service_period = service_period
        self.last_service = 0.0

    def spin_once(self, timeout: float = 0.05) -> bool:
        """Wait up to `timeout` s for data and handle it; False once SIGINT arrived."""
        now = time.monotonic()
        if now - self.last_service >= self.service_period:
            self.serve()
            self.last_service = now
        ws = self.wait_set
        ws.clear_entities()
        for sub in self.subs:
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self.guard.handle)
        for handler in self.events:
            handler.add_to_wait_set(ws)
        ws.wait(int(timeout * 1e9))
        if self.guard.handle.pointer in ws.get_ready_entities("guard_condition"):
            return False
        for handler in self.events:
            if handler.is_ready(ws):
                event = handler.take_data()
                if event is not None:
                    handler.callback(event)
        ready = ws.get_ready_entities("subscription")
        for sub in self.subs:
            if sub.handle.pointer in ready:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is not None:
                    sub.callback(taken[0])
        return True

    def serve(self) -> None:
        """Handle every callback the node's executor finds ready, each once (a parameter
        request waits for one service period at most, whatever else is ready: one callback
        per period, as `spin_once` gives, left a request behind the data subscriptions and
        timers that are ready at every turn of a run at full speed)."""
        while True:
            try:
                handler, _, _ = self.executor.wait_for_ready_callbacks(timeout_sec=0.0)
            except (TimeoutException, ShutdownException, ConditionReachedException):
                return  # all that one wait found is handled
            handler()
            error = handler.exception()
            if error is not None:
                raise error

    def destroy(self) -> None:
        for sub, group in zip(self.subs, self.groups, strict=True):
            sub.callback_group = group
        self.guard.destroy()
        self.executor.remove_node(self.node)
        self.executor.shutdown(timeout_sec=0.0)


class Loop(Protocol):
    """What spins a node: `FastLoop`, or an `ExecutorLoop` (`make_loop`)."""

    def spin_once(self, timeout: float = 0.05) -> bool: ...

    def destroy(self) -> None: ...


class ExecutorLoop:
    """Spin a node with an rclpy executor serving everything, its data subscriptions and
    their matched events too (`events`, which `RigNode.subscribe` keeps out of the node's
    waitables for the FastLoop: here they are the node's again while the loop lives). For
    measurement only (`SPIN_ENV`, `pmeds-ros bench graph|car --executors`): the
    EventsExecutor registers a node's subscriptions before its waitables, so a stranger's
    sample waiting as it starts is taken before the stranger's match is served, which the
    FastLoop never does, and an error raised in a matched event's callback crashes it
    (docs/benchmarks.md)."""

    def __init__(self, node: Node, executor: Executor, events: Sequence[EventHandler] = ()):
        self.node, self.executor, self.events = node, executor, list(events)
        for handler in self.events:
            node.add_waitable(handler)
        executor.add_node(node)

    def spin_once(self, timeout: float = 0.05) -> bool:
        """Handle one callback, waiting up to `timeout` s; False once rclpy is shut down."""
        self.executor.spin_once(timeout_sec=timeout)
        return self.node.context.ok()

    def destroy(self) -> None:
        for handler in self.events:
            self.node.remove_waitable(handler)
        self.executor.remove_node(self.node)
        self.executor.shutdown(timeout_sec=0.0)


SPIN_ENV = "PMEDS_ROS_SPIN"  # what spins the nodes: one of SPINNERS (measurement only)
SPINNERS = ("fastloop", "single", "events")  # FastLoop, SingleThreadedExecutor, EventsExecutor


def make_loop(node: Node, subscriptions: Sequence[Subscription], events: Sequence[EventHandler] = ()) -> Loop:
    """What spins `node`: a FastLoop serving `subscriptions` and their matched `events`, or
    with the environment variable PMEDS_ROS_SPIN=single|events rclpy's SingleThreadedExecutor
    or its EventsExecutor serving everything (to measure them against it: docs/benchmarks.md)."""
    spinner = os.environ.get(SPIN_ENV, SPINNERS[0])
    if spinner == "single":
        return ExecutorLoop(node, SingleThreadedExecutor(context=node.context), events)
    if spinner == "events":
        return ExecutorLoop(node, EventsExecutor(context=node.context), events)
    if spinner != SPINNERS[0]:
        raise UsageError(f"{SPIN_ENV}={spinner}: the spinners are {', '.join(SPINNERS)}")
    return FastLoop(node, subscriptions, events=events)


def spin(node: RigNode) -> bool:
    """Run `node` with its loop (`make_loop`) until SIGINT, shutdown or `node.finished()`;
    False when SIGINT ended it."""
    loop = make_loop(node, node.data_subscriptions(), node.data_events)
    try:
        while rclpy.ok() and not node.finished():
            if not loop.spin_once(0.05):
                return False
        return True
    finally:
        loop.destroy()


PROFILE_ENV = "PMEDS_ROS_PROFILE"  # a folder: each node writes its cProfile statistics there


def run_node(factory: Callable[[], RigNode], argv: list[str] | None = None) -> int:
    """A node process's main: init rclpy, build the node, spin it until it has finished or
    SIGINT, and return its `on_exit(interrupted)` status. An error of the rig's family
    (`RigError`) raised while building or running the node is the one way a node fails:
    it is logged as a fatal line (`RigNode.on_error`; on stderr if the node was not built)
    and its class's `exit_code` is the status. Last, with everything shut down, it prints
    the process's peak resident memory as a `PeakRss` status line for the orchestrator.
    With the environment variable PMEDS_ROS_PROFILE=DIR the node runs under cProfile and
    writes DIR/<module>.prof (a development tool: profiling slows the node).
    A node process an orchestrator started (PMEDS_ROS_PARENT_PID) then ends at once
    (`exit_now`) instead of returning."""
    folder = os.environ.get(PROFILE_ENV)
    if folder:
        profiler = cProfile.Profile()
        try:
            code = profiler.runcall(_run_node, factory, argv)
        finally:
            name = Path(sys.argv[0]).stem if sys.argv and sys.argv[0] else "node"
            Path(folder).mkdir(parents=True, exist_ok=True)
            profiler.dump_stats(str(Path(folder) / f"{name}.prof"))
    else:
        code = _run_node(factory, argv)
    if os.environ.get(PARENT_ENV):
        exit_now(code)
    return code


def exit_now(code: int) -> NoReturn:
    """End the process with status `code` once its output is flushed, without the
    interpreter's teardown. By then the node has done all it had to (its bag closed, its
    DDS participant deleted: `_run_node`), and the teardown is pure cost: freeing every
    module (numpy, scipy, rclpy: 0.1-0.5 s of CPU per process) and Fast DDS's static
    destructors (one sleeps 100 ms). With five nodes ending at once on two cores, the
    niced ones (metrics, recorder) got the CPU last and lingered 2-3 s after their
    orchestrator died; ended this way each is gone within a few tenths of a second
    (`pmeds-ros bench teardown`)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def _run_node(factory: Callable[[], RigNode], argv: list[str] | None) -> int:
    node = None
    interrupted = False
    code = int(ExitCode.OK)
    try:
        die_with_parent()  # before rclpy starts
        rclpy.init(args=argv if argv is not None else sys.argv)
        node = factory()
        interrupted = not spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    except RigError as exc:  # the one place a node's error becomes a fatal line and a status
        if node is not None:
            node.on_error(exc)
        else:
            print(exc, file=sys.stderr)
        code = int(exc.exit_code)
    except SystemExit as exc:  # sys.exit(status) in a node's code
        if isinstance(exc.code, int):
            code = exc.code
        else:
            print(exc.code, file=sys.stderr)
            code = int(ExitCode.FAILED)
    finally:
        ignore_interrupts()
        if node is not None:
            if code == ExitCode.OK:
                code = int(node.on_exit(interrupted))
            node.destroy_node()
        rclpy.try_shutdown()
        # delete the DDS participant now (it tells the others it left and frees its shared
        # memory), not at the interpreter's teardown, which `exit_now` skips
        rclpy.utilities.get_default_context().destroy()
    if node is None and interrupted:
        code = int(ExitCode.INTERRUPTED)
    report_peak_rss()
    return code


def ignore_interrupts() -> None:
    """Ignore SIGINT from here on (main thread only). rclpy's handler ends the spin through
    its guard condition and also passes the signal on to Python's, whose KeyboardInterrupt
    may come a moment later, once the node is already in `on_exit`: seen with a recorder
    resumed (SIGCONT) with the orchestrator's SIGINT pending, whose bag was then never
    closed. A stopping node finishes its exit; the orchestrator SIGKILLs it if it takes
    too long."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def report_peak_rss() -> None:
    """Print this process's peak RSS (`status.peak_rss`) as a status line; nothing where it
    cannot be measured, and nothing if stdout is gone (the orchestrator died)."""
    rss = peak_rss()
    if rss is not None and rss > 0:
        with contextlib.suppress(OSError, ValueError):
            report(PeakRss(rss))
