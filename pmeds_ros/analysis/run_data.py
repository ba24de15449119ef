"""A recorded run read back from its bag in one streaming pass: the scenario it was
produced with, its ride metrics recomputed with the metrics node's code, the live final
metrics, and what the plots need (histories thinned to at most PLOT_SAMPLES points,
acceleration PSDs averaged as the pass goes). Memory does not grow with the run's length.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import welch

from pmeds_ros.bagio import bag_thinning, final_metrics, read_messages
from pmeds_ros.config import parse_yaml, validate
from pmeds_ros.interface.topics import MAGNET_FORCES, RUN_CONFIG, VEHICLE_STATE
from pmeds_ros.physics.arrays import FloatArray, IntArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.ride.metrics import PointMetrics
from pmeds_ros.physics.ride.streaming import RideAccumulator
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.vehicle import (
    MeasuringPoint,
    Part,
    Vehicle,
    select_points,
    shown_bogies,
    shown_units,
    spread,
)

PLOT_SAMPLES = 20_000  # most points of a plotted history; longer runs are thinned to every d-th step
PSD_SEGMENT = 4096  # samples per Welch segment (Hann window, half overlap: scipy.signal.welch defaults)


def plotted_points(points: dict[str, MeasuringPoint]) -> list[str]:
    """The measuring points plotted (histories and PSDs): every car-body point, the bogies of
    `spread` and the first shown magnet unit (of the car: its body points, bogies 1, 4, 8
    and b1_fl; of a small rig every point)."""
    return select_points(points, Part.CAR_BODY) + shown_bogies(points) + shown_units(points)[:1]


def plotted_units(points: dict[str, MeasuringPoint]) -> list[int]:
    """Indices (into `Vehicle.unit_names`, ascending) of the magnet units whose gaps and
    forces are plotted: a rig's one unit; of the car the front pair of its first bogie, the
    middle left unit of its middle bogie and the rear left unit of its last (b1_fl, b1_fr,
    b4_ml, b8_rl)."""
    roles = [points[u].role for u in select_points(points, Part.MAGNET_UNIT)]
    numbered = [r for r in roles if r.bogie is not None]
    if not numbered:
        return sorted(r.unit for r in roles if r.unit is not None)
    chosen: list[int] = []
    # per bogie of `spread`: which slot along it (0 front, 1 middle, -1 rear) and how many sides (left first)
    for bogie, (slot, sides) in zip(spread([r.bogie or 0 for r in numbered]), ((0, 2), (1, 1), (-1, 1)), strict=False):
        on = [r for r in numbered if r.bogie == bogie]
        xs = sorted({r.x for r in on}, reverse=True)
        at = sorted((r for r in on if r.x == xs[slot if slot < len(xs) else -1]), key=lambda r: -r.y)
        chosen += [r.unit for r in at[:sides] if r.unit is not None]
    return sorted(chosen)


class StreamingWelch:
    """Welch's PSD of a signal fed in pieces, equal to `scipy.signal.welch(x, fs,
    nperseg=segment)` of the whole signal (or nperseg=len(x) if it is shorter than a
    segment). Holds one segment."""

    def __init__(self, fs: float, segment: int = PSD_SEGMENT) -> None:
        self.fs, self.segment, self.hop = fs, segment, segment - segment // 2
        self.buffer = np.zeros(0)
        self.total: FloatArray | None = None
        self.count = 0

    def add(self, x: FloatArray) -> None:
        self.buffer = np.concatenate([self.buffer, x])
        while self.buffer.size >= self.segment:
            _, pxx = welch(self.buffer[: self.segment], fs=self.fs, nperseg=self.segment)
            self.total = pxx if self.total is None else self.total + pxx
            self.count += 1
            self.buffer = self.buffer[self.hop :]

    def result(self) -> tuple[FloatArray, FloatArray]:
        """(f Hz, PSD (unit^2/Hz)); empty arrays for fewer than two samples."""
        if self.total is None:
            if self.buffer.size < 2:
                return np.zeros(0), np.zeros(0)
            f, pxx = welch(self.buffer, fs=self.fs, nperseg=self.buffer.size)
            return f, pxx
        f = np.fft.rfftfreq(self.segment, d=1.0 / self.fs)
        mean: FloatArray = self.total / self.count
        return f, mean


@dataclass(frozen=True)
class PointTrace:
    """One measuring point's signals at the thinned steps, each (samples,)."""

    vertical: FloatArray  # m
    vertical_acceleration: FloatArray  # m/s^2
    lateral: FloatArray  # m
    lateral_acceleration: FloatArray  # m/s^2


@dataclass(frozen=True)
class ForceHistory:
    """magnet_forces at (thinned) coupling steps: arrays (samples, shown units) in SI."""

    steps: IntArray  # (samples,), step index of each row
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
    first_step: int  # -1 without vehicle_state
    steps_read: int  # consecutive steps from first_step
    gap_after: int | None  # the step after which the bag's steps stop following on (None: they do not)
    metrics: dict[str, PointMetrics] | None  # offline, over the steps read; None before the settling time ends
    live_metrics: dict[str, dict[str, float]]  # final ride_metrics: location -> field -> value
    thinning: int  # plotted histories hold every thinning-th step
    steps: IntArray  # (samples,), the plotted steps
    points: dict[str, PointTrace]  # the plotted measuring points
    units: tuple[str, ...]  # the plotted magnet units
    gap: FloatArray  # (samples, units), m
    forces: ForceHistory
    psd: dict[str, tuple[FloatArray, FloatArray]]  # point -> (f Hz, vertical acceleration PSD (m/s^2)^2/Hz)
    thinned: str | None = None  # what the recorder left out (bagio.bag_thinning); then no metrics, no PSDs

    @property
    def time_step(self) -> float:
        return self.scenario.run.time_step

    @property
    def time(self) -> FloatArray:
        """s, (samples,) of the plotted steps"""
        result: FloatArray = self.steps * self.time_step
        return result


def load_run(bag: Path, tables: ForceTables | None = None) -> RunData:
    """Read a bag written by `pmeds-ros run` in one pass over its vehicle_state and
    magnet_forces. The vehicle (measuring points) is rebuilt from the scenario stored in
    the bag's run_config. The metrics cover the steps that follow on from step 0. Of a
    thinned bag (`run --thin-state`) only the plotted histories are read: its metrics
    cannot be recomputed."""
    if not (bag / "metadata.yaml").is_file():
        raise ValueError(f"{bag}: not a rosbag2 bag (no metadata.yaml)")
    config = next((m for _, _, m in read_messages(bag, [RUN_CONFIG.path])), None)
    if config is None:
        raise ValueError(f"{bag}: no {RUN_CONFIG.path}: the bag does not say how it was produced")
    resolved = parse_yaml(config.scenario, f"{bag} ({RUN_CONFIG.path})")
    scenario = validate(Scenario, resolved, f"{bag} ({RUN_CONFIG.path})")
    tables = tables if tables is not None else load_tables(scenario.electromagnetics)
    vehicle = build_vehicle(scenario, tables)
    thinned = bag_thinning(bag)
    reader = _Pass(bag, scenario, vehicle, thinned is not None)
    for topic, _, msg in read_messages(bag, [VEHICLE_STATE.path, MAGNET_FORCES.path]):
        if topic == VEHICLE_STATE.path:
            reader.state(msg)
        else:
            reader.force(msg)
    return reader.finish(str(config.run_name), resolved, final_metrics(bag), thinned)


class _Pass:
    """The state of the one pass over a bag."""

    def __init__(self, bag: Path, scenario: Scenario, vehicle: Vehicle, thinned: bool) -> None:
        run = scenario.run
        self.thinned = thinned
        self.bag, self.scenario, self.vehicle, self.n = bag, scenario, vehicle, vehicle.n_dof
        self.ride = RideAccumulator(vehicle.measuring_points, run.time_step, run.settle_time, self.n)
        self.thinning = max(1, math.ceil((run.n_steps + 1) / PLOT_SAMPLES))
        self.force_thinning = max(1, math.ceil((run.n_steps // run.coupling_steps + 1) / PLOT_SAMPLES))
        self.start = round(run.settle_time / run.time_step)
        self.points = plotted_points(vehicle.measuring_points)
        self.unit_index = plotted_units(vehicle.measuring_points)
        mp = vehicle.measuring_points
        self.projection = np.column_stack(
            [mp[p].vertical for p in self.points] + [mp[p].lateral for p in self.points]
        )  # (n_dof, 2 points)
        self.welch = {p: StreamingWelch(1.0 / run.time_step) for p in self.points}
        self.first = -1
        self.next = -1
        self.gap_after: int | None = None
        self.steps: list[IntArray] = []
        self.z: list[FloatArray] = []
        self.a: list[FloatArray] = []
        self.gaps: list[FloatArray] = []
        self.force_rows: list[tuple[int, FloatArray, FloatArray, FloatArray, FloatArray]] = []
        self.forces_seen = 0

    def state(self, msg: Any) -> None:
        first, rows = int(msg.step), int(msg.rows)
        if self.gap_after is not None:
            return
        if self.first < 0:
            self.first = self.next = first
        if first != self.next and not (self.thinned and first > self.next):
            self.gap_after = self.next - 1
            return
        position = np.asarray(msg.position, dtype=float).reshape(rows, self.n)
        acceleration = np.asarray(msg.acceleration, dtype=float).reshape(rows, self.n)
        if self.first == 0 and not self.thinned:
            self.ride.add(first, position, acceleration)
        self.next = first + rows
        steps = np.arange(first, first + rows)
        after = steps >= self.start
        if after.any() and not self.thinned:
            a = acceleration[after] @ self.projection[:, : len(self.points)]
            for j, p in enumerate(self.points):
                self.welch[p].add(a[:, j])
        keep = steps % self.thinning == 0
        if keep.any():
            self.steps.append(steps[keep])
            self.z.append(position[keep] @ self.projection)
            self.a.append(acceleration[keep] @ self.projection)
            self.gaps.append(np.asarray(msg.gap, dtype=float).reshape(rows, -1)[keep][:, self.unit_index])

    def force(self, msg: Any) -> None:
        self.forces_seen += 1
        if (self.forces_seen - 1) % self.force_thinning:
            return
        idx = self.unit_index
        self.force_rows.append(
            (
                int(msg.step),
                np.asarray(msg.gap, dtype=float)[idx],
                np.asarray(msg.lift, dtype=float)[idx],
                np.asarray(msg.drag, dtype=float)[idx],
                np.asarray(msg.damping, dtype=float)[idx],
            )
        )

    def finish(
        self, name: str, resolved: dict[str, Any], live: dict[str, dict[str, float]], thinned: str | None
    ) -> RunData:
        k = len(self.points)
        steps = np.concatenate(self.steps) if self.steps else np.zeros(0, dtype=np.int64)
        z = np.concatenate(self.z) if self.z else np.zeros((0, 2 * k))
        a = np.concatenate(self.a) if self.a else np.zeros((0, 2 * k))
        traces = {p: PointTrace(z[:, j], a[:, j], z[:, k + j], a[:, k + j]) for j, p in enumerate(self.points)}
        units = len(self.unit_index)
        gap = np.concatenate(self.gaps) if self.gaps else np.zeros((0, units))
        rows = sorted(self.force_rows, key=lambda r: r[0])

        def column(i: int) -> FloatArray:
            return np.array([r[i] for r in rows]) if rows else np.zeros((0, units))

        metrics = self.ride.metrics() if self.ride.steps_in_metrics > 0 and not self.thinned else None
        return RunData(
            bag=self.bag,
            name=name,
            scenario=self.scenario,
            resolved=resolved,
            vehicle=self.vehicle,
            first_step=self.first,
            steps_read=max(0, self.next - self.first) if self.first >= 0 else 0,
            gap_after=self.gap_after,
            metrics=metrics,
            live_metrics=live,
            thinning=self.thinning,
            steps=steps,
            points=traces,
            units=tuple(self.vehicle.unit_names[i] for i in self.unit_index),
            gap=gap,
            forces=ForceHistory(
                np.array([r[0] for r in rows], dtype=np.int64), column(1), column(2), column(3), column(4)
            ),
            psd={} if self.thinned else {p: w.result() for p, w in self.welch.items()},
            thinned=thinned,
        )


def offline_metrics(run: RunData, partial: bool = False) -> dict[str, PointMetrics]:
    """Every ride metric recomputed from the bag's states with the metrics node's code.
    Needs the whole run (steps 0 .. n_steps), or with `partial` the steps from 0 on
    without a gap (a run cut short), which must reach past the settling time."""
    if run.thinned is not None:
        raise ValueError(f"{run.bag}: thinned ({run.thinned}): its metrics cannot be recomputed")
    expected = run.scenario.run.n_steps + 1
    contiguous = run.first_step == 0 and run.gap_after is None
    if not contiguous or (not partial and run.steps_read != expected):
        where = (
            ""
            if contiguous
            else (", not from step 0" if run.first_step != 0 else f", with a gap after step {run.gap_after}")
        )
        raise ValueError(f"{run.bag}: the bag holds {run.steps_read} consecutive of the run's {expected} steps{where}")
    if run.metrics is None:
        raise ValueError(f"{run.bag}: the bag ends within the settling time ({run.scenario.run.settle_time:g} s)")
    return run.metrics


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
