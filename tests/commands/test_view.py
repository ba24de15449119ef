"""`pmeds-ros view`: a real WebSocket client (the `websockets` package)
connects to the bridge of a live run, subscribes as the Foxglove app does, and receives the
rig's messages byte for byte as the recorder wrote them, stamped with simulated time, with
the car frame the layout follows."""

from __future__ import annotations

import json
import struct
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from websockets.sync.client import connect

from pmeds_ros.bagio import typestore
from pmeds_ros.interface.foxglove_layout import LAYOUT_FILE, rig_layout
from pmeds_ros.interface.topics import BY_PATH, MARKERS, VEHICLE_STATE
from tests.conftest import popen_cli, start_run, stop

WANTED = {VEHICLE_STATE.path: 20, MARKERS.path: 3, "/pmeds/car_frame": 5, "/pmeds/accel/body": 50}


def test_the_layout_file_is_the_layouts_and_names_the_rigs_topics() -> None:
    assert LAYOUT_FILE.read_text() == rig_layout().to_json() + "\n"  # regenerate: pmeds-ros view --write-layout
    text = LAYOUT_FILE.read_text()
    for topic in ("/pmeds/markers", "/pmeds/accel/body_centre", "/pmeds/magnet_forces", "/pmeds/ride_metrics"):
        assert f'"{topic}' in text
    assert set(json.loads(text)) == {"version", "content"}


@pytest.mark.graph
def test_a_websocket_client_receives_the_runs_messages(tmp_path: Path) -> None:
    run, domain = start_run(
        "run.duration=4", "--rate", "0.3", "--scene", "--bag-dir", str(tmp_path), "--name", "viewed"
    )
    view = popen_cli("view", "--domain-id", str(domain), "--port", "0")
    received: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
    channels: dict[int, dict[str, str]] = {}
    try:
        assert view.stdout is not None
        line = view.stdout.readline()
        assert "serving ws://127.0.0.1:" in line, line
        port = int(line.split("ws://127.0.0.1:")[1].split()[0])
        with connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=30) as ws:
            info = json.loads(ws.recv(timeout=30))
            assert info["op"] == "serverInfo"
            subscribed: dict[int, str] = {}
            deadline = time.monotonic() + 240  # generous: the run's nodes may start slowly on a loaded machine
            while time.monotonic() < deadline and any(len(received[t]) < n for t, n in WANTED.items()):
                frame = ws.recv(timeout=max(1.0, deadline - time.monotonic()))
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "advertise":
                        for c in message["channels"]:
                            channels[c["id"]] = c
                            if c["topic"] in WANTED:
                                subscribed[len(subscribed) + 1] = c["topic"]
                                ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                                    {"id": len(subscribed), "channelId": c["id"]}
                                ]}))  # fmt: skip
                    continue
                opcode, subscription, timestamp = struct.unpack_from("<BIQ", frame)
                assert opcode == 1  # message data
                received[subscribed[subscription]].append((timestamp, bytes(frame[13:])))
    finally:
        stop(view)
    out, err = run.communicate(timeout=300)
    assert run.returncode == 0, out + err
    for topic, n in WANTED.items():
        assert len(received[topic]) >= n, (topic, len(received[topic]))
    by_topic = {c["topic"]: c for c in channels.values()}
    assert by_topic[VEHICLE_STATE.path]["encoding"] == "cdr"
    assert by_topic[VEHICLE_STATE.path]["schemaName"] == VEHICLE_STATE.type
    assert by_topic[VEHICLE_STATE.path]["schemaEncoding"] == "ros2msg"
    assert by_topic["/pmeds/car_frame"]["schemaName"] == "foxglove.FrameTransform"
    # every bridged message is the recorded one, bit for bit, at its simulated time
    recorded: dict[str, dict[int, bytes]] = defaultdict(dict)
    with Reader(tmp_path / "viewed") as reader:
        for connection, t, raw in reader.messages():
            recorded[connection.topic][t] = bytes(raw)
    store = typestore()
    for topic in (VEHICLE_STATE.path, MARKERS.path, "/pmeds/accel/body"):
        for timestamp, payload in received[topic]:
            assert payload == recorded[topic][timestamp], (topic, timestamp)
        first = store.deserialize_cdr(received[topic][0][1], BY_PATH[topic].type if topic in BY_PATH else
                                      "geometry_msgs/msg/AccelStamped")  # fmt: skip
        assert first.header.frame_id == "world" if hasattr(first, "header") else first.markers[0].header.frame_id
    clock = sorted(recorded["/clock"])
    assert all(t in clock for t, _ in received["/pmeds/car_frame"])  # sent with each /clock
