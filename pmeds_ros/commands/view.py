"""`pmeds-ros view`: a running rig (or `pmeds-ros play`) in the Foxglove app, without a ROS
installation.

An rclpy node in the run's domain subscribes to every topic of the rig's table at start
(and to the other /pmeds topics as they appear) and forwards each message's CDR bytes,
unchanged, to a Foxglove WebSocket server (`interface.foxglove_server`) on a channel with
the topic's name, its ROS 2 type and the type's definition (ros2msg), so the Foxglove app
decodes them itself. Log times are simulated time (the header stamp, or the last /clock for
run_config). The latched topics (run_config, ride_metrics) are latched here too: a client
that subscribes late gets what a late ROS subscriber would. It also sends the `car` frame: world ->
car, x = speed * t, as a foxglove.FrameTransform on <namespace>/car_frame, which the layout's
3-D panel follows. Localhost only unless --host says otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from pmeds_ros.commands.argument_types import domain_id, nonempty, output_file, whole
from pmeds_ros.interface.foxglove_layout import CAR_FRAME, LAYOUT_FILE
from pmeds_ros.interface.topics import BY_PATH, CLOCK, FRAME, NAMESPACE, RUN_CONFIG, TOPICS

HELP = "show a running rig in the Foxglove app: a Foxglove WebSocket bridge on localhost"
DESCRIPTION = (
    "Bridge the rig's topics (every /pmeds topic and /clock, as they appear) to the Foxglove "
    "WebSocket protocol (subprotocol foxglove.sdk.v1 or foxglove.websocket.v1), and send the car frame "
    "the layout follows. Open the app, "
    f"'Open connection' > 'Foxglove WebSocket' > ws://127.0.0.1:8765, and import {LAYOUT_FILE.name} "
    "(config/). Start the run with --scene for the 3-D view. Ctrl-C stops it."
)
CAR_FRAME_TOPIC = f"{NAMESPACE}/car_frame"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--domain-id", type=domain_id, default=None, help="ROS domain of the run (default: $ROS_DOMAIN_ID)"
    )
    parser.add_argument(
        "--host", type=nonempty, default="127.0.0.1", help="address to serve on (default: %(default)s, this host)"
    )
    parser.add_argument(
        "--port", type=whole(0, 65535), default=8765, help="WebSocket port; 0 picks a free one (default: %(default)s)"
    )
    parser.add_argument(
        "--write-layout",
        type=output_file,
        metavar="FILE",
        default=None,
        help=f"write the Foxglove layout to FILE and exit (the repository's copy: config/{LAYOUT_FILE.name})",
    )


def execute(args: argparse.Namespace) -> int:
    if args.write_layout:
        from pmeds_ros.interface.foxglove_layout import write_layout

        print(f"wrote {write_layout(Path(args.write_layout))}")
        return 0
    from foxglove.messages import FrameTransform, Quaternion, Timestamp, Vector3

    from pmeds_ros.bagio import stamp_ns, stamp_offset, typestore
    from pmeds_ros.interface.foxglove_server import SUBPROTOCOLS, FoxgloveServer
    from pmeds_ros.nodes.client import Client, graph_client

    store = typestore()
    try:
        server = FoxgloveServer(
            "pmeds-ros",
            args.host,
            args.port,
            on_refused=lambda why: print(f"pmeds-ros view: refused a client: {why}", file=sys.stderr),
        )
    except OSError as exc:
        print(f"pmeds-ros view: cannot serve on {args.host}:{args.port}: {exc}", file=sys.stderr)
        return 2
    domain = args.domain_id if args.domain_id is not None else os.environ.get("ROS_DOMAIN_ID", 0)
    print(f"pmeds-ros view: serving ws://{args.host}:{server.port} (domain {domain})")
    print(f"pmeds-ros view: in Foxglove, open a Foxglove WebSocket connection there; layout config/{LAYOUT_FILE.name}")
    print(f"pmeds-ros view: WebSocket subprotocols {' and '.join(SUBPROTOCOLS)} (docs/viewing.md)")
    sys.stdout.flush()
    frame_schema = FrameTransform.get_schema()
    car = server.add_channel(
        CAR_FRAME_TOPIC,
        encoding=frame_schema.encoding,
        schema_name=frame_schema.name,
        schema=bytes(frame_schema.data),
        schema_encoding=frame_schema.encoding,
    )
    state: dict[str, float] = {"clock": 0.0, "speed": 0.0}
    bridged: dict[str, Any] = {}

    def bridge(client: Client, topic: str, type_name: str) -> None:
        msgdef, _ = store.generate_msgdef(type_name, ros_version=2)
        qos = BY_PATH[topic].qos if topic in BY_PATH else None
        channel = server.add_channel(
            topic,
            encoding="cdr",
            schema_name=type_name,
            schema=msgdef,
            schema_encoding="ros2msg",
            keep=qos.depth if qos is not None and qos.latched else 0,  # what a late ROS subscriber gets too
        )
        offset = stamp_offset(store, type_name)

        def forward(data: bytes) -> None:
            t = stamp_ns(data, offset) if offset is not None else int(state["clock"])
            if topic == CLOCK.path:
                state["clock"] = t
                transform = FrameTransform(
                    timestamp=Timestamp(sec=t // 1_000_000_000, nsec=t % 1_000_000_000),
                    parent_frame_id=FRAME,
                    child_frame_id=CAR_FRAME,
                    translation=Vector3(x=state["speed"] * t * 1e-9, y=0.0, z=0.0),
                    rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                )
                server.log(car, transform.encode(), t)
            elif topic == RUN_CONFIG.path:
                config: Any = store.deserialize_cdr(data, type_name)
                state["speed"] = float(config.speed)
            server.log(channel, data, t)  # raw subscriptions hand over bytes: no copy

        bridged[topic] = client.subscribe(topic, forward, type_name=type_name, raw=True)  # the table's QoS

    try:
        with graph_client(f"pmeds_view_{os.getpid()}", args.domain_id) as client:
            for t in TOPICS:  # the table's topics at once: a publisher that starts later (play) is matched
                if t.path.startswith(NAMESPACE + "/") or t.path == CLOCK.path:  # before its first message
                    bridge(client, t.path, t.type)
            last = 0.0
            while client.ok():
                if time.monotonic() - last > 0.5:  # other topics (the measuring points') as they appear
                    last = time.monotonic()
                    for topic, types in client.node.get_topic_names_and_types():
                        mine = topic.startswith(NAMESPACE + "/") or topic == CLOCK.path
                        if mine and topic not in bridged and len(types) == 1 and types[0] in store.fielddefs:
                            bridge(client, topic, types[0])
                client.spin_once(0.05)
    finally:
        server.stop()
    return 0
