"""Actuator commands: the example control law and the checks every command passes.

A command is one force per magnet unit (N, + pushing the magnet up), acting between the
magnet and the body that carries its damping plates (the reaction acts on that body);
the original design, whose units are fixed to their bogies, has no such actuator.
"""

from __future__ import annotations

import numpy as np

from pmeds_ros.errors import RigError
from pmeds_ros.physics.arrays import FloatArray


def skyhook(vertical_velocity: FloatArray, gain: float) -> FloatArray:
    """Skyhook damping of each magnet unit: F = -gain * (absolute vertical velocity of the
    magnet), gain in N s/m, velocities in m/s, shape (n_units,)."""
    result: FloatArray = -gain * np.asarray(vertical_velocity, dtype=float)
    return result


class CommandRejectedError(RigError):
    """A command that must not be integrated; the message says why."""


def check_command(force: FloatArray, n_units: int, limit: float) -> FloatArray:
    """The command as float64 (n_units,), or CommandRejectedError: wrong size, a value that is
    not finite, or a force beyond +-limit N."""
    values = np.asarray(force, dtype=float)
    if values.shape != (n_units,):
        raise CommandRejectedError(f"expected {n_units} forces, got {values.size}")
    bad = ~np.isfinite(values)
    if np.any(bad):
        raise CommandRejectedError(f"unit {int(np.argmax(bad))}: force is {values[bad][0]} (not finite)")
    over = np.abs(values) > limit
    if np.any(over):
        i = int(np.argmax(over))
        raise CommandRejectedError(f"unit {i}: force {values[i]:.6g} N is beyond the limit of +-{limit:g} N")
    return values
