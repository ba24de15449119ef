"""`pmeds-ros play`: a bag republished to a subscriber of our own rclpy, every message in
order with its stamps, byte for byte."""

from __future__ import annotations

import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader

from pmeds_ros.interface.topics import TOPICS
from pmeds_ros.orchestrator import domain_lock

pytestmark = pytest.mark.graph  # real node processes: the slow tier


def recorded(bag: Path) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = defaultdict(list)
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            out[conn.topic].append(bytes(raw))
    return out


def test_play_republishes_every_message_in_order_with_its_stamps(car_bag: Path) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from pmeds_ros.nodes.base import message_class, qos_profile

    expected = recorded(car_bag)
    with domain_lock(None) as domain:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain)
        node = Node("play_collector", context=context)
        received: dict[str, list[bytes]] = defaultdict(list)
        for t in TOPICS:
            if t.path in expected:
                node.create_subscription(
                    message_class(t.type),
                    t.path,
                    lambda data, topic=t.path: received[topic].append(bytes(data)),
                    qos_profile(t.qos),
                    raw=True,
                )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        play = subprocess.Popen(
            [sys.executable, "-m", "pmeds_ros.cli", "play", str(car_bag), "--rate", "0", "--domain-id", str(domain),
             "--wait-for-subscribers", "1"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 180
            total = sum(len(v) for v in expected.values())
            while sum(len(v) for v in received.values()) < total and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            out, err = play.communicate(timeout=60)
        finally:
            if play.poll() is None:
                play.kill()
            executor.shutdown()
            node.destroy_node()
            rclpy.shutdown(context=context)
    assert play.returncode == 0, out + err
    assert f"published {total} messages" in out
    for topic, messages in expected.items():
        assert received[topic] == messages, topic  # every message, in order, byte for byte (stamps included)
