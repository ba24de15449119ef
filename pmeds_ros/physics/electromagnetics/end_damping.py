"""End-field damping: eddy-current force between the array's end faces and the damping
plates beside them (seed Section 3, Fig. 1b).

Each longitudinal end face of the array (x = +-L/2) faces a plate parallel to it at
`gap`, fixed to the bogie. When the magnet moves vertically relative to the bogie at
relative speed u, each plate moves at -u in the magnet's frame, within its own plane,
under the end field; the force along z is the same moving-plate problem as the track's
drag (`plate_forces`), with the end field's spectrum over (ky, kz) on the plate.

Model limits, stated: each plate is infinite in its plane (the seed's plates are 200 mm
wide against a 240 mm array, so this overestimates somewhat); the field of the eddy
currents in the track plate and the other plate are neglected at the end faces.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from annotated_types import Ge, Gt

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.constants import REFERENCE_TEMPERATURE
from pmeds_ros.physics.electromagnetics.conductor import MATERIALS, Plate
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray, end_face_spectrum
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, plate_force_map, plate_forces
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid, full_line_nodes, half_line_nodes

DEFAULT_GRID = SpectralGrid()


@dataclass(frozen=True)
class DampingPlates:
    """The damping plates beside the array's end faces (seed Tables 2-3; 6 mm recommended)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    thickness: Annotated[float, Gt(0)]  # m, normal to the plate (along x)
    gap: Annotated[float, Gt(0)]  # m, end face to plate surface
    material: Literal["aluminium", "copper"]
    temperature: Annotated[float, Ge(-100), Gt(-200)] = REFERENCE_TEMPERATURE  # degC
    ends: Literal["both", "front", "rear"] = "both"  # which end faces have a plate

    def plate(self) -> Plate:
        """The conducting plate at this temperature."""
        return Plate(thickness=self.thickness, conductivity=MATERIALS[self.material].conductivity(self.temperature))

    def end_signs(self) -> tuple[int, ...]:
        return {"both": (1, -1), "front": (1,), "rear": (-1,)}[self.ends]


def end_nodes(
    array: HalbachArray, min_gap: float, ends: tuple[int, ...] = (1, -1), grid: SpectralGrid = DEFAULT_GRID
) -> SpectralNodes:
    """Quadrature nodes over (ky >= 0, kz) for plates at gaps >= min_gap (m); the power
    is the sum over the plated ends of |B_normal|^2 on the end-face planes."""
    if min_gap <= 0.0:
        raise ValueError(f"gap must be positive, got {min_gap} m")
    k_max = grid.cutoff / min_gap
    ky, wy = half_line_nodes(k_max, array.width, grid)
    kz, wz = full_line_nodes(k_max, array.thickness, grid)
    power = sum(np.abs(end_face_spectrum(array, ky, kz, end)) ** 2 for end in ends)
    kyy, kzz = np.meshgrid(ky, kz, indexing="ij")
    s = np.hypot(kyy, kzz)
    keep = s <= k_max
    weight = 2.0 * np.outer(wy, wz) * 2.0 / (4.0 * np.pi**2)  # ky < 0 by symmetry; 2 / (4 pi^2)
    return SpectralNodes(kzz[keep], kyy[keep], s[keep], weight[keep], np.asarray(power)[keep], symmetric_perp=True)


def end_damping_force(
    array: HalbachArray, plates: DampingPlates, relative_speed: float, grid: SpectralGrid = DEFAULT_GRID
) -> float:
    """Vertical force on the magnet from all its damping plates, N, for the magnet's
    vertical velocity relative to the plates `relative_speed` (m/s). Opposes it."""
    nodes = end_nodes(array, plates.gap, plates.end_signs(), grid)
    _, resistance, _ = plate_forces(nodes, plates.plate(), plates.gap, abs(relative_speed))
    return -float(np.sign(relative_speed)) * resistance


def end_damping_map(
    array: HalbachArray,
    plates: DampingPlates,
    speeds: FloatArray,
    gaps: FloatArray | None = None,
    grid: SpectralGrid = DEFAULT_GRID,
) -> dict[str, FloatArray]:
    """Damping force magnitude and its derivatives over (plate gap, relative speed).

    speeds: m/s, >= 0, shape (nv,). gaps: m, shape (ng,), default the plates' own gap.
    Returns arrays of shape (ng, nv): force (N, magnitude opposing the relative motion),
    force_dspeed (N s/m), force_dgap (N/m), and repulsion (N, normal to the plates).
    """
    gaps = np.array([plates.gap]) if gaps is None else np.asarray(gaps, dtype=float)
    nodes = end_nodes(array, float(gaps.min()), plates.end_signs(), grid)
    m = plate_force_map(nodes, plates.plate(), gaps, np.asarray(speeds, dtype=float))
    return {
        "force": m["resistance"],
        "force_dspeed": m["resistance_dspeed"],
        "force_dgap": m["resistance_dgap"],
        "repulsion": m["normal"],
    }


def damping_coefficient(array: HalbachArray, plates: DampingPlates, grid: SpectralGrid = DEFAULT_GRID) -> float:
    """Small-speed damping coefficient c = dF/du at u = 0, N s/m."""
    return float(end_damping_map(array, plates, np.array([0.0]), grid=grid)["force_dspeed"][0, 0])
