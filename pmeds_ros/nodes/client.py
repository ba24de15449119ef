"""A client of the rig's graph that is not one of its nodes: `pmeds-ros topic|view|play`
and the bare chain of `pmeds-ros bench graph`.

`graph_client` runs rclpy in a context of its own, in a given ROS domain (default: the
environment's, $ROS_DOMAIN_ID) with the discovery range of $ROS_AUTOMATIC_DISCOVERY_RANGE
(LOCALHOST when unset), creates the client's node and always shuts both down, whatever
ends the block. Ctrl-C (KeyboardInterrupt) and a shutdown from outside
(ExternalShutdownException, as rclpy raises after SIGINT) end the block quietly and set
`Client.interrupted`; every other exception goes on, after the shutdown. Topics are those
of the table (`interface.topics`), by their resolved path (`Topic.path`):
`Client.subscribe` and `Client.advertise` take the table's type and QoS, as
`RigNode.subscribe`/`advertise` do.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

from pmeds_ros.errors import UsageError
from pmeds_ros.interface.topics import BY_PATH, DATA
from pmeds_ros.nodes.base import message_class, qos_profile

DISCOVERY_RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"


def table_qos(path: str) -> QoSProfile:
    """The table's QoS of the topic at `path`; the data topics' (`topics.DATA`) for a topic
    the table does not hold (the measuring points' acceleration topics, a foreign one)."""
    return qos_profile(BY_PATH[path].qos if path in BY_PATH else DATA)


def table_type(path: str, type_name: str | None) -> Any:
    """The message class of `type_name` ('pkg/msg/Name'), or without it of the table's
    type of the topic at `path` (UsageError for a topic the table does not hold)."""
    if type_name is None:
        if path not in BY_PATH:
            raise UsageError(f"{path} is not a topic of the rig: give its type")
        type_name = BY_PATH[path].type
    return message_class(type_name)


class Client:
    """A graph client's node in its own rclpy context (made by `graph_client`)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.context: Context = node.context
        self.interrupted = False  # the block ended on Ctrl-C or an external shutdown
        self._executor: SingleThreadedExecutor | None = None

    def ok(self) -> bool:
        """False once the context is shut down (SIGINT shuts rclpy's contexts down)."""
        return self.context.ok()

    def spin_once(self, timeout: float) -> None:
        """Handle at most one callback, waiting up to `timeout` s (an executor of the
        client's context, made on first use: a node can be in one executor at a time, and
        a `runtime.FastLoop` brings its own)."""
        if self._executor is None:
            self._executor = SingleThreadedExecutor(context=self.context)
            self._executor.add_node(self.node)
        self._executor.spin_once(timeout_sec=timeout)

    def subscribe(
        self,
        path: str,
        callback: Callable[[Any], None],
        *,
        type_name: str | None = None,
        qos: QoSProfile | None = None,
        raw: bool = False,
    ) -> Subscription:
        """A subscription of the topic at `path` with the table's type and QoS (`table_qos`),
        or `type_name` ('pkg/msg/Name', e.g. as discovered) and `qos` where given; `raw`:
        the callback gets the serialised CDR bytes."""
        qos = table_qos(path) if qos is None else qos
        return self.node.create_subscription(table_type(path, type_name), path, callback, qos, raw=raw)

    def advertise(self, path: str, *, type_name: str | None = None) -> Publisher:
        """A publisher of the topic at `path` with the table's QoS (`table_qos`) and type, or
        `type_name` where given."""
        return self.node.create_publisher(table_type(path, type_name), path, table_qos(path))

    def destroy(self) -> None:
        if self._executor is not None:
            self._executor.remove_node(self.node)
            self._executor.shutdown(timeout_sec=0.0)
        self.node.destroy_node()


@contextlib.contextmanager
def graph_client(name: str, domain_id: int | None = None, discovery_range: str | None = None) -> Iterator[Client]:
    """A `Client` whose node is `name`, in ROS domain `domain_id` (default: $ROS_DOMAIN_ID,
    else 0), for the block. `discovery_range` (LOCALHOST, SUBNET) sets
    $ROS_AUTOMATIC_DISCOVERY_RANGE, which otherwise defaults to LOCALHOST. The node and the
    context are shut down as the block ends; KeyboardInterrupt and ExternalShutdownException
    end it with `interrupted` set and go no further."""
    if discovery_range is not None:
        os.environ[DISCOVERY_RANGE] = discovery_range
    os.environ.setdefault(DISCOVERY_RANGE, "LOCALHOST")
    context = Context()
    rclpy.init(args=[], context=context, domain_id=domain_id)
    try:
        client = Client(Node(name, context=context))
        try:
            yield client
        except (KeyboardInterrupt, ExternalShutdownException):
            client.interrupted = True
        finally:
            client.destroy()
    finally:
        context.try_shutdown()
