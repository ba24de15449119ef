"""Vehicle models as linear multibody structures with magnet units attached.

A vehicle is described by its generalised coordinates q (n,), displacements from trim,
with a constant mass matrix M and the linear springs and dampers of its suspension
(K0, C0, n x n), which include any guidance wheels. Magnet units see the vehicle through
constant maps: each unit's height above the smooth track plate is h = h_trim + Pz q, its
velocity relative to its damping plates u = Pr qdot, its lateral displacement y = Py q.
Unit forces (n_units,) map back to generalised forces through the transposes. Guidance
wheels (if any) are lateral springs to the track at the longitudinal position of a unit,
so they see that unit's lateral irregularity. This is python-control's f(t, x, u, params)
with the magnet forces and the track as the inputs u.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pmeds_ros.physics.arrays import FloatArray, IntArray


@dataclass(frozen=True)
class MeasuringPoint:
    """A point whose motion the ride metrics evaluate: rows (n,) mapping q to its
    vertical (m, + up) and lateral (m, + left) displacement."""

    vertical: FloatArray
    lateral: FloatArray


@dataclass(frozen=True)
class GuidanceWheels:
    """Lateral spring-dampers from bodies to the track (seed: guidance wheels per bogie)."""

    lateral_map: FloatArray  # (n_wheels, n): lateral displacement of each wheel's contact point
    stiffness: FloatArray  # N/m, (n_wheels,)
    damping: FloatArray  # N s/m, (n_wheels,)
    unit: IntArray  # (n_wheels,): the unit whose track lateral irregularity the wheel sees


def no_wheels(n_dof: int) -> GuidanceWheels:
    return GuidanceWheels(np.zeros((0, n_dof)), np.zeros(0), np.zeros(0), np.zeros(0, dtype=int))


@dataclass(frozen=True)
class RigidBody:
    """A rigid body of the vehicle as it is shown (`interface.scene`): a box at `centre`
    at trim, moving with q through `motion`."""

    name: str
    centre: FloatArray  # m, (3,): x along the vehicle (+ forward), y (+ left), z above the track plate
    size: FloatArray  # m, (3,): the box shown, along x, y, z (display only; the seed gives no shapes)
    motion: FloatArray  # (6, n): displacement of the centre (m; x, y, z) and rotation (rad; roll, pitch, yaw) per q


def moving_body(
    name: str, n_dof: int, centre: tuple[float, float, float], size: tuple[float, float, float], dofs: dict[int, int]
) -> RigidBody:
    """A `RigidBody` whose motion component c (0-5: x, y, z, roll, pitch, yaw) is q[dofs[c]]."""
    motion = np.zeros((6, n_dof))
    for component, dof in dofs.items():
        motion[component, dof] = 1.0
    return RigidBody(name, np.array(centre, dtype=float), np.array(size, dtype=float), motion)


@dataclass(frozen=True)
class Vehicle:
    """Linear structure of a vehicle and how its magnet units attach to it."""

    dof_names: tuple[str, ...]  # names of q entries; units m or rad
    unit_names: tuple[str, ...]
    unit_positions: FloatArray  # m, x of each unit along the vehicle (+ forward), (n_units,)
    mass: FloatArray  # M, kg or kg m^2, (n, n)
    stiffness: FloatArray  # K0 of the suspension and guidance, N/m, (n, n)
    damping: FloatArray  # C0 of the suspension and guidance, N s/m, (n, n)
    height_map: FloatArray  # Pz, (n_units, n)
    relative_map: FloatArray  # Pr: velocity of each magnet relative to its damping plates, (n_units, n)
    lateral_map: FloatArray  # Py, (n_units, n)
    trim_heights: FloatArray  # m, height of each magnet face above the smooth track plate at trim
    trim_lift: FloatArray  # N, lift of each unit at trim (balances the static loads)
    has_damping_plates: bool
    measuring_points: dict[str, MeasuringPoint]
    unit_lateral_positions: FloatArray  # m, y of each unit, + left, (n_units,)
    wheels: GuidanceWheels | None = None  # None: no guidance wheels
    bodies: tuple[RigidBody, ...] = ()  # the bodies above the magnet units, as shown

    @functools.cached_property
    def guidance(self) -> GuidanceWheels:
        return self.wheels if self.wheels is not None else no_wheels(self.n_dof)

    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    @property
    def n_units(self) -> int:
        return len(self.unit_names)


@dataclass(frozen=True)
class Kinematics:
    """Where the magnet units are: each shape (n_units,)."""

    height: FloatArray  # m, magnet face above the smooth track plate
    vertical_velocity: FloatArray  # m/s
    lateral: FloatArray  # m
    lateral_velocity: FloatArray  # m/s
    relative_velocity: FloatArray  # m/s, magnet relative to its damping plates


def unit_kinematics(vehicle: Vehicle, q: FloatArray, qd: FloatArray) -> Kinematics:
    """Unit kinematics from generalised coordinates q and velocities qd, (n,)."""
    return Kinematics(
        height=vehicle.trim_heights + vehicle.height_map @ q,
        vertical_velocity=vehicle.height_map @ qd,
        lateral=vehicle.lateral_map @ q,
        lateral_velocity=vehicle.lateral_map @ qd,
        relative_velocity=vehicle.relative_map @ qd,
    )
