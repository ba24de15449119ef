"""Static trim: the levitation heights at which the lift carries the static loads."""

from __future__ import annotations

import numpy as np

from pmeds_ros.errors import ConfigurationError
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables


class TrimError(ConfigurationError):
    """No gap in the force table carries the load."""


def trim_height(tables: ForceTables, speed: float, loads: FloatArray) -> FloatArray:
    """Gap (m) of each unit at which its lift equals its load (N, (n_units,)) at `speed`,
    to 1e-13 m: bisection on the table's bracket, every unit at once. (Not scipy's brentq:
    importing scipy.optimize costs each node process 0.3 s of start-up, 60 CPU-s per
    42-case sweep, for a root that bisection finds in 40 vectorised table calls.)"""
    lo, hi = float(tables.gaps[0]), float(tables.gaps[-1])
    none = np.zeros(loads.size)

    def lift(g: FloatArray) -> FloatArray:
        result: FloatArray = tables.evaluate(g, float(speed), none).lift
        return result

    at_lo, at_hi = lift(np.full(loads.size, lo)), lift(np.full(loads.size, hi))
    for i, load in enumerate(loads):
        if not at_hi[i] < load < at_lo[i]:
            raise TrimError(
                f"unit {i}: a load of {load:.0f} N is not carried between gaps {lo * 1e3:g} and {hi * 1e3:g} mm "
                f"at {speed:g} m/s (lift {at_lo[i]:.0f} .. {at_hi[i]:.0f} N); change the speed, load or magnets"
            )
    below, above = np.full(loads.size, lo), np.full(loads.size, hi)  # lift - load > 0 at below, < 0 above
    while float(np.max(above - below)) > 1e-13:
        mid = 0.5 * (below + above)
        carried = lift(mid) > loads
        below, above = np.where(carried, mid, below), np.where(carried, above, mid)
    result: FloatArray = 0.5 * (below + above)
    return result


def static_unit_loads(
    tables: ForceTables,
    speed: float,
    stiffness: FloatArray,
    height_map: FloatArray,
    gravity: FloatArray,
    iterations: int = 8,
) -> FloatArray:
    """Lift (N, (n_units,)) each unit carries in static equilibrium of a linear structure
    with suspension stiffness K0 (n, n), unit height map Pz (n_units, n) and generalised
    gravity force (n,), the units acting as springs of their levitation stiffness at the
    trimmed gaps. For a structure symmetric about its units' centroid the loads are equal
    and independent of the stiffness; otherwise a few fixed-point passes converge."""
    n_units = height_map.shape[0]
    none = np.zeros(n_units)
    k_unit = np.full(n_units, 1.0e5)  # N/m, any positive first guess
    loads = np.zeros(n_units)
    for _ in range(iterations):
        q = np.linalg.solve(stiffness + height_map.T @ (k_unit[:, None] * height_map), gravity)
        new = -k_unit * (height_map @ q)
        if np.allclose(new, loads, rtol=1e-12, atol=1e-9):
            break
        loads = new
        k_unit = -tables.evaluate(trim_height(tables, speed, loads), float(speed), none).lift_dgap
    return loads
