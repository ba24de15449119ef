"""The run a node process simulates: the scenario from its `scenario` parameter, with the
force tables and the trimmed vehicle."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pmeds_ros.config import validate
from pmeds_ros.errors import UsageError
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables, table_key
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import Vehicle


def default_track_blocks(coupling_steps: int, time_step: float) -> int:
    """Blocks per TrackExcitation message by default: 0.1 s of simulated time."""
    return max(1, round(0.1 / (coupling_steps * time_step)))


@dataclass
class RunContext:
    """The scenario a node runs, with the force tables and the trimmed vehicle."""

    scenario: Scenario
    resolved: dict[str, Any]
    tables: ForceTables
    vehicle: Vehicle

    @property
    def time_step_ns(self) -> int:
        return round(self.scenario.run.time_step * 1e9)


def load_context(node_name: str, scenario_path: str) -> RunContext:
    """The run context from a resolved scenario YAML (a node's `scenario` parameter)."""
    path = Path(scenario_path)
    if not path.is_file():
        raise UsageError(f"{node_name}: parameter scenario must name a resolved scenario YAML, got {scenario_path!r}")
    resolved = yaml.safe_load(path.read_text())
    scenario = validate(Scenario, resolved, str(path))
    tables = tables_for(scenario.electromagnetics)
    return RunContext(scenario, resolved, tables, build_vehicle(scenario, tables))


_TABLES: dict[str, ForceTables] = {}  # table key -> the tables, kept across a process's cases


def tables_for(model: Electromagnetics) -> ForceTables:
    """The force tables of `model`, read from the cache once per process: a warm graph's
    node runs case after case (the key covers the model's parameters and code, so equal
    keys mean equal tables)."""
    key = table_key(model)
    if key not in _TABLES:
        _TABLES.clear()  # one model at a time: a study over models does not grow the process
        _TABLES[key] = load_tables(model)
    return _TABLES[key]
