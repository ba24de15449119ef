"""The events that end a run physically: a magnet unit's gap closes to the touchdown
clearance, or opens past the lift-off gap (`Scenario.limits`). The error names the event,
the step, the unit and the vibration mode that built up.

The mode is found from the linear model at trim: the state (q, qdot) at the event, in the
mass-normalised modal coordinates eta = Phi^T M q of the undamped modes, has the energy
E_i = (etadot_i^2 + omega_i^2 eta_i^2) / 2 in mode i; the mode with the largest share is
reported with its frequency, damping ratio and dominant DOFs (`linear_model.modes`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pmeds_ros.errors import GapLimitError
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.scenario import GapLimits
from pmeds_ros.physics.vehicles.linear_model import LinearModel, Mode, modes
from pmeds_ros.physics.vehicles.vehicle import Vehicle

Event = Literal["touchdown", "lift-off"]


@dataclass(frozen=True)
class ModeShare:
    """The mode holding the largest share of the vibration energy of a state."""

    mode: Mode
    share: float  # of the total modal energy, 0..1


class GapEventError(GapLimitError):
    """A magnet unit reached a gap limit: the physics, not the model's range, ends the run."""

    def __init__(self, event: Event, step: int, unit: str, gap: float, limit: float, built_up: ModeShare) -> None:
        self.event, self.step, self.unit, self.gap, self.limit, self.built_up = event, step, unit, gap, limit, built_up
        m = built_up.mode
        side = "<=" if event == "touchdown" else ">="
        key = "touchdown_gap" if event == "touchdown" else "liftoff_gap"
        super().__init__(
            f"{event} of magnet unit {unit} at step {step}: gap {gap * 1e3:.2f} mm {side} {limit * 1e3:.2f} mm "
            f"(limits.{key}); the mode that built up: {m.frequency:.3f} Hz, damping ratio {m.damping_ratio:.4f} "
            f"({', '.join(m.dominant)}), {built_up.share:.0%} of the vibration energy"
        )


def dominant_mode(model: LinearModel, q: FloatArray, qdot: FloatArray) -> ModeShare:
    """The undamped mode of `model` with the largest energy in the state q (n,), qdot (n,)
    (m or rad from trim, m/s or rad/s)."""
    found = modes(model)
    shapes = np.column_stack([m.shape for m in found])  # (n, n), mass-normalised
    omega = 2.0 * np.pi * np.array([m.frequency for m in found])
    eta, eta_dot = shapes.T @ (model.mass @ q), shapes.T @ (model.mass @ qdot)
    energy = 0.5 * (eta_dot**2 + (omega * eta) ** 2)
    i = int(np.argmax(energy))
    total = float(np.sum(energy))
    return ModeShare(found[i], float(energy[i]) / total if total > 0 else 0.0)


def check_gap_limits(
    limits: GapLimits,
    vehicle: Vehicle,
    model: LinearModel,
    states: FloatArray,
    gaps: FloatArray,
    first_step: int,
) -> None:
    """Raise GapEventError at the first step where a unit's gap (m, (rows, n_units), rows
    consecutive steps from `first_step`, of the states (rows, 2n)) reached a limit."""
    closed = gaps <= limits.touchdown_gap
    opened = gaps >= limits.liftoff_gap
    hit = closed | opened
    if not np.any(hit):
        return
    row, unit = (int(i) for i in np.argwhere(hit)[0])
    n = vehicle.n_dof
    event: Event = "touchdown" if closed[row, unit] else "lift-off"
    limit = limits.touchdown_gap if event == "touchdown" else limits.liftoff_gap
    built_up = dominant_mode(model, states[row, :n], states[row, n:])
    raise GapEventError(event, first_step + row, vehicle.unit_names[unit], float(gaps[row, unit]), limit, built_up)
