"""`pmeds-ros topic list|echo|hz`: watch a running rig without a ROS installation.

A small rclpy node that prints like `ros2 topic`: `list` shows topics and types, `echo`
prints each message as YAML, `hz` the publishing rate. It joins the run's ROS domain:
`--domain-id` (the orchestrator prints the run's) or $ROS_DOMAIN_ID, with the discovery
range of $ROS_AUTOMATIC_DISCOVERY_RANGE (LOCALHOST when unset).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from array import array
from typing import TYPE_CHECKING, Any

import yaml

from pmeds_ros.commands.argument_types import at_least, domain_id, nonempty, positive_seconds
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.topics import VEHICLE_STATE

if TYPE_CHECKING:
    from pmeds_ros.nodes.client import Client

HELP = "watch a running rig: list topics, echo messages as YAML, measure rates (like ros2 topic)"
DESCRIPTION = (
    "A small rclpy subscriber for users without a ROS installation. Join the run's domain with "
    "--domain-id (printed by `pmeds-ros run`) or ROS_DOMAIN_ID."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    for name, text in (
        ("list", "list the topics and their types"),
        ("echo", "print each message of a topic as YAML"),
        ("hz", "print a topic's publishing rate once a second"),
    ):
        p = actions.add_parser(name, help=text, description=text)
        if name != "list":
            p.add_argument("topic", type=nonempty, help=f"topic name, e.g. {VEHICLE_STATE.path}")
        p.add_argument(
            "--domain-id", type=domain_id, default=None, help="ROS domain of the run (default: $ROS_DOMAIN_ID)"
        )
        if name == "echo":
            p.add_argument("--once", action="store_true", help="print one message and exit")
        if name != "list":
            p.add_argument("--count", type=at_least(0), default=0, help="stop after N messages (default: until Ctrl-C)")
        p.add_argument(
            "--timeout",
            type=positive_seconds,
            default=10.0,
            help="s to wait for the topic to appear; list: at most this long for discovery to settle "
            "(default: %(default)s)",
        )


def to_plain(value: Any) -> Any:
    """A message as nested dicts and lists, for YAML."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, array | list | tuple):
        return [to_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def execute(args: argparse.Namespace) -> int:
    from pmeds_ros.nodes.client import graph_client

    args.topic = getattr(args, "topic", None)
    args.once = getattr(args, "once", False)
    args.count = getattr(args, "count", 0)
    with graph_client(f"pmeds_topic_{os.getpid()}", args.domain_id) as client:
        return watch(client, args)
    return 0  # Ctrl-C


def watch(client: Client, args: argparse.Namespace) -> int:
    """`list`, `echo` or `hz` with the client's node; the exit status."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    node = client.node
    start = time.monotonic()
    deadline = start + args.timeout
    types: dict[str, list[str]] = {}
    changed = start
    while time.monotonic() < deadline:
        client.spin_once(0.1)
        now_types = dict(node.get_topic_names_and_types())
        if now_types != types:
            types, changed = now_types, time.monotonic()
        if args.action != "list" and args.topic in types:
            break
        # list: discovery has settled once nothing new appeared for a second
        if args.action == "list" and time.monotonic() - start > 3.0 and time.monotonic() - changed > 1.0:
            break
    if args.action == "list":
        for name in sorted(types):
            print(f"{name} [{', '.join(types[name])}]")
        return 0
    if args.topic not in types:
        print(f"pmeds-ros topic: {args.topic} not seen within {args.timeout:g} s", file=sys.stderr)
        return ExitCode.FAILED
    # transient local where the publisher offers it, so late joiners get latched values
    offered = node.get_publishers_info_by_topic(args.topic)
    latched = any(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    qos = QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
    state = {"n": 0, "t0": time.monotonic(), "window": 0}
    limit = 1 if args.once else args.count

    def on_message(msg: Any) -> None:
        state["n"] += 1
        if args.action == "echo":
            sys.stdout.write(yaml.safe_dump(to_plain(msg), sort_keys=False, width=200) + "---\n")
            sys.stdout.flush()
        else:
            state["window"] += 1
            now = time.monotonic()
            if now - state["t0"] >= 1.0:
                print(f"average rate: {state['window'] / (now - state['t0']):.2f} Hz", flush=True)
                state["t0"], state["window"] = now, 0

    client.subscribe(args.topic, on_message, type_name=types[args.topic][0], qos=qos)
    while client.ok() and not (limit and state["n"] >= limit):
        client.spin_once(0.2)
    return 0
