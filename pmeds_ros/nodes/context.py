"""The run a node process simulates: the scenario from its `scenario` parameter, with the
force tables and the trimmed vehicle."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pmeds_ros.config import validate
from pmeds_ros.errors import UsageError
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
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
    tables = load_tables(scenario.electromagnetics)
    return RunContext(scenario, resolved, tables, build_vehicle(scenario, tables))
