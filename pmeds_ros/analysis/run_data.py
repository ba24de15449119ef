"""A recorded run read back from its bag: the scenario it was produced with, every
step's state, the magnet forces at the coupling steps and the live final metrics."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pmeds_ros.bagio import StateHistory, final_metrics, read_messages, state_history
from pmeds_ros.config import validate
from pmeds_ros.interface.topics import MAGNET_FORCES, RUN_CONFIG, VEHICLE_STATE
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.ride.metrics import PointMetrics, vehicle_metrics
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.monolithic import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import Vehicle


@dataclass(frozen=True)
class ForceHistory:
    """magnet_forces at the coupling steps: arrays (blocks, n_units) in SI."""

    steps: FloatArray  # (blocks,), step index of each row
    gap: FloatArray  # m
    lift: FloatArray  # N
    drag: FloatArray  # N
    damping: FloatArray  # N, end-plate force on the magnet


@dataclass(frozen=True)
class RunData:
    bag: Path
    name: str
    scenario: Scenario
    resolved: dict[str, Any]  # the scenario as recorded (YAML mapping)
    vehicle: Vehicle
    history: StateHistory
    forces: ForceHistory
    live_metrics: dict[str, dict[str, float]]  # final ride_metrics: location -> field -> value

    @property
    def time_step(self) -> float:
        return self.scenario.run.time_step

    @property
    def time(self) -> FloatArray:
        """s, (rows,)"""
        result: FloatArray = self.history.steps * self.time_step
        return result


def load_run(bag: Path, tables: ForceTables | None = None) -> RunData:
    """Read a bag written by `pmeds-ros run`. The vehicle (measuring points) is rebuilt
    from the scenario stored in the bag's run_config."""
    if not (bag / "metadata.yaml").is_file():
        raise ValueError(f"{bag}: not a rosbag2 bag (no metadata.yaml)")
    configs = [m for _, _, m in read_messages(bag, [RUN_CONFIG.path])]
    if not configs:
        raise ValueError(f"{bag}: no {RUN_CONFIG.path}: the bag does not say how it was produced")
    resolved = yaml.safe_load(configs[0].scenario)
    scenario = validate(Scenario, resolved, f"{bag} ({RUN_CONFIG.path})")
    tables = tables if tables is not None else load_tables(scenario.electromagnetics)
    states = [m for _, _, m in read_messages(bag, [VEHICLE_STATE.path])]
    history = state_history(states)
    forces = sorted((m for _, _, m in read_messages(bag, [MAGNET_FORCES.path])), key=lambda m: int(m.step))

    def rows(name: str) -> FloatArray:
        return np.array([np.asarray(getattr(m, name), dtype=float) for m in forces])

    force_history = ForceHistory(
        np.array([float(m.step) for m in forces]), rows("gap"), rows("lift"), rows("drag"), rows("damping")
    )
    return RunData(
        bag=bag,
        name=str(configs[0].run_name),
        scenario=scenario,
        resolved=resolved,
        vehicle=build_vehicle(scenario, tables),
        history=history,
        forces=force_history,
        live_metrics=final_metrics(bag),
    )


def offline_metrics(run: RunData, partial: bool = False) -> dict[str, PointMetrics]:
    """Every ride metric recomputed from the bag's states with the metrics node's code.
    Needs the whole run (steps 0 .. n_steps), or with `partial` the steps from 0 on
    without a gap (a run cut short), which must reach past the settling time."""
    steps, expected = run.history.steps, run.scenario.run.n_steps + 1
    contiguous = steps.size > 0 and steps[0] == 0 and steps[-1] == steps.size - 1
    if not contiguous or (not partial and steps.size != expected):
        raise ValueError(
            f"{run.bag}: the bag holds {steps.size} of the run's {expected} steps"
            + ("" if contiguous else ", not consecutive from step 0")
        )
    if steps.size * run.time_step <= run.scenario.run.settle_time:
        raise ValueError(f"{run.bag}: the bag ends within the settling time ({run.scenario.run.settle_time:g} s)")
    return vehicle_metrics(
        run.vehicle.measuring_points,
        run.history.position,
        run.history.acceleration,
        run.time_step,
        run.scenario.run.settle_time,
    )


def compare(offline: dict[str, PointMetrics], live: dict[str, dict[str, float]]) -> float:
    """Largest relative difference between offline and live metrics (0 when equal)."""
    if set(offline) != set(live):
        raise ValueError(f"measuring points differ: offline {sorted(offline)}, live {sorted(live)}")
    worst = 0.0
    for point, metrics in offline.items():
        for name, value in asdict(metrics).items():
            other = live[point][name]
            if math.isnan(value) and math.isnan(other):
                continue
            worst = max(worst, abs(value - other) / max(abs(value), abs(other), 1e-300))
    return worst
