"""The electromagnetic model of one magnet unit, as configured (config/electromagnetics.yaml)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal

from annotated_types import Ge, Gt

from pmeds_ros.physics.constants import REFERENCE_TEMPERATURE
from pmeds_ros.physics.electromagnetics.conductor import MATERIALS, Plate
from pmeds_ros.physics.electromagnetics.end_damping import DampingPlates
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid


@dataclass(frozen=True)
class TrackPlate:
    """The conducting track plate under the arrays (seed Table 1)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    thickness: Annotated[float, Gt(0)]  # m
    material: Literal["aluminium", "copper"]
    temperature: Annotated[float, Gt(-200)] = REFERENCE_TEMPERATURE  # degC

    def plate(self) -> Plate:
        return Plate(thickness=self.thickness, conductivity=MATERIALS[self.material].conductivity(self.temperature))


@dataclass(frozen=True)
class TableGrid:
    """Where the force tables are built: uniform grids in gap and speed."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    gap_min: Annotated[float, Gt(0)] = 0.003  # m
    gap_max: Annotated[float, Gt(0)] = 0.045  # m
    n_gaps: Annotated[int, Ge(4)] = 43
    speed_max: Annotated[float, Gt(0)] = 150.0  # m/s, forward speed
    n_speeds: Annotated[int, Ge(4)] = 91
    # m/s; speed nodes are uniform in asinh(v / speed_scale): dense at low speed, where
    # lift and drag change fastest (on the scale of the plate's 2 / (mu0 sigma b))
    speed_scale: Annotated[float, Gt(0)] = 4.0
    relative_speed_max: Annotated[float, Gt(0)] = 15.0  # m/s, magnet relative to the damping plates
    n_relative_speeds: Annotated[int, Ge(4)] = 151


@dataclass(frozen=True)
class Electromagnetics:
    """Everything that sets the forces on one magnet unit."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    array: HalbachArray
    track: TrackPlate
    damping_plates: DampingPlates | None  # None: no damping plates (the original design)
    design_load: Annotated[float, Gt(0)]  # kg per array at the design point (seed: 2000 kg)
    design_gap: Annotated[float, Gt(0)]  # m (seed: 10 mm)
    design_speed: Annotated[float, Gt(0)]  # m/s (seed: 70 km/h)
    magnet_density: Annotated[float, Gt(0)]  # kg/m^3, for the block-count cross-check
    spectral: SpectralGrid = field(default_factory=SpectralGrid)
    tables: TableGrid = field(default_factory=TableGrid)
