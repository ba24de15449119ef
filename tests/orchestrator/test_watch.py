"""The orchestrator's start / watch / stall / finish decisions on plain observations of the
node processes (pmeds_ros.watch): no process, no clock."""

from __future__ import annotations

from pathlib import Path

from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.status import Progress, Waiting
from pmeds_ros.watch import (
    DONE,
    KEEP,
    Fail,
    NodeFailed,
    Observed,
    RecorderLate,
    StallClock,
    failure,
    finishing,
    recorder_late,
    running,
    stalled,
    starting,
)

NAMES = ("recorder", "metrics", "track", "forces", "dynamics")


def graph(**changes: Observed) -> list[Observed]:
    """The rig's nodes, all up and running, with some replaced."""
    return [changes.get(n, Observed(n, None, ready=True)) for n in NAMES]


def test_starting_waits_until_every_node_is_ready() -> None:
    assert starting(graph(), 0.1, 60.0, False, 7) == DONE
    assert starting(graph(metrics=Observed("metrics", None)), 0.1, 60.0, False, 7) == KEEP


def test_a_node_that_died_while_starting_is_named() -> None:
    nodes = graph(forces=Observed("forces", 1))
    assert starting(nodes, 0.1, 60.0, False, 7) == NodeFailed("forces", "while starting: ")


def test_nodes_not_up_in_time_are_named() -> None:
    nodes = graph(metrics=Observed("metrics", None), dynamics=Observed("dynamics", None))
    assert starting(nodes, 60.0, 60.0, True, 7) == Fail(
        "nodes not up after 60 s: metrics, dynamics (their topics did not connect)"
    )


def test_a_lockstep_run_without_controller_says_so() -> None:
    decision = starting(graph(dynamics=Observed("dynamics", None)), 40.0, 40.0, True, 7)
    assert isinstance(decision, Fail)
    assert decision.message.startswith("no controller appeared within 40 s: a lockstep run waits for one that")
    assert "in ROS domain 7" in decision.message and "--start-skyhook GAIN" in decision.message
    # the same missing node without lockstep: just not up
    assert starting(graph(dynamics=Observed("dynamics", None)), 40.0, 40.0, False, 7) == Fail(
        "nodes not up after 40 s: dynamics (their topics did not connect)"
    )


def test_a_node_that_stopped_is_described_with_its_log() -> None:
    log = Path("/runs/a.run/forces.log")
    assert failure("forces", 1, "    boom", log) == (
        "node forces stopped with exit status 1; its log ends:\n    boom\n  (whole log: /runs/a.run/forces.log)"
    )
    assert (
        failure("metrics", -9, "", log) == "node metrics stopped with signal 9\n  (whole log: /runs/a.run/forces.log)"
    )


def test_running_until_the_dynamics_exits_and_its_status() -> None:
    assert running(graph(), 0.0, 30.0) == KEEP
    assert running(graph(dynamics=Observed("dynamics", int(ExitCode.OK))), 0.0, 30.0) == DONE
    assert running(graph(dynamics=Observed("dynamics", 4)), 0.0, 30.0) == NodeFailed("dynamics")
    # the dynamics' end counts first: the others are stopped after it anyway
    both = graph(dynamics=Observed("dynamics", 0), track=Observed("track", 1))
    assert running(both, 99.0, 30.0) == DONE


def test_a_node_that_died_mid_run_is_named() -> None:
    assert running(graph(track=Observed("track", -9)), 0.0, 30.0) == NodeFailed("track")
    assert running(graph(metrics=Observed("metrics", 0)), 0.0, 30.0) == NodeFailed("metrics")  # even with status 0


def test_the_recorder_failing_fails_the_run_and_its_clean_exit_does_not() -> None:
    assert running(graph(recorder=Observed("recorder", int(ExitCode.DATA_LOSS))), 0.0, 30.0) == NodeFailed("recorder")
    assert running(graph(recorder=Observed("recorder", 0)), 0.0, 30.0) == KEEP  # it has it all already


def test_a_stall_without_a_waiting_report() -> None:
    dynamics = Observed("dynamics", None, True, Progress(12.5, 1.0), 125)
    decision = running(graph(dynamics=dynamics), 30.5, 30.0)
    assert decision == Fail(
        "no progress for 30 s at simulated t = 12.5 s: a node hangs; the dynamics itself stopped reporting; "
        "every node was stopped"
    )
    assert running(graph(dynamics=dynamics), 29.9, 30.0) == KEEP


def test_a_stall_blames_the_stopped_node_whatever_the_dynamics_waits_for() -> None:
    """The dynamics paused: the forces wait for its kinematics and it reports waiting for
    nothing new; a node stopped (SIGSTOP) is the one to name."""
    waiting = Waiting("/pmeds/magnet_forces", 300, 31.0, "forces")
    dynamics = Observed("dynamics", None, True, Progress(3.0, 1.0), 30, waiting, stopped=True)
    decision = running(graph(dynamics=dynamics), 30.5, 30.0)
    assert decision == Fail(
        "no progress for 30 s at simulated t = 3 s: dynamics is stopped (process state T: SIGSTOP or a "
        "debugger); the dynamics waits for /pmeds/magnet_forces of step 300 (from forces); every node was stopped"
    )
    two = graph(
        recorder=Observed("recorder", None, True, stopped=True), metrics=Observed("metrics", None, True, stopped=True)
    )
    assert "recorder and metrics are stopped" in str(running(two, 31.0, 30.0))


def test_a_stall_names_the_topic_and_who_holds_it() -> None:
    named = Waiting("/pmeds/consumer_progress", 4000, 31.0, "scene")
    dynamics = Observed("dynamics", None, True, Progress(4.0, 1.0), 40, named)
    assert stalled(dynamics, 30.0) == (
        "no progress for 30 s at simulated t = 4 s: a node hangs; the dynamics waits for "
        "/pmeds/consumer_progress of step 4000 (from scene); every node was stopped"
    )
    # without a source: the topic's publisher by the topic table
    unnamed = Observed("dynamics", None, True, None, 0, Waiting("/pmeds/magnet_forces", 30, 5.0))
    assert "waits for /pmeds/magnet_forces of step 30 (from forces)" in stalled(unnamed, 5.0)
    assert "at simulated t = 0 s" in stalled(unnamed, 5.0)
    assert "(from ?)" in stalled(Observed("dynamics", None, waiting=Waiting("/elsewhere", 1, 5.0)), 5.0)


def test_the_stall_clock_counts_from_the_last_progress() -> None:
    clock = StallClock(0, 100.0)
    assert clock.still(0, 110.0) == 10.0
    assert clock.still(3, 111.0) == 0.0  # moved
    assert clock.still(3, 150.0) == 39.0


def test_a_node_that_resumes_restarts_the_stall_clock() -> None:
    """A pause shorter than the stall timeout leaves the graph a whole timeout to catch up."""
    clock = StallClock(0, 100.0)
    assert clock.still(0, 125.0, frozenset({"metrics"})) == 25.0  # stopped: the clock runs (a stall names it)
    assert clock.still(0, 125.5) == 0.0  # resumed
    assert clock.still(0, 150.0) == 24.5
    assert clock.still(0, 151.0, frozenset({"recorder"})) == 25.5  # another one stopped: it runs on


def test_finishing_until_the_recorder_closes_the_bag() -> None:
    after = graph(dynamics=Observed("dynamics", 0))
    assert finishing(after, 1.0, 30.0) == KEEP
    assert finishing(after, 30.5, 30.0) == RecorderLate(30.0)
    done = graph(dynamics=Observed("dynamics", 0), recorder=Observed("recorder", 0))
    assert finishing(done, 1.0, 30.0) == DONE
    lost = graph(dynamics=Observed("dynamics", 0), recorder=Observed("recorder", int(ExitCode.DATA_LOSS)))
    assert finishing(lost, 1.0, 30.0) == NodeFailed("recorder")
    assert finishing(graph(metrics=Observed("metrics", 1)), 1.0, 30.0) == NodeFailed("metrics")
    assert finishing(graph(metrics=Observed("metrics", 0)), 1.0, 30.0) == KEEP  # done with its work


def test_the_recorder_not_finishing_names_what_the_bag_lacks() -> None:
    recorder = "    recorder: wrote 10 messages, bag incomplete: stopped: no /pmeds/vehicle_state after step 9"
    tails = ["    [INFO] fine", "    [ERROR] [metrics]: stopped with /pmeds/vehicle_state up to step 9", ""]
    assert recorder_late(30.0, recorder, tails) == (
        "the recorder did not finish writing the bag within 30 s after the last step\n"
        + recorder
        + "\n    [ERROR] [metrics]: stopped with /pmeds/vehicle_state up to step 9"
    )
    assert recorder_late(5.0, "", []) == "the recorder did not finish writing the bag within 5 s after the last step"
