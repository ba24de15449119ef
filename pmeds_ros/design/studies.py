"""The design studies as data: each returns a `Study` of curves or a map.

Conditions follow the seed: the magnet studies (Figs 3-5) use Table 2 (damping plate
10 mm, gap 5 mm, 5 m/s, 3.8e7 S/m); the plate studies (Figs 6-8) Table 3; the
conductivity, temperature and gap studies (Figs 9-13) the recommended 6 mm plate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from scipy.optimize import minimize_scalar

from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.conductor import COPPER, MATERIALS, Plate
from pmeds_ros.physics.electromagnetics.end_damping import DampingPlates, damping_coefficient, end_nodes
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.heave_dynamics import heave_nodes, plate_heave_damping_limit
from pmeds_ros.physics.electromagnetics.levitation import track_forces
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.electromagnetics.plate_forces import SpectralNodes, plate_force_map, plate_forces
from pmeds_ros.physics.electromagnetics.sway_dynamics import plate_sway_damping_limit

T = TypeVar("T")

TABLE2_PLATES = DampingPlates(thickness=0.010, gap=0.005, material="aluminium")  # seed Table 2
TABLE2_SPEED = 5.0  # m/s
RECOMMENDED_THICKNESS = 0.006  # m, seed Sec. 3


@dataclass
class Study:
    """One figure's data. Curves: x (n,) and series name -> y (n,). Maps: x (nx,),
    y (ny,) and z (ny, nx), with an optional curve `best` (nx,) drawn over the map."""

    name: str
    title: str
    x_label: str
    y_label: str
    x: FloatArray
    series: dict[str, FloatArray] = field(default_factory=dict)
    y: FloatArray | None = None
    z: FloatArray | None = None
    z_label: str = ""
    best: FloatArray | None = None
    findings: list[str] = field(default_factory=list)
    bands: list[tuple[float, str]] = field(default_factory=list)


Progress = Callable[[Iterable[T], str], Iterable[T]]


def _no_progress(items: Iterable[T], label: str) -> Iterable[T]:
    return items


class DesignStudies:
    """The studies for one base configuration; `progress(items, label)` wraps long loops."""

    def __init__(self, model: Electromagnetics, progress: Progress[Any] = _no_progress):
        self.model = model
        self.progress = progress
        self.grid = model.spectral

    # ---- helpers -------------------------------------------------------------------------
    def damping_force(self, array: HalbachArray, plates: DampingPlates, speeds: FloatArray) -> FloatArray:
        """Damping force magnitude, N, at relative speeds (m/s), shape (nv,)."""
        nodes = end_nodes(array, plates.gap, plates.end_signs(), self.grid)
        force: FloatArray = plate_force_map(nodes, plates.plate(), np.array([plates.gap]), speeds)["resistance"][0]
        return force

    def force_rows(
        self, nodes: SpectralNodes, plates: list[Plate], gap: float, speeds: FloatArray, label: str
    ) -> FloatArray:
        """Damping force magnitude (N) for each plate over relative speeds, (n_plates, nv)."""
        rows = [
            plate_force_map(nodes, p, np.array([gap]), speeds)["resistance"][0] for p in self.progress(plates, label)
        ]
        return np.array(rows)

    def lift(self, array: HalbachArray) -> float:
        """Lift at the design point (gap, speed, track plate), N."""
        m = self.model
        return track_forces(array, m.track.plate(), m.design_gap, m.design_speed, grid=self.grid).lift

    def _array(self, **changes: Any) -> HalbachArray:
        return dataclasses.replace(self.model.array, **changes)

    # ---- Section 2.2 / issue: block count --------------------------------------------------
    def block_count(self, counts: Iterable[int] = range(3, 17)) -> Study:
        m = self.model
        n = np.array(list(counts), dtype=float)
        capacity = np.array(
            [self.lift(self._array(n_blocks=int(k))) / STANDARD_GRAVITY for k in self.progress(n, "block count")]
        )
        mass = np.array([self._array(n_blocks=int(k)).volume * m.magnet_density for k in n])
        enough = n[capacity >= m.design_load]
        study = Study(
            "block_count",
            "Capacity per array at the design point",
            "blocks per array",
            "capacity (kg)",
            n,
            {"capacity (kg)": capacity, "magnet mass (kg)": mass},
            bands=[(m.design_load, f"seed design load {m.design_load:g} kg")],
        )
        smallest = int(enough[0]) if enough.size else None
        study.findings.append(
            f"capacity at {m.design_gap * 1e3:g} mm, {m.design_speed * 3.6:.0f} km/h, "
            f"{m.track.thickness * 1e3:g} mm {m.track.material}: "
            + ", ".join(f"{int(k)}: {c:.0f} kg" for k, c in zip(n, capacity, strict=True))
        )
        study.findings.append(
            f"smallest block count reaching {m.design_load:g} kg: {smallest}; configured: {m.array.n_blocks}"
        )
        return study

    # ---- Figs 3-5: magnet dimensions --------------------------------------------------------
    def magnet_dimensions(self) -> list[Study]:
        speed = np.array([TABLE2_SPEED])
        thickness = np.arange(0.010, 0.1001, 0.010)
        length = np.arange(0.010, 0.1001, 0.010)
        width = np.arange(0.100, 0.2401, 0.020)
        f_thick = np.array(
            [
                self.damping_force(self._array(thickness=d), TABLE2_PLATES, speed)[0]
                for d in self.progress(thickness, "Fig 3a thickness")
            ]
        )
        by_length: dict[str, FloatArray] = {}
        for d in (0.040, 0.070, 0.100):
            by_length[f"thickness {d * 1e3:.0f} mm"] = np.array(
                [
                    self.damping_force(self._array(block_length=l, thickness=d), TABLE2_PLATES, speed)[0]
                    for l in self.progress(length, f"Fig 3b length, d={d * 1e3:.0f} mm")
                ]
            )
        f_width = np.array(
            [
                self.damping_force(self._array(width=w), TABLE2_PLATES, speed)[0]
                for w in self.progress(width, "Fig 3c width")
            ]
        )
        fig3a = Study(
            "fig03a_thickness",
            "Damping force vs magnet thickness (Table 2)",
            "magnet thickness (mm)",
            "damping force (N)",
            thickness * 1e3,
            {"model": f_thick},
        )
        fig3b = Study(
            "fig03b_length",
            "Damping force vs block length (Table 2)",
            "block length (mm)",
            "damping force (N)",
            length * 1e3,
            by_length,
        )
        fig3c = Study(
            "fig03c_width",
            "Damping force vs magnet width (Table 2)",
            "magnet width (mm)",
            "damping force (N)",
            width * 1e3,
            {"model": f_width},
        )
        for name, curve in by_length.items():
            fig3b.findings.append(
                f"{name}: damping force peaks at block length {length[np.argmax(curve)] * 1e3:.0f} mm"
            )
        fig3a.findings.append(
            f"damping force rises with thickness: {f_thick[0]:.0f} N at 10 mm to {f_thick[-1]:.0f} N at 100 mm"
        )
        fig3c.findings.append(
            f"damping force rises with width: {f_width[0]:.0f} N at 100 mm to {f_width[-1]:.0f} N at 240 mm"
        )

        # Figs 4-5: thickness x width, with the lift at the design point for the load constraint
        tw = np.arange(0.010, 0.1001, 0.010)
        ww = np.arange(0.100, 0.2401, 0.020)
        fc = np.zeros((tw.size, ww.size))
        fl = np.zeros_like(fc)
        for i, d in enumerate(self.progress(tw, "Figs 4-5 thickness x width")):
            for j, w in enumerate(ww):
                a = self._array(thickness=d, width=w)
                fc[i, j] = self.damping_force(a, TABLE2_PLATES, speed)[0]
                fl[i, j] = self.lift(a)
        fig4 = Study(
            "fig04_thickness_width",
            "Damping force over magnet thickness and width",
            "magnet width (mm)",
            "magnet thickness (mm)",
            ww * 1e3,
            y=tw * 1e3,
            z=fc,
            z_label="damping force (N)",
        )
        rc = fl / fc
        load = self.model.design_load * STANDARD_GRAVITY
        feasible = fl >= load
        rc_masked = np.where(feasible, rc, np.nan)
        fig5 = Study(
            "fig05_rc",
            "Levitation-to-damping ratio Rc = Fl/Fc (blank: lift below the design load)",
            "magnet width (mm)",
            "magnet thickness (mm)",
            ww * 1e3,
            y=tw * 1e3,
            z=rc_masked,
            z_label="Rc",
        )
        if feasible.any():
            i, j = (int(v) for v in np.unravel_index(np.nanargmin(rc_masked), rc.shape))
            fig5.findings.append(
                f"minimum Rc = {rc[i, j]:.2f} at width {ww[j] * 1e3:.0f} mm, thickness {tw[i] * 1e3:.0f} mm "
                f"(lift {fl[i, j] / STANDARD_GRAVITY:.0f} kg, damping {fc[i, j]:.0f} N); seed: 240 x 70 mm"
            )
        else:
            fig5.findings.append("no width x thickness in the range meets the design load with this block count")
        return [fig3a, fig3b, fig3c, fig4, fig5]

    # ---- Figs 6-8: speed and plate thickness ------------------------------------------------
    def plate_thickness(self) -> list[Study]:
        array = self.model.array
        speeds = np.arange(0.0, 15.01, 0.5)
        f10 = self.damping_force(array, TABLE2_PLATES, speeds)
        f6 = self.damping_force(array, dataclasses.replace(TABLE2_PLATES, thickness=RECOMMENDED_THICKNESS), speeds)
        fig6 = Study(
            "fig06_speed",
            "Damping force vs vertical speed (gap 5 mm, Al)",
            "relative vertical speed (m/s)",
            "damping force (N)",
            speeds,
            {"plate 10 mm": f10, "plate 6 mm": f6},
        )
        fig6.findings.append(
            f"10 mm plate: force rises to {f10.max():.0f} N at {speeds[np.argmax(f10)]:.1f} m/s, "
            f"then falls to {f10[-1]:.0f} N at 15 m/s"
        )

        thick = np.arange(0.002, 0.0401, 0.002)
        vmap = np.arange(0.0, 15.01, 1.0)
        nodes = end_nodes(array, TABLE2_PLATES.gap, TABLE2_PLATES.end_signs(), self.grid)
        sigma = TABLE2_PLATES.plate().conductivity
        fmap = self.force_rows(
            nodes,
            [Plate(thickness=t, conductivity=sigma) for t in thick],
            TABLE2_PLATES.gap,
            vmap,
            "Figs 7-8 thickness x speed",
        )  # (nt, nv)
        i5 = int(np.argmin(np.abs(vmap - 5.0)))
        fig7 = Study(
            "fig07_thickness_5ms",
            "Damping force vs plate thickness at 5 m/s",
            "plate thickness (mm)",
            "damping force (N)",
            thick * 1e3,
            {"5 m/s": fmap[:, i5]},
        )
        best_grid = thick[np.argmax(fmap[:, 1:], axis=0)]
        fig8 = Study(
            "fig08_thickness_speed",
            "Damping force over plate thickness and speed; best thickness per speed",
            "relative vertical speed (m/s)",
            "plate thickness (mm)",
            vmap,
            y=thick * 1e3,
            z=fmap,
            z_label="damping force (N)",
            best=np.concatenate([[np.nan], best_grid * 1e3]),
        )
        fig7.findings.append(
            f"optimum on the 2 mm grid at 5 m/s: {thick[np.argmax(fmap[:, i5])] * 1e3:.0f} mm (seed: 8 mm)"
        )
        for v in (1.0, 3.0, 5.0, 10.0):
            t_opt, inside = self.best_thickness(v)
            where = "" if inside else " (beyond the seed's 2-40 mm range; monotonic within it)"
            fig8.findings.append(f"best plate thickness at {v:g} m/s: {t_opt * 1e3:.1f} mm{where}")
        # robust choice: the thickness whose force, relative to the best at each speed, is highest on average
        relative = fmap[:, 1:] / fmap[:, 1:].max(axis=0)
        robust = thick[np.argmax(relative.mean(axis=1))]
        fig8.findings.append(
            f"thickness with the highest mean of F/F_best over 1-15 m/s: {robust * 1e3:.0f} mm (seed recommends 6 mm)"
        )
        return [fig6, fig7, fig8]

    def best_thickness(self, speed: float, upper: float = 0.100) -> tuple[float, bool]:
        """Plate thickness (m) that maximises the damping force at `speed` m/s (Table 3
        conditions), searched on (1 mm, upper); and whether it lies within 2-40 mm."""
        array = self.model.array
        nodes = end_nodes(array, TABLE2_PLATES.gap, TABLE2_PLATES.end_signs(), self.grid)
        sigma = TABLE2_PLATES.plate().conductivity

        def negative_force(t: float) -> float:
            return -plate_forces(nodes, Plate(thickness=t, conductivity=sigma), TABLE2_PLATES.gap, speed)[1]

        # the force can have more than one local maximum in thickness: grid first, then refine
        coarse = np.arange(0.001, upper + 1e-9, 0.001)
        values = [negative_force(float(t)) for t in coarse]
        k = int(np.argmin(values))
        lo, hi = coarse[max(k - 1, 0)], coarse[min(k + 1, coarse.size - 1)]
        res = minimize_scalar(negative_force, bounds=(lo, hi), method="bounded", options={"xatol": 1e-5})
        t_opt = float(res.x)
        return t_opt, 0.002 <= t_opt <= 0.040

    # ---- Figs 9-11: conductivity and temperature ---------------------------------------------
    def conductivity(self) -> list[Study]:
        array = self.model.array
        plates = dataclasses.replace(TABLE2_PLATES, thickness=RECOMMENDED_THICKNESS)
        nodes = end_nodes(array, plates.gap, plates.end_signs(), self.grid)
        sigmas = np.linspace(0.5e7, 10e7, 39)
        vmap = np.arange(0.0, 15.01, 1.0)
        fmap = self.force_rows(
            nodes,
            [Plate(thickness=plates.thickness, conductivity=c) for c in sigmas],
            plates.gap,
            vmap,
            "Figs 9-10 conductivity x speed",
        )  # (n_sigma, nv)
        i5 = int(np.argmin(np.abs(vmap - 5.0)))
        fig9 = Study(
            "fig09_conductivity_5ms",
            "Damping force vs conductivity at 5 m/s (6 mm plate)",
            "conductivity (1e7 S/m)",
            "damping force (N)",
            sigmas / 1e7,
            {"5 m/s": fmap[:, i5]},
        )
        fig9.findings.append(
            f"optimum conductivity at 5 m/s: {sigmas[np.argmax(fmap[:, i5])] / 1e7:.2f}e7 S/m "
            f"(Al 3.8e7, Cu 5.8e7); force range over 0.5-10e7 S/m: {fmap[:, i5].min():.0f}-{fmap[:, i5].max():.0f} N"
        )
        fig10 = Study(
            "fig10_conductivity_speed",
            "Damping force over conductivity and speed (6 mm plate)",
            "relative vertical speed (m/s)",
            "conductivity (1e7 S/m)",
            vmap,
            y=sigmas / 1e7,
            z=fmap,
            z_label="damping force (N)",
        )
        temps = np.arange(20.0, 120.01, 10.0)
        series: dict[str, FloatArray] = {}
        for speed in (1.0, 5.0):
            for name in ("aluminium", "copper"):
                material = MATERIALS[name]
                series[f"{name}, {speed:g} m/s"] = np.array(
                    [
                        plate_forces(
                            nodes,
                            Plate(thickness=plates.thickness, conductivity=material.conductivity(t)),
                            plates.gap,
                            speed,
                        )[1]
                        for t in temps
                    ]
                )
        fig11 = Study(
            "fig11_temperature",
            "Damping force vs plate temperature (6 mm plate)",
            "temperature (degC)",
            "damping force (N)",
            temps,
            series,
        )
        for key, curve in series.items():
            fig11.findings.append(
                f"{key}: {curve[0]:.0f} N at 20 degC -> {curve[-1]:.0f} N at 120 degC "
                f"({(curve[-1] / curve[0] - 1) * 100:+.1f} %)"
            )
        fig11.findings.append(
            f"copper's temperature coefficient {COPPER.temperature_coefficient} 1/K; aluminium 0.0043 1/K"
        )
        return [fig9, fig10, fig11]

    # ---- Figs 12-13: gap ----------------------------------------------------------------------
    def gap(self) -> list[Study]:
        array = self.model.array
        plates = dataclasses.replace(TABLE2_PLATES, thickness=RECOMMENDED_THICKNESS)
        gaps = np.arange(0.002, 0.0201, 0.001)
        vmap = np.arange(0.0, 15.01, 1.0)
        nodes = end_nodes(array, float(gaps.min()), plates.end_signs(), self.grid)
        fmap = np.zeros((gaps.size, vmap.size))
        for j, v in enumerate(self.progress(vmap, "Figs 12-13 gap x speed")):
            fmap[:, j] = plate_force_map(nodes, plates.plate(), gaps, np.array([v]))["resistance"][:, 0]
        i5 = int(np.argmin(np.abs(vmap - 5.0)))
        fig12 = Study(
            "fig12_gap_5ms",
            "Damping force vs plate gap at 5 m/s (6 mm plate)",
            "plate gap (mm)",
            "damping force (N)",
            gaps * 1e3,
            {"5 m/s": fmap[:, i5]},
        )
        fig12.findings.append(
            f"at 5 m/s: {fmap[0, i5]:.0f} N at 2 mm, {fmap[3, i5]:.0f} N at 5 mm, {fmap[-1, i5]:.0f} N at 20 mm"
        )
        fig13 = Study(
            "fig13_gap_speed",
            "Damping force over plate gap and speed (6 mm plate)",
            "relative vertical speed (m/s)",
            "plate gap (mm)",
            vmap,
            y=gaps * 1e3,
            z=fmap,
            z_label="damping force (N)",
        )
        return [fig12, fig13]

    # ---- the levitation's response to heave and sway (not figures of the paper) -----------
    def heave_damping(self) -> Study:
        """The lift's heave damping coefficient c_L (N s/m, omega -> 0, `heave_dynamics`) of
        the magnet unit over the track plate against speed, at the design gap and two others."""
        return self._damping_against_speed(
            "heave_damping_vs_speed",
            "Heave damping of the lift against speed (negative: it feeds heave motion)",
            "heave damping coefficient c_L (N s/m)",
            "c_L",
            lambda nodes, plate, gaps, speeds: plate_heave_damping_limit(nodes, plate, gaps, speeds)[0],
        )

    def sway_damping(self) -> Study:
        """The lateral force's sway damping coefficient c_Y (N s/m, omega -> 0,
        `sway_dynamics`; the tabulated lateral damping), as `heave_damping`."""
        return self._damping_against_speed(
            "sway_damping_vs_speed",
            "Sway damping of the lateral force against speed (negative: it feeds sway motion)",
            "sway damping coefficient c_Y (N s/m)",
            "c_Y",
            plate_sway_damping_limit,
        )

    def _damping_against_speed(
        self,
        name: str,
        title: str,
        label: str,
        symbol: str,
        coefficient: Callable[[SpectralNodes, Plate, FloatArray, FloatArray], FloatArray],
    ) -> Study:
        """`coefficient(nodes, plate, gaps, speeds)` (N s/m, shape (ng, nv)) against speed at
        the design gap, 15 and 20 mm, on the graded nodes of the motion response."""
        m = self.model
        gaps = np.array([m.design_gap, 0.015, 0.020])
        speeds = np.concatenate([np.linspace(0.5, 20.0, 40), np.linspace(21.0, 150.0, 44)])
        values = coefficient(heave_nodes(m.array, float(gaps.min()), self.grid), m.track.plate(), gaps, speeds)
        study = Study(
            name, title, "speed (m/s)", label, speeds, {f"gap {g * 1e3:g} mm": values[i] for i, g in enumerate(gaps)}
        )
        c = values[0]
        crossing = speeds[int(np.argmax(c < 0.0))] if np.any(c < 0.0) else float("nan")
        at = {v: float(np.interp(v, speeds, c)) for v in (5.0, 50.0, 80.0, 110.0)}
        study.findings.append(
            f"at the design gap ({m.design_gap * 1e3:g} mm): {symbol} = "
            + ", ".join(f"{value:.4g} N s/m at {v:g} m/s" for v, value in at.items())
            + f"; it turns negative near {crossing:.1f} m/s and stays negative above"
        )
        return study

    # ---- the key numbers ---------------------------------------------------------------------
    def key_numbers(self) -> list[str]:
        m = self.model
        f = track_forces(m.array, m.track.plate(), m.design_gap, m.design_speed, grid=self.grid)
        lines = [
            f"default unit ({m.array.n_blocks} blocks) at {m.design_gap * 1e3:g} mm and {m.design_speed:.1f} m/s: "
            f"lift {f.lift:.0f} N ({f.lift / STANDARD_GRAVITY:.0f} kg), drag {f.drag:.0f} N, "
            f"lift/drag {f.lift / f.drag:.2f}"
        ]
        if m.damping_plates is not None:
            c = damping_coefficient(m.array, m.damping_plates, self.grid)
            p = m.damping_plates
            lines.append(
                f"small-speed damping coefficient, {p.thickness * 1e3:g} mm {p.material} plates at {p.gap * 1e3:g} mm "
                f"({p.ends} ends): {c:.0f} N s/m"
            )
        c10 = damping_coefficient(m.array, TABLE2_PLATES, self.grid)
        lines.append(f"small-speed damping coefficient, Table 2 plates (10 mm Al, 5 mm gap): {c10:.0f} N s/m")
        return lines

    def all(self) -> list[Study]:
        return [
            self.block_count(),
            *self.magnet_dimensions(),
            *self.plate_thickness(),
            *self.conductivity(),
            *self.gap(),
        ]
