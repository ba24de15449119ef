"""A node added to a run by a row of the node table alone (no orchestrator or recorder
code names it): it is started with the table's parameters, its topic is recorded, and the
recorder checks it for continuity like the rig's own per-block topics."""

from __future__ import annotations

from pathlib import Path

import pytest

from pmeds_ros.bagio import bag_problem, read_messages
from pmeds_ros.config import load_scenario
from pmeds_ros.interface.nodes import NODES, Fixed, NodeSpec, Param
from pmeds_ros.interface.plan import read_plan
from pmeds_ros.interface.topics import CLOCK
from pmeds_ros.orchestrator import RunError, RunOptions, run, run_files
from tests.orchestrator.probe_node import PROBE

pytestmark = pytest.mark.graph  # real node processes: the slow tier

SHORT = ["run.duration=0.5", "run.settle_time=0.1"]


def probe(skip: int = -1) -> NodeSpec:
    return NodeSpec(
        "probe",
        "tests.orchestrator.probe_node",
        niceness=10,
        parameters=(Param("skip_message", Fixed(str(skip))),),
        publishes=(PROBE,),
        consumes=(CLOCK,),
    )


def with_probe(spec: NodeSpec) -> tuple[NodeSpec, ...]:
    return (*NODES[:-1], spec, NODES[-1])  # the dynamics last, as in the rig's table


def test_a_node_of_a_table_row_is_recorded_and_checked(tmp_path: Path) -> None:
    scenario, resolved = load_scenario(overrides=SHORT)
    report = run(scenario, resolved, RunOptions(bag_dir=tmp_path, name="probe", quiet=True), with_probe(probe()))
    assert bag_problem(report.bag) is None  # complete: every block of every checked topic
    plan = read_plan(run_files(report.bag) / "plan.yaml")
    subscribers = {t.name: t.subscribers for t in plan.topics}
    assert subscribers[PROBE.name] == ("recorder",)  # recorded: the recorder subscribes
    assert "probe" in subscribers[CLOCK.name]  # the dynamics' clock waits for it
    stamps: dict[str, list[int]] = {PROBE.path: [], CLOCK.path: []}
    for topic, t, _ in read_messages(report.bag, list(stamps)):
        stamps[topic].append(t)
    run_ = scenario.run
    block_ns = round(run_.time_step * 1e9) * run_.coupling_steps
    assert stamps[PROBE.path] == [k * block_ns for k in range(run_.n_steps // run_.coupling_steps + 1)]
    assert stamps[PROBE.path] == stamps[CLOCK.path]
    assert report.peak_rss.keys() >= {"probe", "recorder", "dynamics"}


def test_a_gap_in_its_topic_is_named(tmp_path: Path) -> None:
    scenario, resolved = load_scenario(overrides=SHORT)
    c = scenario.run.coupling_steps
    with pytest.raises(RunError) as failed:
        run(scenario, resolved, RunOptions(bag_dir=tmp_path, name="gap", quiet=True), with_probe(probe(skip=3)))
    gap = f"{PROBE.path}: steps {3 * c}..{4 * c - 1} missing"
    assert "node recorder stopped" in str(failed.value) and gap in str(failed.value), failed.value
    assert gap in (bag_problem(tmp_path / "gap") or "")
