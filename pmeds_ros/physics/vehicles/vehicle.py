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
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Literal

import numpy as np

from pmeds_ros.physics.arrays import FloatArray, IntArray


class Part(StrEnum):
    """What a measuring point is on."""

    CAR_BODY = "car body"  # the car body (or the equivalent body of a small rig)
    BOGIE = "bogie"  # a bogie (or a unit's share of one)
    MAGNET_UNIT = "magnet unit"


Place = Literal["front", "centre", "rear"]  # where along the car body
Direction = Literal["vertical", "lateral"]


@dataclass(frozen=True)
class PointRole:
    """What a measuring point is: the vehicle model says it, consumers select by it
    (`select_points`), never by the point's name."""

    part: Part
    x: float = 0.0  # m along the vehicle from its centre, + forward
    y: float = 0.0  # m across it, + left
    place: Place | None = None  # car-body points: where along the car body; None elsewhere
    bogie: int | None = None  # the bogie (1 = front) it is on or under, where there are several
    unit: int | None = None  # magnet-unit points: the index into `Vehicle.unit_names`
    directions: tuple[Direction, ...] = ("vertical",)  # the displacements it measures (lateral: `lateral` is not 0)


@dataclass(frozen=True)
class MeasuringPoint:
    """A point whose motion the ride metrics evaluate: rows (n,) mapping q to its
    vertical (m, + up) and lateral (m, + left) displacement, and what it is."""

    vertical: FloatArray
    lateral: FloatArray
    role: PointRole


def select_points(
    points: Mapping[str, MeasuringPoint],
    part: Part,
    place: Place | None = None,
    bogies: Collection[int] | None = None,
) -> list[str]:
    """The names of the points on `part` (in the vehicle's order), optionally only those
    at `place` or on the bogies numbered in `bogies` (points without a bogie number pass)."""
    return [
        name
        for name, p in points.items()
        if p.role.part == part
        and (place is None or p.role.place == place)
        and (bogies is None or p.role.bogie is None or p.role.bogie in bogies)
    ]


def spread(numbers: Sequence[int]) -> tuple[int, ...]:
    """The first, the middle and the last of `numbers` (sorted, without repeats): the bogies
    shown one by one (1, 4, 8 of the car's 8)."""
    ordered = sorted(set(numbers))
    if not ordered:
        return ()
    return tuple(sorted({ordered[0], ordered[(len(ordered) - 1) // 2], ordered[-1]}))


def shown_bogies(points: Mapping[str, MeasuringPoint]) -> list[str]:
    """The bogie points shown one by one: those of `spread` (bogie1, bogie4, bogie8 of the
    car), or every bogie point without a number (the unit share's one bogie)."""
    numbers = [p.role.bogie for p in points.values() if p.role.part == Part.BOGIE and p.role.bogie is not None]
    return select_points(points, Part.BOGIE, bogies=spread(numbers))


def shown_units(points: Mapping[str, MeasuringPoint]) -> list[str]:
    """The magnet-unit points shown one by one: the front-left unit of each bogie of
    `spread` (b1_fl, b4_fl, b8_fl of the car), or every unit of a vehicle without bogie numbers."""
    units = select_points(points, Part.MAGNET_UNIT)
    numbered = [u for u in units if points[u].role.bogie is not None]
    if not numbered:
        return units
    out = []
    for bogie in spread([points[u].role.bogie or 0 for u in numbered]):
        on = [u for u in numbered if points[u].role.bogie == bogie]
        out.append(max(on, key=lambda u: (points[u].role.x, points[u].role.y)))
    return out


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
