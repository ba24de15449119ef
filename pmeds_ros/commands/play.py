"""`pmeds-ros play BAG`: republish a recorded run's topics, /clock included, with their
original stamps and order, paced on the recorded simulated time (like `ros2 bag play`),
so that external tools and controllers can run again against recorded data.

Messages go out as the recorded serialised bytes (no re-encoding). Data topics use the
rig's QoS (reliable, volatile, keep-last 1000); the run configuration and the ride
metrics are transient local as in a live run.
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from rosbags.rosbag2 import Reader

from pmeds_ros.bagio import READ_ERRORS, check_bag
from pmeds_ros.commands.argument_types import at_least, domain_id, path, positive_seconds, within
from pmeds_ros.errors import CommandFailedError, UsageError
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import RUN_CONFIG

if TYPE_CHECKING:
    from rclpy.publisher import Publisher

    from pmeds_ros.nodes.client import Client

HELP = "republish a bag's topics with /clock, paced on its simulated time (like ros2 bag play)"
DESCRIPTION = (
    "Republish every recorded topic of a bag (or --topics), with the original serialised "
    "messages, stamps and order, paced at --rate x real time on the recorded simulated time, so that external "
    "tools and controllers can run again against recorded data. It first waits for the subscribers "
    "that join (see --settle), so a viewer that subscribes as the topics appear misses nothing."
)
# s: longer than Fast DDS's participant announcement period (3 s), so that a participant
# whose first announcements were handled late (a loaded machine: a view lost the first
# 0.9 s of a bag with 2 s) is seen at its next one; pmeds-ros view polls every 0.5 s
SETTLE = 4.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=path, help="bag folder written by `pmeds-ros run`")
    parser.add_argument(
        "--rate",
        type=within(0.0, 1e6),
        default=1.0,
        help="x real time on the recorded simulated time; 0: as fast as possible (default: %(default)s)",
    )
    parser.add_argument("--topics", nargs="+", default=None, help="only these topics (default: all recorded)")
    parser.add_argument(
        "--domain-id", type=domain_id, default=None, help="ROS_DOMAIN_ID to publish on (default: $ROS_DOMAIN_ID)"
    )
    parser.add_argument(
        "--discovery-range",
        choices=["LOCALHOST", "SUBNET"],
        default=None,
        help="ROS_AUTOMATIC_DISCOVERY_RANGE (default: $ROS_AUTOMATIC_DISCOVERY_RANGE, else LOCALHOST)",
    )
    parser.add_argument(
        "--wait-for-subscribers",
        type=at_least(0),
        default=None,
        metavar="N",
        help="before publishing, wait until every topic has N subscribers (default: until every subscriber "
        "that has appeared is matched and none has appeared for --settle s)",
    )
    parser.add_argument(
        "--settle",
        type=within(0.0, 3600.0),
        default=SETTLE,
        help="s without a new subscriber before publishing, without --wait-for-subscribers (default: %(default)s)",
    )
    parser.add_argument(
        "--timeout", type=positive_seconds, default=30.0, help="s to wait for subscribers (default: %(default)s)"
    )


def wait_for_subscribers(
    client: Client, pubs: dict[str, Publisher], minimum: int | None, settle: float, timeout: float
) -> None:
    """Wait until every publisher has `minimum` matched subscribers (CommandFailedError after
    `timeout` s); without `minimum`, until every subscriber the graph shows on each topic is
    matched and neither a new subscriber nor a new node has appeared for `settle` s.
    Publishing at once lost the first messages of a subscriber whose participant this one
    had not discovered yet (`pmeds-ros view` beside it). After `timeout` s with a subscriber
    still unmatched (an incompatible QoS), a line says so and publishing starts."""
    start = time.monotonic()
    seen: tuple[dict[str, tuple[int, int]], list[tuple[str, str]]] | None = None
    still_since = start
    while True:
        now = time.monotonic()
        counts = {t: (p.get_subscription_count(), client.node.count_subscribers(t)) for t, p in pubs.items()}
        graph = (counts, sorted(client.node.get_node_names_and_namespaces()))
        if graph != seen:
            seen, still_since = graph, now
        if minimum is not None:
            short = [t for t, (matched, _) in counts.items() if matched < minimum]
            if not short:
                return
            if now - start > timeout:
                raise CommandFailedError(f"no {minimum} subscribers on {', '.join(short)}")
        else:
            unmatched = [t for t, (matched, known) in counts.items() if matched < known]
            if not unmatched and now - still_since >= settle:
                return
            if now - start > timeout:
                names = ", ".join(unmatched)
                print(f"pmeds-ros play: publishing with subscribers of {names} not matched after {timeout:g} s")
                return
        client.spin_once(0.05)


def execute(args: argparse.Namespace) -> int:
    check_bag(args.bag)  # BagError: not a bag, or damaged; nothing of it is published
    from rclpy.duration import Duration

    from pmeds_ros.nodes.client import graph_client

    count = 0
    with graph_client("pmeds_play", args.domain_id, args.discovery_range) as client:
        try:
            with Reader(args.bag) as reader:
                conns = [
                    c for c in reader.connections if c.msgcount > 0 and (args.topics is None or c.topic in args.topics)
                ]
                missing = set(args.topics or []) - {c.topic for c in conns}
                if missing:
                    raise UsageError(f"{args.bag} has no topic {', '.join(sorted(missing))}")
                if not conns:  # (rosbags reads every connection when given none)
                    raise CommandFailedError(f"{args.bag}: no messages to play")
                # the table's QoS (data topics' for the others), the recorded type
                pubs = {c.topic: client.advertise(c.topic, type_name=c.msgtype) for c in conns}
                wait_for_subscribers(client, pubs, args.wait_for_subscribers, args.settle, args.timeout)
                start_wall, first = time.perf_counter(), None
                for conn, t, raw in reader.messages(connections=conns):
                    if conn.topic != RUN_CONFIG.path:  # log time 0: a run's configuration comes first
                        first = t if first is None else first
                        if args.rate > 0:
                            delay = start_wall + (t - first) * 1e-9 / args.rate - time.perf_counter()
                            if delay > 0:
                                time.sleep(delay)
                    pubs[conn.topic].publish(bytes(raw))
                    count += 1
                for p in pubs.values():
                    p.wait_for_all_acked(Duration(seconds=10.0))
        except READ_ERRORS as exc:  # a bag rosbags cannot read to its end
            print(f"pmeds-ros play: {args.bag}: cannot be read after {count} messages: {exc}".replace("\n", " "))
            return ExitCode.FAILED
    if client.interrupted:
        print(f"pmeds-ros play: interrupted after {count} messages")
        return ExitCode.INTERRUPTED
    print(f"pmeds-ros play: published {count} messages from {args.bag}")
    return 0
