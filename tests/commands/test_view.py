"""`pmeds-ros view`: a real WebSocket client (the `websockets` package)
connects to the bridge of a live run, subscribes as the Foxglove app does, and receives the
rig's messages byte for byte as the recorder wrote them, stamped with simulated time, with
the car frame the layout follows."""

from __future__ import annotations

import json
import struct
import threading
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from websockets.sync.client import connect

from pmeds_ros.bagio import typestore
from pmeds_ros.interface.foxglove_layout import LAYOUT_FILE, rig_layout
from pmeds_ros.interface.foxglove_server import FoxgloveServer
from pmeds_ros.interface.topics import BY_PATH, MARKERS, VEHICLE_STATE
from tests.conftest import popen_cli, start_run, stop

WANTED = {VEHICLE_STATE.path: 20, MARKERS.path: 3, "/pmeds/car_frame": 5, "/pmeds/accel/body": 50}


def test_the_layout_file_is_the_layouts_and_names_the_rigs_topics() -> None:
    assert LAYOUT_FILE.read_text() == rig_layout().to_json() + "\n"  # regenerate: pmeds-ros view --write-layout
    text = LAYOUT_FILE.read_text()
    for topic in ("/pmeds/markers", "/pmeds/accel/body_centre", "/pmeds/magnet_forces", "/pmeds/ride_metrics"):
        assert f'"{topic}' in text
    assert set(json.loads(text)) == {"version", "content"}


def test_the_server_serves_a_subscription_sent_at_once_and_keeps_the_latched_messages() -> None:
    """FoxgloveServer alone: 200 channels made while a client subscribes to each the moment
    it is advertised (every subscription served, no status), and a latched channel's last
    `keep` messages sent to a client that subscribes after they were logged."""
    server = FoxgloveServer("test", "127.0.0.1", 0)
    try:
        latched = server.add_channel(
            "/latched", encoding="json", schema_name="L", schema="", schema_encoding="", keep=2
        )
        for i in range(3):
            server.log(latched, b"%d" % i, i)

        def make() -> None:
            ids = [
                server.add_channel(f"/t{i}", encoding="json", schema_name="T", schema=b"\0", schema_encoding="protobuf")
                for i in range(200)
            ]
            for k in range(50):
                for channel in ids:
                    server.log(channel, b"x", k)
                time.sleep(0.01)

        topic_of: dict[int, str] = {}
        got: dict[str, list[tuple[int, bytes]]] = defaultdict(list)
        statuses = []
        with connect(f"ws://127.0.0.1:{server.port}", subprotocols=["foxglove.websocket.v1"], open_timeout=30) as ws:
            assert json.loads(ws.recv(timeout=30))["op"] == "serverInfo"
            maker = threading.Thread(target=make)
            maker.start()
            deadline = time.monotonic() + 60
            while len(got) < 201 and time.monotonic() < deadline:
                frame = ws.recv(timeout=30)
                if isinstance(frame, bytes):
                    _, sid, t = struct.unpack_from("<BIQ", frame)
                    got[topic_of[sid]].append((t, bytes(frame[13:])))
                    continue
                message = json.loads(frame)
                if message["op"] == "status":
                    statuses.append(message)
                for c in message.get("channels", []):
                    topic_of[len(topic_of) + 1] = c["topic"]
                    subscription = {"id": len(topic_of), "channelId": c["id"]}
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": [subscription]}))
            maker.join()
        assert not statuses, statuses
        assert len(got) == 201, len(got)
        assert got["/latched"] == [(1, b"1"), (2, b"2")]
    finally:
        server.stop()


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
