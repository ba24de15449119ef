"""`pmeds-ros view`: a running rig (or `pmeds-ros play`) in the Foxglove app, without a ROS
installation.

An rclpy node in the run's domain subscribes to every topic of the rig as it appears and
forwards each message's CDR bytes, unchanged, to a Foxglove WebSocket server (foxglove-sdk)
on a channel with the topic's name, its ROS 2 type and the type's definition (ros2msg), so
the Foxglove app decodes them itself. Log times are simulated time (the header stamp, or
the last /clock for run_config). It also sends the `car` frame: world ->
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

from pmeds_ros.interface.foxglove_layout import CAR_FRAME, LAYOUT_FILE
from pmeds_ros.interface.topics import BY_PATH, CLOCK, DATA, FRAME, NAMESPACE, RUN_CONFIG

HELP = "show a running rig in the Foxglove app: a Foxglove WebSocket bridge on localhost"
DESCRIPTION = (
    "Bridge the rig's topics (every /pmeds topic and /clock, as they appear) to the Foxglove "
    "WebSocket protocol with foxglove-sdk, and send the car frame the layout follows. Open the app, "
    f"'Open connection' > 'Foxglove WebSocket' > ws://127.0.0.1:8765, and import {LAYOUT_FILE.name} "
    "(config/). Start the run with --scene for the 3-D view. Ctrl-C stops it."
)
CAR_FRAME_TOPIC = f"{NAMESPACE}/car_frame"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--domain-id", type=int, default=None, help="ROS domain of the run (default: $ROS_DOMAIN_ID)")
    parser.add_argument("--host", default="127.0.0.1", help="address to serve on (default: %(default)s, this host)")
    parser.add_argument(
        "--port", type=int, default=8765, help="WebSocket port; 0 picks a free one (default: %(default)s)"
    )
    parser.add_argument(
        "--write-layout",
        metavar="FILE",
        default=None,
        help=f"write the Foxglove layout to FILE and exit (the repository's copy: config/{LAYOUT_FILE.name})",
    )


def execute(args: argparse.Namespace) -> int:
    if args.write_layout:
        from pmeds_ros.interface.foxglove_layout import write_layout

        print(f"wrote {write_layout(Path(args.write_layout))}")
        return 0
    if args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import foxglove
    import rclpy
    from foxglove.channels import FrameTransformChannel
    from foxglove.messages import FrameTransform, Quaternion, Timestamp, Vector3
    from rclpy.executors import ExternalShutdownException

    from pmeds_ros.bagio import stamp_ns, stamp_offset, typestore
    from pmeds_ros.nodes.base import message_class, qos_profile

    store = typestore()
    try:
        server = foxglove.start_server(name="pmeds-ros", host=args.host, port=args.port)
    except RuntimeError as exc:
        print(f"pmeds-ros view: cannot serve on {args.host}:{args.port}: {exc}", file=sys.stderr)
        return 2
    print(f"pmeds-ros view: serving ws://{args.host}:{server.port} (domain {os.environ.get('ROS_DOMAIN_ID', 0)})")
    print(f"pmeds-ros view: in Foxglove, open a Foxglove WebSocket connection there; layout config/{LAYOUT_FILE.name}")
    sys.stdout.flush()
    car = FrameTransformChannel(CAR_FRAME_TOPIC)
    state: dict[str, float] = {"clock": 0.0, "speed": 0.0}

    rclpy.init(args=[])
    node = rclpy.create_node(f"pmeds_view_{os.getpid()}")
    bridged: dict[str, Any] = {}

    def bridge(topic: str, type_name: str) -> None:
        msgdef, _ = store.generate_msgdef(type_name, ros_version=2)
        channel = foxglove.Channel(
            topic,
            message_encoding="cdr",
            schema=foxglove.Schema(name=type_name, encoding="ros2msg", data=msgdef.encode()),
        )
        offset = stamp_offset(store, type_name)

        def forward(data: bytes) -> None:
            t = stamp_ns(data, offset) if offset is not None else int(state["clock"])
            if topic == CLOCK.path:
                state["clock"] = t
                car.log(
                    FrameTransform(
                        timestamp=Timestamp(sec=t // 1_000_000_000, nsec=t % 1_000_000_000),
                        parent_frame_id=FRAME,
                        child_frame_id=CAR_FRAME,
                        translation=Vector3(x=state["speed"] * t * 1e-9, y=0.0, z=0.0),
                        rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
                    ),
                    log_time=t,
                )
            elif topic == RUN_CONFIG.path:
                config: Any = store.deserialize_cdr(data, type_name)
                state["speed"] = float(config.speed)
            channel.log(data, log_time=t)  # raw subscriptions hand over bytes: no copy

        qos = qos_profile(BY_PATH[topic].qos if topic in BY_PATH else DATA)
        bridged[topic] = node.create_subscription(message_class(type_name), topic, forward, qos, raw=True)

    try:
        last = 0.0
        while rclpy.ok():
            if time.monotonic() - last > 0.5:  # topics appear as the run's nodes start
                last = time.monotonic()
                for topic, types in node.get_topic_names_and_types():
                    mine = topic.startswith(NAMESPACE + "/") or topic == CLOCK.path
                    if mine and topic not in bridged and len(types) == 1 and types[0] in store.fielddefs:
                        bridge(topic, types[0])
            rclpy.spin_once(node, timeout_sec=0.05)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        server.stop()
