"""What each block delivers: /clock goes to the one node that needs it (the track node, a
block ahead of it), not to the metrics node (no sim-time clock: every time it reports is a
message's step) nor to the recorder, which writes /clock from the unit kinematics' stamps
(the dynamics publishes both at each block's first step, of the same stamp): the bag holds
the same bytes the dynamics sends."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from builtin_interfaces.msg import Time
from pmeds_msgs.msg import UnitKinematics
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from pmeds_ros.bagio import clock_of
from pmeds_ros.interface.nodes import NODES
from pmeds_ros.interface.plan import _subscribers
from pmeds_ros.interface.topics import CLOCK, UNIT_KINEMATICS
from pmeds_ros.nodes.client import graph_client
from tests.conftest import raw_by_topic, start_run


@pytest.mark.parametrize("sec, nanosec", [(0, 0), (0, 10_000_000), (7, 990_000_000), (2**31 - 1, 999_999_999)])
def test_the_clock_written_from_a_headers_stamp_is_the_clock_rclpy_serialises(sec: int, nanosec: int) -> None:
    kinematics = UnitKinematics(step=12345, height=[0.01, 0.02])
    kinematics.header.stamp = Time(sec=sec, nanosec=nanosec)
    kinematics.header.frame_id = "world"
    clock = Clock(clock=Time(sec=sec, nanosec=nanosec))
    assert clock_of(serialize_message(kinematics)) == serialize_message(clock)


def test_clock_goes_to_the_track_node_alone() -> None:
    assert _subscribers(CLOCK, NODES) == ("track",)
    assert CLOCK.recorded and CLOCK.recorded_from == UNIT_KINEMATICS.name


@pytest.mark.graph
def test_a_run_sends_clock_to_the_track_node_and_the_bag_has_every_clock_as_sent(tmp_path: Path) -> None:
    """A listener of /clock beside a paced run: the run's only other /clock subscriber is
    the track node, and each /clock the listener received is, byte for byte, the bag's at
    its stamp; the bag has one a block, at the unit kinematics' stamps."""
    run, domain = start_run("run.duration=3", "run.settle_time=0.5", "--rate", "0.5", "--bag-dir", str(tmp_path))
    received: dict[int, bytes] = {}
    counts: list[int] = []
    with graph_client("clock_listener", domain) as client:
        client.subscribe(CLOCK.path, lambda data: received.setdefault(stamp_of(data), data), raw=True)
        deadline = time.monotonic() + 120
        while run.poll() is None and time.monotonic() < deadline:
            client.spin_once(0.05)
            if received:
                counts.append(client.node.count_subscribers(CLOCK.path))
    try:
        out, err = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
    out += err
    assert run.returncode == 0, out
    assert received and counts, out
    assert max(counts) == 2, counts  # the track node and this listener
    bag = raw_by_topic(next(p for p in tmp_path.iterdir() if (p / "metadata.yaml").exists()))
    recorded = dict(bag[CLOCK.path])
    assert sorted(recorded) == [t for t, _ in bag[UNIT_KINEMATICS.path]]
    assert {t: recorded[t] for t in received} == received


def stamp_of(data: bytes) -> int:
    return int.from_bytes(data[4:8], "little", signed=True) * 1_000_000_000 + int.from_bytes(data[8:12], "little")
