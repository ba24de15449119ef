"""The single magnet-unit rig of seed Section 4.1 and Table 4: one magnet unit under an
equivalent body, joined by the load-bearing spring and the end-field damping plates (the
damped design), or with the magnet fixed to the body (the original design)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from annotated_types import Gt

from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables
from pmeds_ros.physics.vehicles.trim import trim_height
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint, Part, PointRole, Vehicle, moving_body


@dataclass(frozen=True)
class SingleUnitSpec:
    """Seed Table 4 (masses) and Table 5 (the 800 kN/m elastic element)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    model: Literal["single_unit"] = "single_unit"
    body_mass: Annotated[float, Gt(0)] = 1400.0  # kg, equivalent vehicle mass
    magnet_mass: Annotated[float, Gt(0)] = 47.0  # kg
    spring_stiffness: Annotated[float, Gt(0)] = 800e3  # N/m, load-bearing spring
    damped: bool = True  # False: magnet fixed to the body (no spring, no damping plates)


BODY_BOX = (1.0, 0.6, 0.5)  # m, the body as shown (the seed's rig has no shape)
BODY = PointRole(Part.CAR_BODY, place="centre")  # the equivalent body: vertical only
MAGNET = PointRole(Part.MAGNET_UNIT, unit=0)


def build_single_unit(spec: SingleUnitSpec, tables: ForceTables, speed: float) -> Vehicle:
    """The rig as a `Vehicle`, trimmed so that the lift carries both masses at `speed` m/s."""
    weight = (spec.body_mass + spec.magnet_mass) * STANDARD_GRAVITY
    height = trim_height(tables, speed, np.array([weight]))
    if spec.damped:
        mass = np.diag([spec.body_mass, spec.magnet_mass])
        k = spec.spring_stiffness
        stiffness = np.array([[k, -k], [-k, k]])
        return Vehicle(
            dof_names=("body_z", "magnet_z"),
            unit_names=("unit",),
            unit_positions=np.zeros(1),
            mass=mass,
            stiffness=stiffness,
            damping=np.zeros((2, 2)),
            height_map=np.array([[0.0, 1.0]]),
            relative_map=np.array([[-1.0, 1.0]]),
            lateral_map=np.zeros((1, 2)),
            trim_heights=height,
            trim_lift=np.array([weight]),
            has_damping_plates=tables.has_damping,
            unit_lateral_positions=np.zeros(1),
            measuring_points={
                "body": MeasuringPoint(np.array([1.0, 0.0]), np.zeros(2), BODY),
                "magnet": MeasuringPoint(np.array([0.0, 1.0]), np.zeros(2), MAGNET),
            },
            bodies=(moving_body("body", 2, (0.0, 0.0, float(height[0]) + 0.4), BODY_BOX, {2: 0}),),
        )
    return Vehicle(
        dof_names=("body_z",),
        unit_names=("unit",),
        unit_positions=np.zeros(1),
        mass=np.array([[spec.body_mass + spec.magnet_mass]]),
        stiffness=np.zeros((1, 1)),
        damping=np.zeros((1, 1)),
        height_map=np.array([[1.0]]),
        relative_map=np.zeros((1, 1)),
        lateral_map=np.zeros((1, 1)),
        trim_heights=height,
        trim_lift=np.array([weight]),
        has_damping_plates=False,
        unit_lateral_positions=np.zeros(1),
        measuring_points={
            "body": MeasuringPoint(np.ones(1), np.zeros(1), BODY),
            "magnet": MeasuringPoint(np.ones(1), np.zeros(1), MAGNET),
        },
        bodies=(moving_body("body", 1, (0.0, 0.0, float(height[0]) + 0.4), BODY_BOX, {2: 0}),),
    )
