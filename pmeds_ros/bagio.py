"""Bag I/O with rosbags: the type store with pmeds_msgs registered from msg_defs, the list
of recorded topics, and reading a run's messages back."""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from rosbags.interfaces import Nodetype, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, ReaderError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from pmeds_ros import resources
from pmeds_ros.interface.topics import RIDE_METRICS, RUN_CONFIG, RUN_STATUS, VEHICLE_STATE, Topic
from pmeds_ros.physics.arrays import FloatArray, IntArray
from pmeds_ros.physics.ride.metrics import METRIC_FIELDS


def typestore() -> Typestore:
    """Jazzy's standard types plus pmeds_msgs, parsed from the .msg files."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for path in sorted(resources.MSG_DIR.glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"pmeds_msgs/msg/{path.stem}"))
    store.register(types)
    return store


ROS_DISTRO = "jazzy"  # metadata.yaml's ros_distro: the nodes and messages are Jazzy's
_INFINITE = QosTime(9_223_372_036, 854_775_807)  # RMW_DURATION_INFINITE, as rosbag2 writes it


def offered_qos(topic: Topic) -> Qos:
    """The QoS the rig's publishers offer on `topic` (`nodes.base.qos_profile` of the topic
    table; no deadline, lifespan or lease), for the bag's offered_qos_profiles: what
    `ros2 bag play` replays with, so that the transient-local topics stay transient local."""
    durability = QosDurability.TRANSIENT_LOCAL if topic.qos.latched else QosDurability.VOLATILE
    return Qos(
        QosHistory.KEEP_LAST,
        topic.qos.depth,
        QosReliability.RELIABLE,
        durability,
        _INFINITE,
        _INFINITE,
        QosLiveliness.AUTOMATIC,
        _INFINITE,
        False,
    )


def set_ros_distro(bag: Path) -> None:
    """Write ROS_DISTRO into a closed bag's metadata.yaml (rosbags writes "rosbags")."""
    path = bag / "metadata.yaml"
    text = path.read_text()
    written = text.replace("  ros_distro: rosbags\n", f"  ros_distro: {ROS_DISTRO}\n")
    if written.count(f"  ros_distro: {ROS_DISTRO}\n") != 1:
        raise ValueError(f"{path}: expected one ros_distro line, found none to set")
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(written)
    tmp.replace(path)


def stamp_offset(store: Typestore, type_name: str) -> int | None:
    """Where a CDR message of the type holds its stamp (bytes from the start, for
    `stamp_ns`): 4 when its first field is a Header or a Time (std_msgs/Header,
    rosgraph_msgs/Clock), 8 when it is a sequence of such messages (the first element's:
    visualization_msgs/MarkerArray), None otherwise."""

    def stamped(name: str) -> bool:
        fields = store.fielddefs[name][1]
        if not fields:
            return False
        kind, what = fields[0][1]
        return kind is Nodetype.NAME and what in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")

    if stamped(type_name):
        return 4
    fields = store.fielddefs[type_name][1]
    if fields and fields[0][1][0] is Nodetype.SEQUENCE:
        (kind, element), _ = fields[0][1][1]
        if kind is Nodetype.NAME and isinstance(element, str) and stamped(element):
            return 8  # a sequence of stamped messages: the first element's
    return None


def stamp_ns(data: bytes | memoryview, offset: int = 4) -> int:
    """Time stamp (ns) of a CDR-serialised message at `offset` (`stamp_offset`; 4: a message
    whose first field is a Header or Time)."""
    little = data[1] == 1
    sec, nsec = struct.unpack_from("<iI" if little else ">iI", data, offset)
    return int(sec) * 1_000_000_000 + int(nsec)


def read_messages(bag: Path, topics: list[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time ns, message) for every message of `topics` (all by default)."""
    store = typestore()
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, t, raw in reader.messages(connections=conns):
            yield conn.topic, t, store.deserialize_cdr(raw, conn.msgtype)


@dataclass(frozen=True)
class StateHistory:
    """vehicle_state blocks of a bag joined into one history per step."""

    steps: IntArray  # (rows,), step index of each row, 0 .. n_steps
    position: FloatArray  # (rows, n_dof), m or rad
    velocity: FloatArray  # (rows, n_dof)
    acceleration: FloatArray  # (rows, n_dof)
    gap: FloatArray  # (rows, n_units), m


def state_history(messages: Iterable[Any]) -> StateHistory:
    """Join VehicleState block messages (any order, no duplicates) into rows by step."""
    blocks = sorted(messages, key=lambda m: int(m.step))
    if not blocks:
        raise ValueError(f"no {VEHICLE_STATE.path} messages")
    steps = np.concatenate([int(m.step) + np.arange(int(m.rows)) for m in blocks])

    def join(name: str) -> FloatArray:
        return np.concatenate([np.asarray(getattr(m, name), dtype=float).reshape(int(m.rows), -1) for m in blocks])

    return StateHistory(steps, join("position"), join("velocity"), join("acceleration"), join("gap"))


def final_metrics(bag: Path) -> dict[str, dict[str, float]]:
    """The final ride_metrics of a bag: location -> metric -> value (SI); empty without
    them. Only the run's own: a final message must be for the run's last step (n_steps of
    its run_config), and there is one; ValueError for any other final message (a stranger's
    in the bag), so that no other run's numbers are taken for this one's."""
    configs = [m for _, _, m in read_messages(bag, [RUN_CONFIG.path])]
    finals = [m for _, _, m in read_messages(bag, [RIDE_METRICS.path]) if m.final]
    if not configs or not finals:
        return {}
    last = int(configs[0].n_steps)
    if len(configs) > 1 or len(finals) > 1 or int(finals[0].step) != last:
        steps = ", ".join(str(int(m.step)) for m in finals)
        raise ValueError(
            f"{bag}: final {RIDE_METRICS.path} for step(s) {steps} and {len(configs)} run_config(s); "
            f"a run has one, for its last step {last}: another publisher's messages are in the bag"
        )
    msg = finals[0]
    return {
        location: {name: float(getattr(msg, name)[i]) for name in METRIC_FIELDS}
        for i, location in enumerate(msg.location)
    }


COMPLETE_KEY = "pmeds_ros.complete"  # custom_data in metadata.yaml: "true" or "false", set by the recorder
PROBLEM_KEY = "pmeds_ros.problem"  # custom_data: why the bag is incomplete
THINNED_KEY = "pmeds_ros.thinned"  # custom_data: which recorded topic holds fewer steps than the run, and how


def bag_thinning(bag: Path) -> str | None:
    """What the recorder left out of the bag on purpose (`pmeds-ros run --thin-state`), or
    None for a bag with every step of every topic."""
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    value = (info.get("custom_data") or {}).get(THINNED_KEY)
    return None if value is None else str(value)


def bag_problem(bag: Path) -> str | None:
    """None for a complete bag: closed, marked complete by the recorder (every step of
    every per-block topic, checked for continuity as it was recorded), with the DONE status
    and the final ride metrics. Otherwise what is wrong with it, in one line."""
    metadata = bag / "metadata.yaml"
    if not metadata.is_file():
        return f"{bag}: no metadata.yaml (not a bag, or its recorder did not close it)"
    try:
        info = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]
        custom = info.get("custom_data") or {}
        if custom.get(COMPLETE_KEY) != "true":
            return f"{bag}: incomplete: {custom.get(PROBLEM_KEY, 'not marked complete by the recorder')}"
        done = any(m.state == 2 for _, _, m in read_messages(bag, [RUN_STATUS.path]))  # RunStatus.DONE
        if not done or not final_metrics(bag):
            return f"{bag}: no DONE status or no final ride metrics"
    except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError, ReaderError) as exc:
        return f"{bag}: unreadable: {exc}".replace("\n", " ")
    return None


def bag_complete(bag: Path) -> bool:
    """True for a complete bag (see `bag_problem`)."""
    return bag_problem(bag) is None
