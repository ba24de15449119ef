"""A Foxglove WebSocket server (the ws-protocol the Foxglove app and `@foxglove/ws-protocol`
speak), for `pmeds-ros view`: channels advertised as the bridge finds topics, clients'
subscriptions, message data, and the latched topics' last messages for a client that
subscribes late.

Why not foxglove-sdk's server: it sends a channel's advertisement before it enters the
channel in the client's table, so a client that subscribes the moment the advertisement
arrives (as the official client does) can be told "Unknown channel ID" and never get that
topic; and it cannot send one client the messages a latched topic kept. Here a channel is
in the table before any client hears of it, and subscribing to a latched channel sends the
subscriber what the channel keeps (as foxglove_bridge does for transient-local topics).

Subprotocols: `foxglove.sdk.v1` (foxglove-sdk and foxglove_bridge 3.x) and
`foxglove.websocket.v1` (the older name, the same messages for what this server sends:
serverInfo, advertise, status, and binary message data); a client that offers neither is
refused with HTTP 400 naming both.

Threads: one per client connection (websockets' sync server) reads its requests, one per
client sends its queue; `add_channel` and `log` may be called from any thread. A client
that cannot keep up loses data messages beyond BACKLOG queued (never control messages),
as foxglove-sdk's lossy queues do.
"""

from __future__ import annotations

import base64
import itertools
import json
import queue
import struct
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from http import HTTPStatus
from typing import Any

from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response
from websockets.sync.server import Server, ServerConnection, serve

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
BACKLOG = 4096  # data messages queued per client before its newest are dropped
MESSAGE_DATA = 1  # binary opcode: subscription id (u32), log time (u64, ns), payload


@dataclass
class Channel:
    """A channel as advertised: `schema` is text for ros2msg, bytes (sent base64) for protobuf.
    `keep` > 0: the channel is latched, and its last `keep` messages (log time ns, payload)
    go to every client that subscribes."""

    id: int
    topic: str
    encoding: str
    schema_name: str
    schema: str | bytes
    schema_encoding: str
    keep: int = 0
    kept: deque[tuple[int, bytes]] = field(default_factory=deque)

    def advertisement(self) -> dict[str, Any]:
        schema = base64.b64encode(self.schema).decode() if isinstance(self.schema, bytes) else self.schema
        return {
            "id": self.id,
            "topic": self.topic,
            "encoding": self.encoding,
            "schemaName": self.schema_name,
            "schema": schema,
            "schemaEncoding": self.schema_encoding,
        }


class _Client:
    """A connected client: its subscriptions (channel id -> subscription id) and its send queue."""

    def __init__(self, connection: ServerConnection) -> None:
        self.connection = connection
        self.subscriptions: dict[int, int] = {}
        self.outbox: queue.Queue[str | bytes | None] = queue.Queue()
        self.dropped = 0
        self.sender = threading.Thread(target=self.send_all, daemon=True)
        self.sender.start()

    def queue_control(self, message: dict[str, Any]) -> None:
        self.outbox.put(json.dumps(message, separators=(",", ":")))

    def queue_data(self, subscription: int, log_time: int, payload: bytes, *, lossy: bool = True) -> None:
        if lossy and self.outbox.qsize() >= BACKLOG:
            self.dropped += 1
            return
        self.outbox.put(struct.pack("<BIQ", MESSAGE_DATA, subscription, log_time) + payload)

    def send_all(self) -> None:
        while (frame := self.outbox.get()) is not None:
            try:
                self.connection.send(frame)
            except Exception:  # the client has gone: its reader thread ends the connection
                return

    def close(self) -> None:
        self.outbox.put(None)


class FoxgloveServer:
    """The server, listening on `host`:`port` (0: a free port, see `port`) once made."""

    def __init__(self, name: str, host: str, port: int, on_refused: Callable[[str], None] | None = None) -> None:
        self.name = name
        self.lock = threading.Lock()  # the channel table, every client's subscriptions and queues
        self.channels: dict[int, Channel] = {}
        self.clients: list[_Client] = []
        self.ids = itertools.count(1)
        self.on_refused = on_refused
        self.server: Server = serve(
            self.handle,
            host,
            port,
            subprotocols=list(SUBPROTOCOLS),  # type: ignore[arg-type]
            process_request=self.check_subprotocol,
            compression=None,
        )
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()

    @property
    def port(self) -> int:
        return int(self.server.socket.getsockname()[1])

    def check_subprotocol(self, connection: ServerConnection, request: Request) -> Response | None:
        """HTTP 400 naming the subprotocols for a client that offers none of them."""
        offered = [p.strip() for value in request.headers.get_all("Sec-WebSocket-Protocol") for p in value.split(",")]
        if any(p in SUBPROTOCOLS for p in offered):
            return None
        text = (
            f"this Foxglove WebSocket server speaks the subprotocols {' and '.join(SUBPROTOCOLS)}; "
            f"the client offered {', '.join(offered) if offered else 'none'}\n"
        )
        if self.on_refused is not None:
            self.on_refused(text.strip())
        return connection.respond(HTTPStatus.BAD_REQUEST, text)

    def add_channel(
        self,
        topic: str,
        *,
        encoding: str,
        schema_name: str,
        schema: str | bytes,
        schema_encoding: str,
        keep: int = 0,
    ) -> int:
        """A new channel's id; it is in the table before any client is told of it."""
        with self.lock:
            channel = Channel(next(self.ids), topic, encoding, schema_name, schema, schema_encoding, keep)
            self.channels[channel.id] = channel
            for client in self.clients:
                client.queue_control({"op": "advertise", "channels": [channel.advertisement()]})
        return channel.id

    def log(self, channel_id: int, payload: bytes, log_time: int) -> None:
        """Send `payload` (log time ns) to the channel's subscribers; a latched channel keeps it."""
        with self.lock:
            channel = self.channels[channel_id]
            if channel.keep:
                channel.kept.append((log_time, payload))
                while len(channel.kept) > channel.keep:
                    channel.kept.popleft()
            for client in self.clients:
                subscription = client.subscriptions.get(channel_id)
                if subscription is not None:
                    client.queue_data(subscription, log_time, payload)

    def handle(self, connection: ServerConnection) -> None:
        """A client's connection: serverInfo and every channel so far, then its requests."""
        client = _Client(connection)
        with self.lock:
            client.queue_control(
                {"op": "serverInfo", "name": self.name, "capabilities": [], "supportedEncodings": [], "metadata": {}}
            )
            if self.channels:
                client.queue_control(
                    {"op": "advertise", "channels": [c.advertisement() for c in self.channels.values()]}
                )
            self.clients.append(client)
        try:
            for frame in connection:
                if isinstance(frame, str):
                    self.request(client, json.loads(frame))
        except (ValueError, KeyError, TypeError, ConnectionClosed):
            pass  # a malformed request, or a connection lost, ends the client's session
        finally:
            with self.lock:
                self.clients.remove(client)
            client.close()

    def request(self, client: _Client, message: dict[str, Any]) -> None:
        op = message.get("op")
        with self.lock:
            if op == "subscribe":
                for s in message["subscriptions"]:
                    channel = self.channels.get(int(s["channelId"]))
                    if channel is None:
                        client.queue_control(
                            {"op": "status", "level": 2, "message": f"Unknown channel ID: {s['channelId']}"}
                        )
                        continue
                    client.subscriptions[channel.id] = int(s["id"])
                    for log_time, payload in channel.kept:  # a latched topic's messages so far
                        client.queue_data(int(s["id"]), log_time, payload, lossy=False)
            elif op == "unsubscribe":
                ids = {int(i) for i in message["subscriptionIds"]}
                client.subscriptions = {c: s for c, s in client.subscriptions.items() if s not in ids}

    def stop(self) -> None:
        self.server.shutdown()
        self.thread.join(timeout=5.0)
