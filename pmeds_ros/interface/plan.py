"""The run plan: which nodes a run starts, each node's parameters, and the run's topics with
the nodes that subscribe to each, all derived from the node table (`interface.nodes`), the
topic table (`interface.topics`) and the run's options.

The orchestrator writes it into the run folder (plan.yaml) and hands its path to every
node as parameter `run_plan`: a publisher waits for the subscribers the plan names, and
the recorder records the plan's recorded topics and checks each for continuity by its
`sequence`, so that a node added by a row of the table alone is recorded and checked. No
ROS imports.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import yaml

from pmeds_ros.interface.nodes import COMMON, Fixed, FromRun, NodeSpec, Option, RunFacts, Source
from pmeds_ros.interface.topics import CONSUMER_PROGRESS, CONTROL_COMMAND, TOPICS, Qos, Topic

# always among the run's topics: an outside controller may publish it (recorded when one does)
ALWAYS = (CONTROL_COMMAND,)


class Options(Protocol):
    """What the plan reads of the run's options (orchestrator.RunOptions); the fields the
    node table names (`nodes.Option`, `NodeSpec.started_by`) are read by name."""

    flow_control: bool


@dataclass(frozen=True)
class RunPlaces:
    """Where a run's files go."""

    scenario_file: Path  # the resolved scenario YAML
    plan_file: Path  # this plan as YAML
    bag: Path  # the bag folder (not there yet)
    name: str  # the run's name


@dataclass(frozen=True)
class PlannedNode:
    name: str
    module: str
    niceness: int
    parameters: dict[str, str]  # name -> value as `-p name:=value` reads it (YAML)
    flow_controlled: bool


@dataclass(frozen=True)
class RunPlan:
    nodes: tuple[PlannedNode, ...]  # in start order
    # every topic of the run, `subscribers` the run's nodes that subscribe to it
    topics: tuple[Topic, ...]
    consumers: tuple[str, ...]  # the nodes the dynamics waits for (empty without flow control)
    # topic name -> the run's nodes that publish it: any other publisher is a stranger
    # (topics.OPEN aside), whose messages the run must not count
    publishers: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n.name for n in self.nodes)

    @property
    def recorded(self) -> tuple[Topic, ...]:
        return tuple(t for t in self.topics if t.recorded)

    def topic(self, name: str) -> Topic | None:
        """The run's topic of this (table) name, or None."""
        return next((t for t in self.topics if t.name == name), None)

    def publishers_of(self, name: str) -> tuple[str, ...]:
        """The run's nodes that publish the topic of this (table) name (none for a topic
        only an outside node publishes, like control_command without --start-skyhook)."""
        return self.publishers.get(name, ())

    def node(self, name: str) -> PlannedNode:
        return next(n for n in self.nodes if n.name == name)

    def to_yaml(self) -> str:
        return yaml.safe_dump(
            {
                "nodes": [
                    {
                        "name": n.name,
                        "module": n.module,
                        "niceness": n.niceness,
                        "flow_controlled": n.flow_controlled,
                        "parameters": n.parameters,
                    }
                    for n in self.nodes
                ],
                "consumers": list(self.consumers),
                "topics": [{**_topic_record(t), "publishers": list(self.publishers_of(t.name))} for t in self.topics],
            },
            sort_keys=False,
        )

    @classmethod
    def from_yaml(cls, text: str) -> RunPlan:
        data = yaml.safe_load(text)
        nodes = tuple(
            PlannedNode(
                str(n["name"]),
                str(n["module"]),
                int(n["niceness"]),
                {str(k): str(v) for k, v in n["parameters"].items()},
                bool(n["flow_controlled"]),
            )
            for n in data["nodes"]
        )
        publishers = {str(t["name"]): tuple(str(p) for p in t.get("publishers", ())) for t in data["topics"]}
        return cls(
            nodes, tuple(_topic(t) for t in data["topics"]), tuple(str(c) for c in data["consumers"]), publishers
        )


def read_plan(path: str | Path) -> RunPlan:
    """The run plan a node's `run_plan` parameter names."""
    return RunPlan.from_yaml(Path(path).read_text())


def started(spec: NodeSpec, options: Options) -> bool:
    """Whether a run with these options starts the node."""
    if spec.started_by is None:
        return True
    value = getattr(options, spec.started_by)
    return value is not None and value is not False


def plan_run(specs: Sequence[NodeSpec], options: Options, places: RunPlaces, facts: RunFacts) -> RunPlan:
    """The plan of a run of the table `specs` (start order) with these options."""
    run = [s for s in specs if started(s, options)]
    names = [s.name for s in run]
    # the recorder last: it consumes the others' output too (ride_metrics), so of consumers
    # equally far behind, the dynamics names another one as the one it waits for
    flow_controlled = tuple(sorted((s.name for s in run if s.flow_controlled), key=lambda n: n == "recorder"))
    consumers = flow_controlled if options.flow_control else ()
    published = [t for s in run for t in s.topics(facts)]
    publishers: dict[str, tuple[str, ...]] = {}
    for s in run:
        for t in s.topics(facts):
            publishers[t.name] = (*publishers.get(t.name, ()), s.name)
    if flow_controlled:
        published.append(CONSUMER_PROGRESS)
        publishers[CONSUMER_PROGRESS.name] = flow_controlled
    published += ALWAYS
    unique: dict[str, Topic] = {}
    for t in published:
        unique.setdefault(t.name, t)
    table = [t.name for t in TOPICS]  # the table's topics in its order, then the others as published
    ordered = [unique[n] for n in table if n in unique] + [t for n, t in unique.items() if n not in table]
    topics = tuple(replace(t, subscribers=_subscribers(t, run)) for t in ordered)
    values: dict[FromRun, str] = {
        FromRun.SCENARIO_FILE: str(places.scenario_file.resolve()),
        FromRun.RUN_PLAN: str(places.plan_file.resolve()),
        FromRun.BAG: str(places.bag.resolve()),
        FromRun.RUN_NAME: places.name,
        FromRun.GRAPH: ",".join(names),  # each publisher waits for every node that subscribes
        FromRun.CONSUMERS: ",".join(consumers),
    }
    nodes = tuple(
        PlannedNode(
            s.name,
            s.module,
            s.niceness,
            {p.name: _value(p.source, options, values) for p in (*COMMON, *s.parameters)},
            s.flow_controlled,
        )
        for s in run
    )
    return RunPlan(nodes, topics, consumers, publishers)


def _subscribers(topic: Topic, run: Sequence[NodeSpec]) -> tuple[str, ...]:
    """The run's nodes that subscribe to `topic`: those its table entry names, those whose
    row declares it, and the recorder if it records it from its own messages (not
    `recorded_from` another topic's)."""
    return tuple(
        s.name
        for s in run
        if s.name in topic.subscribers
        or any(c.name == topic.name for c in s.consumes)
        or (topic.recorded and topic.recorded_from is None and s.name == "recorder")
    )


def _value(source: Source, options: Options, run: dict[FromRun, str]) -> str:
    if isinstance(source, Fixed):
        return source.value
    if isinstance(source, Option):
        value = getattr(options, source.field)
        return repr(float(value)) if source.kind is float else str(int(value))
    return json.dumps(run[source])  # a YAML string whatever it holds: a run named 123 stays a name


def _topic_record(t: Topic) -> dict[str, Any]:
    return {
        "name": t.name,
        "type": t.type,
        "durability": t.qos.durability,
        "depth": t.qos.depth,
        "rate": t.rate,
        "publisher": t.publisher,
        "content": t.content,
        "recorded": t.recorded,
        "subscribers": list(t.subscribers),
        "sequence": t.sequence,
        "recorded_from": t.recorded_from,
    }


def _topic(r: dict[str, Any]) -> Topic:
    return Topic(
        str(r["name"]),
        str(r["type"]),
        Qos(r["durability"], int(r["depth"])),
        str(r["rate"]),
        str(r["publisher"]),
        str(r["content"]),
        recorded=bool(r["recorded"]),
        subscribers=tuple(str(s) for s in r["subscribers"]),
        sequence=r["sequence"],
        recorded_from=r.get("recorded_from"),
    )
