"""The end-field damping force on a design grid, computed on a Dask cluster: plate
thickness x plate gap x relative speed x plate temperature (the conductivity, seed Fig. 11),
one task per (thickness, temperature) plate, each the whole (gap x speed) map of that
plate from the force model alone (no graph). Then the seed's Figs 11-13 on the finer grid.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numpy as np
from annotated_types import Gt, MinLen
from distributed import Client

from pmeds_ros.design.studies import RECOMMENDED_THICKNESS, TABLE2_PLATES, Study
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.conductor import MATERIALS, Plate
from pmeds_ros.physics.electromagnetics.end_damping import end_nodes
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.plate_forces import plate_force_map
from pmeds_ros.physics.electromagnetics.spectral import SpectralGrid


@dataclass(frozen=True)
class GridSpec:
    """The design grid (config/design_grid.yaml); both plates of the Table 2 arrangement."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    thicknesses: Annotated[list[Annotated[float, Gt(0)]], MinLen(1)]  # m
    gaps: Annotated[list[Annotated[float, Gt(0)]], MinLen(1)]  # m
    speeds: Annotated[list[float], MinLen(1)]  # m/s, relative vertical speed
    temperatures: Annotated[list[float], MinLen(1)]  # degC
    material: str = "aluminium"

    def __post_init__(self) -> None:
        if self.material not in MATERIALS:
            raise ValueError(f"material must be one of {sorted(MATERIALS)}, got {self.material!r}")


@dataclass(frozen=True)
class DampingGrid:
    """force[i, j, k, l]: damping force (N, opposing the relative motion) at thickness i,
    gap j, speed k, temperature l; conductivities[l] in S/m."""

    spec: GridSpec
    conductivities: FloatArray  # (nl,)
    force: FloatArray  # (nt, ng, nv, nl)


def plate_map(
    array: HalbachArray, thickness: float, conductivity: float, gaps: FloatArray, speeds: FloatArray, grid: SpectralGrid
) -> FloatArray:
    """The damping force (N) of one plate over (gap, speed), shape (ng, nv): the task."""
    plates = dataclasses.replace(TABLE2_PLATES, thickness=thickness)
    nodes = end_nodes(array, float(np.min(gaps)), plates.end_signs(), grid)
    plate = Plate(thickness=thickness, conductivity=conductivity)
    force: FloatArray = plate_force_map(nodes, plate, np.asarray(gaps), np.asarray(speeds))["resistance"]
    return force


def damping_grid(array: HalbachArray, spec: GridSpec, client: Client, grid: SpectralGrid) -> DampingGrid:
    """Every plate of the grid as a future on `client`'s cluster, gathered into one array."""
    material = MATERIALS[spec.material]
    sigmas = np.array([material.conductivity(t) for t in spec.temperatures])
    gaps, speeds = np.array(spec.gaps), np.array(spec.speeds)
    futures = {
        (i, l): client.submit(plate_map, array, t, float(s), gaps, speeds, grid, pure=False)
        for i, t in enumerate(spec.thicknesses)
        for l, s in enumerate(sigmas)
    }
    force = np.zeros((len(spec.thicknesses), gaps.size, speeds.size, sigmas.size))
    for (i, l), future in futures.items():
        force[i, :, :, l] = future.result()
    return DampingGrid(spec, sigmas, force)


def _nearest(values: list[float], target: float) -> int:
    return int(np.argmin(np.abs(np.asarray(values) - target)))


def grid_figures(result: DampingGrid) -> list[Study]:
    """Figs 11-13 of the seed from the grid (nearest grid points to the seed's settings:
    6 mm plate, 5 mm gap, 20 degC, 1 and 5 m/s), and the optimum thickness per speed."""
    s = result.spec
    it, jg, l20 = _nearest(s.thicknesses, RECOMMENDED_THICKNESS), _nearest(s.gaps, 0.005), _nearest(s.temperatures, 20)
    k1, k5 = _nearest(s.speeds, 1.0), _nearest(s.speeds, 5.0)
    f = result.force
    plate = f"{s.thicknesses[it] * 1e3:g} mm {s.material} plate"
    fig11 = Study(
        "grid_fig11_temperature",
        f"Damping force vs plate temperature ({plate}, {s.gaps[jg] * 1e3:g} mm gap), design grid",
        "temperature (degC)",
        "damping force (N)",
        np.array(s.temperatures),
        {f"{s.speeds[k]:g} m/s": f[it, jg, k, :] for k in (k1, k5)},
    )
    fig12 = Study(
        "grid_fig12_gap",
        f"Damping force vs plate gap at {s.speeds[k5]:g} m/s, {s.temperatures[l20]:g} degC, per thickness",
        "plate gap (mm)",
        "damping force (N)",
        np.array(s.gaps) * 1e3,
        {f"{t * 1e3:g} mm": f[i, :, k5, l20] for i, t in enumerate(s.thicknesses)},
    )
    fig13 = Study(
        "grid_fig13_gap_speed",
        f"Damping force over plate gap and speed ({plate}, {s.temperatures[l20]:g} degC), design grid",
        "relative vertical speed (m/s)",
        "plate gap (mm)",
        np.array(s.speeds),
        y=np.array(s.gaps) * 1e3,
        z=f[it, :, :, l20],
        z_label="damping force (N)",
    )
    moving = [k for k, v in enumerate(s.speeds) if v > 0.0]  # at rest every plate gives nothing
    strongest = [(np.array(s.thicknesses)[np.argmax(f[:, jg, k, l20])] * 1e3, s.speeds[k]) for k in moving]
    fig13.findings.append(
        f"{f.size} grid points ({len(s.thicknesses)} x {len(s.gaps)} x {len(s.speeds)} x {len(s.temperatures)})"
        + (
            f"; at {s.gaps[jg] * 1e3:g} mm and {s.temperatures[l20]:g} degC the strongest plate is "
            + ", ".join(f"{b:g} mm at {v:g} m/s" for b, v in strongest[:: max(1, len(strongest) // 5)])
            if strongest
            else ""
        )
    )
    return [fig11, fig12, fig13]
