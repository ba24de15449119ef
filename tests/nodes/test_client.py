"""`nodes.client.graph_client`: a client of the graph in a ROS domain and an rclpy context
of its own, shut down however its block ends, with the topic table's types and QoS."""

from __future__ import annotations

import contextlib
import time

import pytest

from pmeds_ros.benchmarks import bare_chain
from pmeds_ros.errors import UsageError
from pmeds_ros.interface.topics import BY_PATH, DATA, RIDE_METRICS, RUN_STATUS
from pmeds_ros.nodes.base import qos_profile
from pmeds_ros.nodes.client import graph_client, table_qos
from pmeds_ros.orchestrator import domain_lock


def test_clients_in_different_domains_do_not_see_each_other() -> None:
    """A publisher and a subscriber of the same topic in each of two domains: each
    publisher matches its own domain's subscriber and not the other's."""
    with contextlib.ExitStack() as stack:
        first, second = stack.enter_context(domain_lock(None)), stack.enter_context(domain_lock(None))
        pub_a = stack.enter_context(graph_client("pub_a", first))
        pub_b = stack.enter_context(graph_client("pub_b", second))
        sub_a = stack.enter_context(graph_client("sub_a", first))
        sub_b = stack.enter_context(graph_client("sub_b", second))
        publishers = [c.advertise(RUN_STATUS.path) for c in (pub_a, pub_b)]
        subscriptions = [c.subscribe(RUN_STATUS.path, lambda msg: None) for c in (sub_a, sub_b)]
        assert pub_a.context.get_domain_id() == first and pub_b.context.get_domain_id() == second
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not all(s.get_publisher_count() >= 1 for s in subscriptions):
            time.sleep(0.05)
        assert [s.get_publisher_count() for s in subscriptions] == [1, 1]
        time.sleep(1.0)  # a subscriber of the other domain would have been discovered by now
        assert [p.get_subscription_count() for p in publishers] == [1, 1]
        assert [s.get_publisher_count() for s in subscriptions] == [1, 1]


def test_the_context_is_shut_down_after_an_exception_and_the_exception_goes_on() -> None:
    with pytest.raises(RuntimeError, match="inside the block"), graph_client("failing") as client:
        context = client.context
        assert client.ok()
        raise RuntimeError("inside the block")
    assert not context.ok()
    assert not client.interrupted


def test_ctrl_c_ends_the_block_quietly_says_so_and_shuts_down() -> None:
    with graph_client("interrupted") as client:
        client.spin_once(0.0)  # an executor to shut down too
        raise KeyboardInterrupt
    assert client.interrupted
    assert not client.ok()


def test_topics_take_the_tables_type_and_qos() -> None:
    with graph_client("typed") as client:
        sub = client.subscribe(RIDE_METRICS.path, lambda msg: None)
        assert sub.qos_profile == qos_profile(RIDE_METRICS.qos)  # latched, as its publisher
        assert sub.msg_type.__name__ == RIDE_METRICS.type.rsplit("/", 1)[1]
        pub = client.advertise("/pmeds/accel/body", type_name="geometry_msgs/msg/AccelStamped")
        assert pub.qos_profile == qos_profile(DATA)  # not in the table: a data topic's QoS
        with pytest.raises(UsageError, match="give its type"):
            client.subscribe("/elsewhere", lambda msg: None)


def test_the_bare_chain_keeps_the_rigs_data_qos() -> None:
    """`bench graph` compares the rig with the bare chain: the chain's topics are the
    table's data topics (volatile, keep-last DATA_DEPTH), as they were before it took
    the table's QoS."""
    paths = (bare_chain.CLOCK, bare_chain.UNIT_KINEMATICS, bare_chain.TRACK_EXCITATION, bare_chain.MAGNET_FORCES)
    for path in (*paths, bare_chain.VEHICLE_STATE):
        assert BY_PATH[path].qos == DATA
        assert table_qos(path) == qos_profile(DATA)
