"""One magnet unit's share of the car (seed Table 5): the unit, its share of a bogie and
its share of the car body on its share of the secondary suspension, in heave.

The seed's single-unit rig (Sec. 4.1: 47 kg under 1400 kg on the 800 kN/m element) has no
secondary suspension, so its body mode is damped only by the lift's own heave damping
(damping ratio 0.004). In the car each unit carries 1/48 of the body through 1/6 of its
bogie's secondary spring-damper, which damps that mode; this model is that share.

Damped design: body - secondary - bogie share - elastic element + plates - magnet unit
(the plates are fixed to the bogie). Original design: the unit fixed to the bogie.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables
from pmeds_ros.physics.vehicles.trim import trim_height
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint, Part, PointRole, RigidBody, Vehicle, moving_body


@dataclass(frozen=True)
class UnitShareSpec:
    """Defaults: seed Table 5 divided among the 48 units (8 bogies of 6)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    model: Literal["unit_share"] = "unit_share"
    body_mass: Annotated[float, Gt(0)] = 54000.0 / 48  # kg, the car body's share
    bogie_mass: Annotated[float, Gt(0)] = 1010.0 / 6  # kg, the bogie's share
    magnet_mass: Annotated[float, Gt(0)] = 47.0  # kg
    spring_stiffness: Annotated[float, Gt(0)] = 800e3  # N/m, the unit's elastic element
    secondary_stiffness: Annotated[float, Ge(0)] = 450e3 / 6  # N/m, the share of a bogie's vertical secondary
    secondary_damping: Annotated[float, Ge(0)] = 80e3 / 6  # N s/m, likewise
    damped: bool = True  # False: the unit fixed to its bogie (no elastic element, no plates)


BODY = PointRole(Part.CAR_BODY, place="centre")  # the body share: vertical only, like every point here
BOGIE = PointRole(Part.BOGIE)  # one bogie share: no bogie number
MAGNET = PointRole(Part.MAGNET_UNIT, unit=0)


def shown_bodies(n_dof: int, trim_height: float) -> tuple[RigidBody, ...]:
    """The body share (q[0]) and the bogie share (q[1]) as boxes above the unit (display only)."""
    return (
        moving_body("body", n_dof, (0.0, 0.0, trim_height + 1.6), (1.5, 1.0, 1.2), {2: 0}),
        moving_body("bogie", n_dof, (0.0, 0.0, trim_height + 0.35), (0.8, 0.6, 0.3), {2: 1}),
    )


def build_unit_share(spec: UnitShareSpec, tables: ForceTables, speed: float) -> Vehicle:
    """The share as a `Vehicle`, trimmed so that the lift carries all three masses at `speed` m/s."""
    weight = (spec.body_mass + spec.bogie_mass + spec.magnet_mass) * STANDARD_GRAVITY
    height = trim_height(tables, speed, np.array([weight]))
    ks, cs = spec.secondary_stiffness, spec.secondary_damping
    secondary_k = np.array([[ks, -ks], [-ks, ks]])
    secondary_c = np.array([[cs, -cs], [-cs, cs]])
    if spec.damped:
        k = spec.spring_stiffness
        stiffness = np.zeros((3, 3))
        stiffness[:2, :2] = secondary_k
        stiffness[1:, 1:] += np.array([[k, -k], [-k, k]])
        damping = np.zeros((3, 3))
        damping[:2, :2] = secondary_c
        return Vehicle(
            dof_names=("body_z", "bogie_z", "magnet_z"),
            unit_names=("unit",),
            unit_positions=np.zeros(1),
            mass=np.diag([spec.body_mass, spec.bogie_mass, spec.magnet_mass]),
            stiffness=stiffness,
            damping=damping,
            height_map=np.array([[0.0, 0.0, 1.0]]),
            relative_map=np.array([[0.0, -1.0, 1.0]]),
            lateral_map=np.zeros((1, 3)),
            trim_heights=height,
            trim_lift=np.array([weight]),
            has_damping_plates=tables.has_damping,
            unit_lateral_positions=np.zeros(1),
            measuring_points={
                "body": MeasuringPoint(np.array([1.0, 0.0, 0.0]), np.zeros(3), BODY),
                "bogie": MeasuringPoint(np.array([0.0, 1.0, 0.0]), np.zeros(3), BOGIE),
                "magnet": MeasuringPoint(np.array([0.0, 0.0, 1.0]), np.zeros(3), MAGNET),
            },
            bodies=shown_bodies(3, float(height[0])),
        )
    return Vehicle(
        dof_names=("body_z", "bogie_z"),
        unit_names=("unit",),
        unit_positions=np.zeros(1),
        mass=np.diag([spec.body_mass, spec.bogie_mass + spec.magnet_mass]),
        stiffness=secondary_k,
        damping=secondary_c,
        height_map=np.array([[0.0, 1.0]]),
        relative_map=np.zeros((1, 2)),
        lateral_map=np.zeros((1, 2)),
        trim_heights=height,
        trim_lift=np.array([weight]),
        has_damping_plates=False,
        unit_lateral_positions=np.zeros(1),
        measuring_points={
            "body": MeasuringPoint(np.array([1.0, 0.0]), np.zeros(2), BODY),
            "bogie": MeasuringPoint(np.array([0.0, 1.0]), np.zeros(2), BOGIE),
            "magnet": MeasuringPoint(np.array([0.0, 1.0]), np.zeros(2), MAGNET),
        },
        bodies=shown_bodies(2, float(height[0])),
    )
