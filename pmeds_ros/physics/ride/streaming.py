"""Ride metrics of a run as it goes: one Sperling window (5 s) at a time, in memory that
does not grow with the run's length.

Samples before the settling time are left out; from there the run is cut into
consecutive windows of `WINDOW` s. At each measuring point a closed window adds:
  - its Sperling W (seed Eqs. 8-9) to the list whose mean is the index;
  - its sum of squared accelerations and its sample count (the r.m.s.);
  - its largest |a| and |z| (peak acceleration, maximum displacement);
  - the sum of squares of its frequency-weighted acceleration (Wb vertical, Wd lateral),
    from the streaming `weighting.WeightingFilter`, which runs from step 0 so that it has
    settled when the metrics begin (the settling time's accelerations are held until
    then: memory of settle_time, not of the run).
A report adds the open window's part without closing it, so it costs one window, not the
history. The index is the mean over the closed windows; before the first window closes
it is the open window's W (as `metrics.sperling_index` does for a short signal).

The windows are cut at steps, not at message boundaries: rows added in any split give
bit-identical metrics (the live node adds the vehicle_state blocks as they arrive,
`analyze` the same blocks read from the bag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.blas import single_threaded_blas
from pmeds_ros.physics.ride.metrics import WINDOW, PointMetrics, sperling_window
from pmeds_ros.physics.ride.weighting import WeightingFilter
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint


@dataclass
class _Totals:
    """Sums over the closed windows of one direction, per measuring point (shape (points,))."""

    sum_squares: FloatArray  # (m/s^2)^2
    weighted_squares: FloatArray  # (m/s^2)^2
    peak: FloatArray  # m/s^2
    displacement: FloatArray  # m
    sperling: list[FloatArray] = field(default_factory=list)  # W per closed window, each (points,)

    @classmethod
    def zeros(cls, points: int) -> _Totals:
        return cls(np.zeros(points), np.zeros(points), np.zeros(points), np.zeros(points))


@dataclass(frozen=True)
class _WindowStats:
    """One window's contribution in one direction, per point (shape (points,))."""

    sum_squares: FloatArray
    weighted_squares: FloatArray
    peak: FloatArray
    displacement: FloatArray
    sperling: FloatArray


class RideAccumulator:
    """Streaming ride metrics at the vehicle's measuring points.

    `add(first_step, position, acceleration)` takes consecutive rows of generalised
    coordinates (rows, n_dof; m or rad) and accelerations (rows, n_dof), starting at
    step 0 and without gaps; `metrics()` gives the metrics of every step added so far
    after the settling time.
    """

    def __init__(
        self, measuring_points: dict[str, MeasuringPoint], time_step: float, settle_time: float, n_dof: int
    ) -> None:
        single_threaded_blas()  # the live node, analyze and the monolithic runner agree bit for bit
        self.names = list(measuring_points)
        self.vertical = np.column_stack([measuring_points[p].vertical for p in self.names])  # (n_dof, points)
        self.lateral = np.column_stack([measuring_points[p].lateral for p in self.names])
        self.moves = np.any(self.lateral != 0.0, axis=0)  # points with lateral motion
        self.sample_rate = 1.0 / time_step  # Hz
        self.start = round(settle_time / time_step)  # first step in the metrics
        self.per_window = max(1, round(WINDOW / time_step))  # steps per window
        self.settling = np.zeros((self.start, n_dof))  # accelerations before the metrics begin
        self.position = np.zeros((self.per_window, n_dof))  # the open window
        self.acceleration = np.zeros((self.per_window, n_dof))
        self.filled = 0  # rows of the open window
        self.next_step = 0  # the step the next add() must start with
        self.samples = 0  # samples in the closed windows
        points = len(self.names)
        self.totals = {"vertical": _Totals.zeros(points), "lateral": _Totals.zeros(points)}
        self.filters = {
            "vertical": WeightingFilter("Wb", self.sample_rate, points),
            "lateral": WeightingFilter("Wd", self.sample_rate, points),
        }

    @property
    def steps_in_metrics(self) -> int:
        """Samples the metrics cover so far (after the settling time)."""
        return self.samples + self.filled

    def add(self, first_step: int, position: FloatArray, acceleration: FloatArray) -> None:
        """Rows of steps first_step .. first_step + rows - 1; ValueError if they do not
        follow the previous ones."""
        if first_step != self.next_step:
            raise ValueError(f"rows from step {first_step} added after step {self.next_step - 1}: steps must follow")
        if position.shape != acceleration.shape or position.ndim != 2 or position.shape[1] != self.position.shape[1]:
            raise ValueError(
                f"position {position.shape} and acceleration {acceleration.shape} must both be "
                f"(rows, {self.position.shape[1]})"
            )
        rows = position.shape[0]
        self.next_step = first_step + rows
        skip = min(rows, max(0, self.start - first_step))
        if skip:
            self.settling[first_step : first_step + skip] = acceleration[:skip]
            if first_step + skip == self.start:  # settled: run the filters over the settling time
                for direction, projection in (("vertical", self.vertical), ("lateral", self.lateral)):
                    self.filters[direction](self.settling @ projection)
        i = skip
        while i < rows:
            take = min(rows - i, self.per_window - self.filled)
            self.position[self.filled : self.filled + take] = position[i : i + take]
            self.acceleration[self.filled : self.filled + take] = acceleration[i : i + take]
            self.filled += take
            i += take
            if self.filled == self.per_window:
                self._close()

    def _close(self) -> None:
        for direction, stats in self._window(self.per_window, advance=True).items():
            t = self.totals[direction]
            t.sum_squares += stats.sum_squares
            t.weighted_squares += stats.weighted_squares
            np.maximum(t.peak, stats.peak, out=t.peak)
            np.maximum(t.displacement, stats.displacement, out=t.displacement)
            t.sperling.append(stats.sperling)
        self.samples += self.per_window
        self.filled = 0

    def _window(self, rows: int, advance: bool = False) -> dict[str, _WindowStats]:
        """Statistics of the open window's first `rows` rows, per direction; `advance`:
        the weighting filters move on past them (the window is closed)."""
        out: dict[str, _WindowStats] = {}
        directions: tuple[tuple[Literal["vertical", "lateral"], FloatArray], ...] = (
            ("vertical", self.vertical),
            ("lateral", self.lateral),
        )
        for direction, projection in directions:
            # whole-window products: the same shapes whichever way the rows arrived
            z = self.position[:rows] @ projection  # (rows, points)
            a = self.acceleration[:rows] @ projection
            weighting = self.filters[direction]
            if advance:
                weighted = weighting(a)
            else:
                saved = weighting.state.copy()
                weighted = weighting(a)
                weighting.state = saved
            out[direction] = _WindowStats(
                sum_squares=np.sum(a * a, axis=0),
                weighted_squares=np.sum(weighted * weighted, axis=0),
                peak=np.max(np.abs(a), axis=0),
                displacement=np.max(np.abs(z), axis=0),
                sperling=np.array([sperling_window(a[:, j], self.sample_rate, direction) for j in range(a.shape[1])]),
            )
        return out

    def metrics(self) -> dict[str, PointMetrics]:
        """The metrics at every measuring point over the steps added after the settling
        time; ValueError if there are none. Lateral metrics are NaN at points that do
        not move laterally."""
        count = self.steps_in_metrics
        if count == 0:
            raise ValueError(f"no steps after the settling time (step {self.start}) yet")
        partial = self._window(self.filled) if self.filled else None
        values: dict[str, dict[str, FloatArray]] = {}
        for direction, t in self.totals.items():
            squares, weighted = t.sum_squares.copy(), t.weighted_squares.copy()
            peak, displacement = t.peak.copy(), t.displacement.copy()
            if partial is not None:
                p = partial[direction]
                squares += p.sum_squares
                weighted += p.weighted_squares
                np.maximum(peak, p.peak, out=peak)
                np.maximum(displacement, p.displacement, out=displacement)
            if t.sperling:
                sperling = np.mean(np.stack(t.sperling), axis=0)
            else:
                assert partial is not None
                sperling = partial[direction].sperling
            values[direction] = {
                "sperling": sperling,
                "rms": np.sqrt(squares / count),
                "peak": peak,
                "displacement": displacement,
                "weighted": np.sqrt(weighted / count),
            }
        out = {}
        nan = math.nan
        for j, name in enumerate(self.names):
            v, lat, moves = values["vertical"], values["lateral"], bool(self.moves[j])
            out[name] = PointMetrics(
                sperling_vertical=float(v["sperling"][j]),
                rms_vertical_acceleration=float(v["rms"][j]),
                peak_vertical_acceleration=float(v["peak"][j]),
                max_vertical_displacement=float(v["displacement"][j]),
                weighted_rms_vertical=float(v["weighted"][j]),
                sperling_lateral=float(lat["sperling"][j]) if moves else nan,
                rms_lateral_acceleration=float(lat["rms"][j]) if moves else nan,
                peak_lateral_acceleration=float(lat["peak"][j]) if moves else nan,
                max_lateral_displacement=float(lat["displacement"][j]) if moves else nan,
                weighted_rms_lateral=float(lat["weighted"][j]) if moves else nan,
            )
        return out


def vehicle_metrics(
    measuring_points: dict[str, MeasuringPoint],
    position: FloatArray,
    acceleration: FloatArray,
    time_step: float,
    settle_time: float,
) -> dict[str, PointMetrics]:
    """Metrics at each measuring point from whole histories of the generalised
    coordinates and accelerations (rows from step 0, n_dof), leaving out the first
    `settle_time` s: the accumulator fed in one go."""
    accumulator = RideAccumulator(measuring_points, time_step, settle_time, position.shape[1])
    accumulator.add(0, position, acceleration)
    return accumulator.metrics()
