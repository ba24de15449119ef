"""The full PMEDS car of seed Section 4.2 and Table 5: one 27 m car body on 8 bogies,
each bogie carrying 6 magnet units (front, middle, rear x left, right on the 2700 mm
gauge), joined by secondary spring-dampers; guidance wheels hold each bogie laterally.

Car body and bogies are rigid with heave, sway, roll, pitch and yaw (forward speed is
constant, so surge is not a degree of freedom). In the damped design each magnet unit
moves vertically relative to its bogie on its elastic element plus the end-field damping
plates fixed to the bogie; in the original design the units are fixed to their bogies.
Small rotations: a point r (m, from a body's centre of gravity) moves by
d = t + omega x r with t = (0, sway, heave) and omega = (roll, pitch, yaw), REP 103.
Gravity stiffness (the P-delta effect of preloaded springs under rotation) is left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables
from pmeds_ros.physics.vehicles.trim import static_unit_loads, trim_height
from pmeds_ros.physics.vehicles.vehicle import (
    Direction,
    GuidanceWheels,
    MeasuringPoint,
    Part,
    Place,
    PointRole,
    RigidBody,
    Vehicle,
    moving_body,
)

RIGID_DOFS = ("heave", "sway", "roll", "pitch", "yaw")
UNIT_SLOTS = (("f", 0), ("m", 1), ("r", 2))  # front, middle, rear on a bogie
SIDES = (("l", 1.0), ("r", -1.0))  # left (+y), right (-y)
BOTH: tuple[Direction, ...] = ("vertical", "lateral")  # what every measuring point of the car measures


@dataclass(frozen=True)
class BodySpec:
    """A rigid body's inertia about its centre of gravity."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    mass: Annotated[float, Gt(0)]  # kg
    roll_inertia: Annotated[float, Gt(0)]  # kg m^2, about x
    pitch_inertia: Annotated[float, Gt(0)]  # kg m^2, about y
    yaw_inertia: Annotated[float, Gt(0)]  # kg m^2, about z
    cg_height: float  # m above the track plate's top


@dataclass(frozen=True)
class SpringDamper:
    """Stiffness and damping in the three directions of one suspension stage."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    longitudinal_stiffness: Annotated[float, Ge(0)]  # N/m
    lateral_stiffness: Annotated[float, Ge(0)]  # N/m
    vertical_stiffness: Annotated[float, Ge(0)]  # N/m
    longitudinal_damping: Annotated[float, Ge(0)]  # N s/m
    lateral_damping: Annotated[float, Ge(0)]  # N s/m
    vertical_damping: Annotated[float, Ge(0)]  # N s/m


@dataclass(frozen=True)
class SecondarySpec:
    """Secondary suspension of one bogie: the Table 5 values are per bogie and are shared
    equally by four points at (+-longitudinal_span/2, +-lateral_span/2, height)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    per_bogie: SpringDamper
    longitudinal_span: Annotated[float, Gt(0)] = 1.0  # m (seed Table 5)
    lateral_span: Annotated[float, Gt(0)] = 2.0  # m (seed silent)
    height: float = 0.7  # m above the track plate (seed silent)


@dataclass(frozen=True)
class UnitSpec:
    """Magnet units on each bogie."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    mass: Annotated[float, Gt(0)] = 47.0  # kg (seed Table 5)
    spring_stiffness: Annotated[float, Gt(0)] = 800e3  # N/m, elastic element (seed Table 5)
    positions: tuple[float, float, float] = (0.9, 0.0, -0.9)  # m, front, middle, rear from the bogie centre
    gauge: Annotated[float, Gt(0)] = 2.7  # m between left and right units (seed Sec. 2)


@dataclass(frozen=True)
class GuidanceSpec:
    """Guidance wheels: one lateral spring-damper to the track beam at the front and at
    the rear unit position of every bogie (seed: 'auxiliary guidance wheels')."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    stiffness: Annotated[float, Ge(0)] = 1.0e6  # N/m per wheel position
    damping: Annotated[float, Ge(0)] = 5.0e3  # N s/m per wheel position
    height: float = 0.2  # m above the track plate


@dataclass(frozen=True)
class CarSpec:
    """Seed Table 5 with the choices where it is silent (config/vehicle.yaml says why)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    body: BodySpec
    bogie: BodySpec
    secondary: SecondarySpec
    model: Literal["car"] = "car"
    damped: bool = True  # False: the original design, units fixed to their bogies
    load: Literal["empty", "rated", "overload"] = "rated"
    payload_change: dict[str, float] = field(
        default_factory=lambda: {"empty": -8000.0, "rated": 0.0, "overload": 4000.0}
    )  # kg added to the body mass (and its inertias in proportion) per load case
    n_bogies: Annotated[int, Ge(1)] = 8
    bogie_spacing: Annotated[float, Gt(0)] = 3.0  # m between bogie centres
    units: UnitSpec = field(default_factory=UnitSpec)
    guidance: GuidanceSpec = field(default_factory=GuidanceSpec)
    floor_height: float = 1.2  # m above the track plate: where car-body metrics are taken
    body_points: tuple[float, ...] = (10.5, 0.0, -10.5)  # m along the body: front, centre, rear

    def __post_init__(self) -> None:
        if set(self.payload_change) != {"empty", "rated", "overload"}:
            raise ValueError("payload_change must give empty, rated and overload (kg)")
        if self.body.mass + self.payload_change[self.load] <= 0.0:
            raise ValueError(f"load {self.load}: body mass plus payload must stay positive")

    def bogie_positions(self) -> FloatArray:
        """x of each bogie centre, m, front (No. 1) first."""
        return (0.5 * (self.n_bogies - 1) - np.arange(self.n_bogies)) * self.bogie_spacing


def point_jacobian(r: tuple[float, float, float]) -> FloatArray:
    """(3, 5): displacement (dx, dy, dz) of point r (m, from the CG) per (heave, sway,
    roll, pitch, yaw) of its rigid body."""
    rx, ry, rz = r
    return np.array(
        [
            [0.0, 0.0, 0.0, rz, -ry],
            [0.0, 1.0, -rz, 0.0, rx],
            [1.0, 0.0, ry, -rx, 0.0],
        ]
    )


class _Assembly:
    """Matrices of a structure being built, and the rows that map q to points."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.mass = np.zeros((n, n))
        self.stiffness = np.zeros((n, n))
        self.damping = np.zeros((n, n))

    def point(self, body: int, r: tuple[float, float, float]) -> FloatArray:
        """(3, n): displacement of point r of rigid body `body` (its first DOF index)."""
        rows = np.zeros((3, self.n))
        rows[:, body : body + 5] = point_jacobian(r)
        return rows

    def spring(self, relative: FloatArray, stiffness: FloatArray, damping: FloatArray) -> None:
        """Spring-dampers on the relative displacement rows (d, n), per-row k, c (d,)."""
        self.stiffness += relative.T @ (stiffness[:, None] * relative)
        self.damping += relative.T @ (damping[:, None] * relative)


def build_car(spec: CarSpec, tables: ForceTables, speed: float) -> Vehicle:
    """The car as a `Vehicle`, trimmed so that the lift carries the static loads at `speed` m/s."""
    body_spec, bogie_spec, sec, units = spec.body, spec.bogie, spec.secondary, spec.units
    scale = 1.0 + spec.payload_change[spec.load] / body_spec.mass
    nb, n_units = spec.n_bogies, 6 * spec.n_bogies
    damped = spec.damped
    n = 5 + 5 * nb + (n_units if damped else 0)
    asm = _Assembly(n)
    names = [f"body_{d}" for d in RIGID_DOFS]
    names += [f"bogie{b + 1}_{d}" for b in range(nb) for d in RIGID_DOFS]
    unit_names = [f"b{b + 1}_{slot}{side}" for b in range(nb) for slot, _ in UNIT_SLOTS for side, _ in SIDES]
    if damped:
        names += [f"{u}_heave" for u in unit_names]

    def rigid_mass(first: int, b: BodySpec, factor: float) -> None:
        m = b.mass * factor
        diag = [m, m, b.roll_inertia * factor, b.pitch_inertia * factor, b.yaw_inertia * factor]
        asm.mass[first : first + 5, first : first + 5] += np.diag(diag)

    rigid_mass(0, body_spec, scale)
    gravity = np.zeros(n)  # generalised gravity force, N
    gravity[0] = -body_spec.mass * scale * STANDARD_GRAVITY
    x_bogie = spec.bogie_positions()
    per_point = sec.per_bogie
    k_sec = np.array([per_point.longitudinal_stiffness, per_point.lateral_stiffness, per_point.vertical_stiffness])
    c_sec = np.array([per_point.longitudinal_damping, per_point.lateral_damping, per_point.vertical_damping])
    pz, pr, py = np.zeros((n_units, n)), np.zeros((n_units, n)), np.zeros((n_units, n))
    unit_x, unit_y = np.zeros(n_units), np.zeros(n_units)
    wheel_rows, wheel_units = [], []
    points: dict[str, MeasuringPoint] = {}
    for b in range(nb):
        first = 5 + 5 * b
        xb = float(x_bogie[b])
        rigid_mass(first, bogie_spec, 1.0)
        gravity[first] -= bogie_spec.mass * STANDARD_GRAVITY
        for sx in (0.5, -0.5):
            for sy in (0.5, -0.5):
                x, y, z = xb + sx * sec.longitudinal_span, sy * sec.lateral_span, sec.height
                rel = asm.point(0, (x, y, z - body_spec.cg_height)) - asm.point(
                    first, (x - xb, y, z - bogie_spec.cg_height)
                )
                asm.spring(rel, k_sec / 4.0, c_sec / 4.0)
        for slot, i in UNIT_SLOTS:
            xu = units.positions[i]
            for side, sign in SIDES:
                u = 6 * b + 2 * i + (0 if side == "l" else 1)
                yu = sign * 0.5 * units.gauge
                unit_x[u], unit_y[u] = xb + xu, yu
                at_bogie = asm.point(first, (xu, yu, -bogie_spec.cg_height))  # the magnet centre on the bogie
                py[u] = at_bogie[1]
                asm.mass += units.mass * np.outer(py[u], py[u])
                if damped:
                    dof = 5 + 5 * nb + u
                    pz[u, dof] = 1.0
                    pr[u] = pz[u] - at_bogie[2]
                    asm.mass[dof, dof] += units.mass
                    asm.spring(pr[u : u + 1], np.array([units.spring_stiffness]), np.zeros(1))
                    gravity[dof] -= units.mass * STANDARD_GRAVITY
                else:
                    pz[u] = at_bogie[2]
                    asm.mass += units.mass * np.outer(pz[u], pz[u])
                    gravity += pz[u] * (-units.mass * STANDARD_GRAVITY)
                if slot != "m" and side == "l":
                    wheel_rows.append(asm.point(first, (xu, 0.0, spec.guidance.height - bogie_spec.cg_height))[1])
                    wheel_units.append(u)
        centre = asm.point(first, (0.0, 0.0, 0.0))
        points[f"bogie{b + 1}"] = MeasuringPoint(
            centre[2], centre[1], PointRole(Part.BOGIE, xb, bogie=b + 1, directions=BOTH)
        )
    places: tuple[Place, ...] = ("front", "centre", "rear")
    for label, x in zip(places, spec.body_points, strict=False):
        p = asm.point(0, (x, 0.0, spec.floor_height - body_spec.cg_height))
        points[f"body_{label}"] = MeasuringPoint(p[2], p[1], PointRole(Part.CAR_BODY, x, place=label, directions=BOTH))
    wheels = GuidanceWheels(
        lateral_map=np.array(wheel_rows),
        stiffness=np.full(len(wheel_rows), spec.guidance.stiffness),
        damping=np.full(len(wheel_rows), spec.guidance.damping),
        unit=np.array(wheel_units, dtype=int),
    )
    wheel_k = wheels.lateral_map.T @ (wheels.stiffness[:, None] * wheels.lateral_map)
    wheel_c = wheels.lateral_map.T @ (wheels.damping[:, None] * wheels.lateral_map)
    for u in range(n_units):
        role = PointRole(
            Part.MAGNET_UNIT, float(unit_x[u]), float(unit_y[u]), bogie=u // 6 + 1, unit=u, directions=BOTH
        )
        points[unit_names[u]] = MeasuringPoint(pz[u], py[u], role)
    stiffness = asm.stiffness + wheel_k
    loads = static_unit_loads(tables, speed, stiffness, pz, gravity)
    rigid = {1: 1, 2: 0, 3: 2, 4: 3, 5: 4}  # y, z, roll, pitch, yaw <- RIGID_DOFS (heave, sway, roll, pitch, yaw)
    length = spec.n_bogies * spec.bogie_spacing + 1.0  # m, shown (the seed gives no body shape)
    bodies: list[RigidBody] = [
        moving_body("body", n, (0.0, 0.0, body_spec.cg_height), (length, 3.7, 2.4), {c: d for c, d in rigid.items()})
    ]
    for b in range(nb):
        bodies.append(
            moving_body(
                f"bogie{b + 1}",
                n,
                (float(x_bogie[b]), 0.0, bogie_spec.cg_height),
                (spec.bogie_spacing - 0.4, units.gauge + 0.3, 0.4),
                {c: 5 + 5 * b + d for c, d in rigid.items()},
            )
        )
    return Vehicle(
        dof_names=tuple(names),
        unit_names=tuple(unit_names),
        unit_positions=unit_x,
        mass=asm.mass,
        stiffness=stiffness,
        damping=asm.damping + wheel_c,
        height_map=pz,
        relative_map=pr,
        lateral_map=py,
        trim_heights=trim_height(tables, speed, loads),
        trim_lift=loads,
        has_damping_plates=damped and tables.has_damping,
        measuring_points=points,
        unit_lateral_positions=unit_y,
        wheels=wheels,
        bodies=tuple(bodies),
    )
