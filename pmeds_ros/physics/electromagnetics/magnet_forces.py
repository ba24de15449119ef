"""Forces on every magnet unit for one step, from the vehicle's unit kinematics and the
track excitation; the force node is a thin wrapper of `unit_forces`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pmeds_ros.errors import GapLimitError
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables


@dataclass(frozen=True)
class ForceSample:
    """Per-unit forces and local derivatives at one step, each shape (n_units,)."""

    gap: FloatArray  # m
    gap_rate: FloatArray  # m/s
    lift: FloatArray  # N, + up, with the heave damping's part -c_L * gap_rate
    lift_dgap: FloatArray  # N/m
    drag: FloatArray  # N
    drag_dgap: FloatArray  # N/m
    lateral: FloatArray  # N, + left
    lateral_damping: FloatArray  # N s/m
    damping: FloatArray  # N, vertical force of the damping plates on the magnet
    damping_drelative_speed: FloatArray  # N s/m
    track_vertical_velocity: FloatArray  # m/s, rate of the track under the unit


class TouchdownError(GapLimitError):
    """A magnet unit's gap reached a physical limit: the model does not integrate contact.
    The integrator's check at every step (simulation/gap_events.py) names the event and
    the mode; this one, at the coupling steps, is the force node's last guard."""


def unit_forces(
    tables: ForceTables,
    speed: float,
    unit_height: FloatArray,
    unit_vertical_velocity: FloatArray,
    unit_lateral_velocity: FloatArray,
    unit_relative_velocity: FloatArray,
    track_vertical: FloatArray,
    track_vertical_velocity: FloatArray,
    track_lateral_velocity: FloatArray,
) -> ForceSample:
    """Forces for units whose faces are `unit_height` m above the smooth track plate
    (moving at the given vertical, lateral and plate-relative velocities, m/s) over a
    track raised by `track_vertical` m (rates in m/s) at forward `speed` m/s. The lift
    includes the heave damping: L(gap, speed) - c_L(gap, speed) * gap rate."""
    gap = unit_height - track_vertical
    if np.any(gap <= 0.0):
        k = int(np.argmin(gap))
        raise TouchdownError(f"magnet unit {k} touched down: gap {gap[k] * 1e3:.2f} mm")
    f = tables.evaluate(gap, speed, unit_relative_velocity)
    lateral = -f.lateral_damping * (unit_lateral_velocity - track_lateral_velocity)
    gap_rate = unit_vertical_velocity - track_vertical_velocity
    return ForceSample(
        gap=gap,
        gap_rate=gap_rate,
        lift=f.lift - f.heave_damping * gap_rate,
        lift_dgap=f.lift_dgap,
        drag=f.drag,
        drag_dgap=f.drag_dgap,
        lateral=lateral,
        lateral_damping=f.lateral_damping,
        damping=f.damping,
        damping_drelative_speed=f.damping_drelative_speed,
        track_vertical_velocity=np.asarray(track_vertical_velocity, dtype=float),
    )
