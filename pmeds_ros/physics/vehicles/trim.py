"""Static trim: the levitation heights at which the lift carries the static loads."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables


class TrimError(ValueError):
    """No gap in the force table carries the load."""


def trim_height(tables: ForceTables, speed: float, loads: FloatArray) -> FloatArray:
    """Gap (m) of each unit at which its lift equals its load (N, (n_units,)) at `speed`."""
    lo, hi = float(tables.gaps[0]), float(tables.gaps[-1])
    none = np.zeros(1)

    def lift(g: float) -> float:
        return float(tables.evaluate(np.array([g]), float(speed), none).lift[0])

    heights = np.empty(loads.size)
    for i, load in enumerate(loads):
        if not lift(hi) < load < lift(lo):
            raise TrimError(
                f"unit {i}: a load of {load:.0f} N is not carried between gaps {lo * 1e3:g} and {hi * 1e3:g} mm "
                f"at {speed:g} m/s (lift {lift(lo):.0f} .. {lift(hi):.0f} N); change the speed, load or magnets"
            )
        heights[i] = brentq(lambda g, load=load: lift(g) - load, lo, hi, xtol=1e-12, rtol=1e-14)
    return heights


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
