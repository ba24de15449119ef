"""Fast evaluation of the magnet-unit forces from tables built once from the model.

Track forces (and the lift's heave damping) are tabulated over (gap, forward speed) and
interpolated by bicubic Hermite
patches that use the model's exact derivatives at the nodes, so the interpolant and its
first derivatives are continuous; the speed axis is uniform in q = asinh(v / v_s), dense
at low speed; the end-field damping force is tabulated over relative
speed (odd in it) with cubic Hermite segments. Tables are cached on disk (`table_cache`),
keyed by a hash of every parameter and of the code that shapes them.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pmeds_ros.errors import RigError
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.electromagnetics.end_damping import end_damping_map
from pmeds_ros.physics.electromagnetics.heave_dynamics import heave_nodes, plate_heave_damping_limit
from pmeds_ros.physics.electromagnetics.levitation import track_force_map
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.electromagnetics.sway_dynamics import plate_sway_damping_limit

MODEL_VERSION = 4  # bump when the physics changes what a table holds
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [-3.0, 3.0, -2.0, -1.0], [2.0, -2.0, 1.0, 1.0]])
TRACK_CHANNELS = ("lift", "drag", "lateral_damping", "heave_damping")
_POWERS = np.arange(4.0)
_DPOWERS = np.arange(4.0)
_DEXP = np.array([0.0, 0.0, 1.0, 2.0])
CACHE_IO = "table_cache.py"  # how tables are stored, not what they hold: not in the key


class OutOfTableError(RigError):
    """An evaluation point lies outside the range a table was built for."""


def _check_range(name: str, x: FloatArray, lo: float, hi: float, unit: str) -> None:
    if x.size and (float(x.min()) < lo - 1e-12 or float(x.max()) > hi + 1e-12):
        raise OutOfTableError(f"{name} outside the force table [{lo:g}, {hi:g}] {unit}: got {x.min():g} .. {x.max():g}")


class HermiteTable2D:
    """Bicubic Hermite interpolation of several channels on a uniform grid.

    x: (nx,), y: (ny,) uniform node coordinates. f, fx, fy, fxy: (nx, ny, nc) values and
    derivatives at the nodes."""

    def __init__(self, x: FloatArray, y: FloatArray, f: FloatArray, fx: FloatArray, fy: FloatArray, fxy: FloatArray):
        self.x0, self.y0 = float(x[0]), float(y[0])
        self.x1, self.y1 = float(x[-1]), float(y[-1])
        self.hx, self.hy = float(x[1] - x[0]), float(y[1] - y[0])
        self.nx, self.ny = x.size, y.size
        hx, hy = self.hx, self.hy
        # corner matrix per cell and channel: rows (f0, f1, hx fx0, hx fx1) in x, same in y
        k = np.empty((self.nx - 1, self.ny - 1, f.shape[2], 4, 4))
        for a, (sx, dx) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
            for b, (sy, dy) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
                src = (f, fy, fx, fxy)[dx * 2 + dy]
                scale = (hx if dx else 1.0) * (hy if dy else 1.0)
                k[:, :, :, a, b] = scale * src[sx : self.nx - 1 + sx, sy : self.ny - 1 + sy, :]
        coef = np.einsum("ia,xycab,jb->xycij", _HERMITE, k, _HERMITE)
        self.coef = np.ascontiguousarray(coef.reshape(self.nx - 1, self.ny - 1, f.shape[2], 16))

    def __call__(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Values, d/dx and d/dy at points (x, y), each shape (n, nc)."""
        tx = (x - self.x0) / self.hx
        ty = (y - self.y0) / self.hy
        i = np.minimum(tx.astype(np.intp), self.nx - 2)
        j = np.minimum(ty.astype(np.intp), self.ny - 2)
        t = (tx - i)[:, None]
        u = (ty - j)[:, None]
        tp = t**_POWERS  # (n, 4): 1, t, t^2, t^3
        up = u**_POWERS
        dtp = _DPOWERS * t**_DEXP  # 0, 1, 2t, 3t^2
        dup = _DPOWERS * u**_DEXP
        basis = np.empty((x.size, 16, 3))
        basis[:, :, 0] = (tp[:, :, None] * up[:, None, :]).reshape(-1, 16)
        basis[:, :, 1] = (dtp[:, :, None] * up[:, None, :]).reshape(-1, 16)
        basis[:, :, 2] = (tp[:, :, None] * dup[:, None, :]).reshape(-1, 16)
        m = self.coef[i, j] @ basis  # (n, nc, 3)
        return m[..., 0], m[..., 1] / self.hx, m[..., 2] / self.hy

    def at_y(self, y: float, dy_scale: float = 1.0) -> HermiteTable1D:
        """The interpolant along x at fixed y: channels (values..., dy_scale * d/dy...), exact."""
        ty = (y - self.y0) / self.hy
        j = min(int(ty), self.ny - 2)
        u = ty - j
        c = self.coef[:, j].reshape(self.nx - 1, -1, 4, 4)  # (cells, nc, t power, u power)
        value = c @ (u**_POWERS)
        slope = c @ (_DPOWERS * u**_DEXP) * (dy_scale / self.hy)
        x = np.linspace(self.x0, self.x1, self.nx)
        return HermiteTable1D(x, coef=np.concatenate([value, slope], axis=1))


class HermiteTable1D:
    """Cubic Hermite interpolation of several channels on a uniform grid.

    x: (nx,) uniform nodes; f and fx: (nx, nc) values and derivatives at the nodes (or
    `coef` (nx - 1, nc, 4) power-basis coefficients per cell, in the cell's unit variable)."""

    def __init__(
        self, x: FloatArray, f: FloatArray | None = None, fx: FloatArray | None = None, coef: FloatArray | None = None
    ):
        self.x0, self.x1, self.h, self.n = float(x[0]), float(x[-1]), float(x[1] - x[0]), x.size
        if coef is None:
            assert f is not None and fx is not None
            k = np.stack([f[:-1], f[1:], self.h * fx[:-1], self.h * fx[1:]], -1)  # (nx-1, nc, 4)
            coef = k @ _HERMITE.T
        value = np.moveaxis(coef, 2, 1)  # (cells, power, nc)
        slope = np.zeros_like(value)
        slope[:, :3] = value[:, 1:] * np.array([1.0, 2.0, 3.0])[None, :, None] / self.h
        self.nc = value.shape[2]
        # values and slopes side by side: one Horner pass evaluates both
        self.coef = np.ascontiguousarray(np.concatenate([value, slope], axis=2))

    def __call__(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Values and d/dx at points x (n,), each shape (n, nc)."""
        tx = (x - self.x0) / self.h
        i = np.minimum(tx.astype(np.intp), self.n - 2)
        powers = ((tx - i)[:, None] ** _POWERS)[:, None, :]  # (n, 1, 4)
        # (n, 1, 4) @ (n, 4, 2 nc): one small batched product beats Horner's many array ops
        both = np.matmul(powers, self.coef.take(i, axis=0))[:, 0]
        return both[:, : self.nc], both[:, self.nc :]


@dataclass(slots=True)
class UnitForces:
    """Forces on n magnet units and their local derivatives, each shape (n,).

    lift: N, +z, at constant gap. drag: N, against the travel. lateral_damping: N s/m
    (lateral force is -lateral_damping * lateral velocity; the sway response of
    `sway_dynamics`, omega -> 0). heave_damping: N s/m, the lift's
    response to the gap's rate (`heave_dynamics`, omega -> 0): the lift is
    lift - heave_damping * gap rate; negative above a few m/s. damping: N, vertical force
    of the damping plates on the magnet (opposes the relative velocity; zeros without
    plates)."""

    lift: FloatArray
    lift_dgap: FloatArray  # N/m
    lift_dspeed: FloatArray  # N s/m
    drag: FloatArray
    drag_dgap: FloatArray  # N/m
    drag_dspeed: FloatArray  # N s/m
    lateral_damping: FloatArray
    heave_damping: FloatArray  # N s/m
    damping: FloatArray
    damping_drelative_speed: FloatArray  # N s/m, <= 0 near rest (minus the damping coefficient)


class ForceTables:
    """Track and damping tables for one `Electromagnetics` configuration."""

    def __init__(self, data: dict[str, FloatArray]):
        self.data = data
        self.gaps, self.speeds, self.relative_speeds = data["gaps"], data["speeds"], data["relative_speeds"]
        self.speed_scale = float(data["speed_scale"])
        self.speed_max = float(self.speeds[-1])
        q = np.arcsinh(self.speeds / self.speed_scale)
        jacobian = np.sqrt(self.speed_scale**2 + self.speeds**2)[None, :, None]  # dv/dq

        def stack(suffix: str) -> FloatArray:
            return np.stack([data[c + suffix] for c in TRACK_CHANNELS], -1)

        self.track = HermiteTable2D(
            self.gaps, q, stack(""), stack("_dgap"), stack("_dspeed") * jacobian, stack("_dgap_dspeed") * jacobian
        )
        self.has_damping = bool(data["has_damping"])
        # the vertical force on the magnet, -F(|u|) sign(u), tabulated over -u_max .. u_max
        # so that evaluation needs no abs or sign
        u = self.relative_speeds
        signed_u = np.concatenate([-u[:0:-1], u])
        signed_f = np.concatenate([data["damping"][:0:-1], -data["damping"]])
        signed_slope = -np.concatenate([data["damping_dspeed"][:0:-1], data["damping_dspeed"]])
        self.damping = HermiteTable1D(signed_u, signed_f[:, None], signed_slope[:, None])
        self._slice_speed = float("nan")
        self._slice = self.track.at_y(0.0)

    def evaluate(self, gaps: FloatArray, speeds: float | FloatArray, relative_speeds: FloatArray) -> UnitForces:
        """Forces for units at `gaps` (m), forward `speeds` (m/s; one float for all units
        is the fast path) and vertical speeds relative to their damping plates
        `relative_speeds` (m/s), each shape (n,)."""
        _check_range("gap", gaps, self.track.x0, self.track.x1, "m")
        if isinstance(speeds, float):
            if not 0.0 <= speeds <= self.speed_max:
                raise OutOfTableError(f"speed outside the force table [0, {self.speed_max:g}] m/s: {speeds:g}")
            if speeds != self._slice_speed:
                q = float(np.arcsinh(speeds / self.speed_scale))
                self._slice = self.track.at_y(q, 1.0 / float(np.hypot(self.speed_scale, speeds)))
                self._slice_speed = speeds
            both, dgap = self._slice(gaps)
            nc = len(TRACK_CHANNELS)
            value, dspeed, dgap = both[:, :nc], both[:, nc:], dgap[:, :nc]
        else:
            _check_range("speed", speeds, 0.0, self.speed_max, "m/s")
            value, dgap, dq = self.track(gaps, np.arcsinh(speeds / self.speed_scale))
            dspeed = dq / np.hypot(self.speed_scale, speeds)[:, None]
        if self.has_damping:
            _check_range("relative speed", relative_speeds, self.damping.x0, self.damping.x1, "m/s")
            force, slope = self.damping(relative_speeds)
            damping, ddamping = force[:, 0], slope[:, 0]
        else:
            damping = ddamping = np.zeros_like(gaps)
        return UnitForces(
            lift=value[:, 0],
            lift_dgap=dgap[:, 0],
            lift_dspeed=dspeed[:, 0],
            drag=value[:, 1],
            drag_dgap=dgap[:, 1],
            drag_dspeed=dspeed[:, 1],
            lateral_damping=value[:, 2],
            heave_damping=value[:, 3],
            damping=damping,
            damping_drelative_speed=ddamping,
        )


@functools.cache
def _source_hash() -> str:
    """Hash of the electromagnetics code but the cache's own I/O (`CACHE_IO`): a changed
    model never reads tables built by another."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        if path.name != CACHE_IO:
            digest.update(path.read_bytes())
    return digest.hexdigest()


def table_key(model: Electromagnetics) -> str:
    """Hash of everything that shapes the tables: the parameters and the code."""
    payload = json.dumps(
        {"version": MODEL_VERSION, "source": _source_hash(), "model": dataclasses.asdict(model)},
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


def build_tables(model: Electromagnetics, progress: Callable[[int, int], None] | None = None) -> dict[str, FloatArray]:
    """Compute the tables from the model (about a minute; a few hundred MB at most).
    `progress(done, total)` is called before the first step (done = 0) and after each:
    each block of speeds of the track forces, the heave damping, the sway damping, the end
    damping."""
    grid = model.tables
    gaps = np.linspace(grid.gap_min, grid.gap_max, grid.n_gaps)
    q = np.linspace(0.0, np.arcsinh(grid.speed_max / grid.speed_scale), grid.n_speeds)
    speeds = grid.speed_scale * np.sinh(q)
    speeds[-1] = grid.speed_max  # exact end point
    relative = np.linspace(0.0, grid.relative_speed_max, grid.n_relative_speeds)
    plate = model.track.plate()
    blocks = np.array_split(np.arange(speeds.size), max(1, speeds.size // 8))
    steps = len(blocks) + 3  # the track forces' blocks, the heave damping, the sway damping, the end damping
    if progress:
        progress(0, steps)
    parts: list[dict[str, FloatArray]] = []
    for n, block in enumerate(blocks):
        parts.append(track_force_map(model.array, plate, gaps, speeds[block], model.spectral))
        if progress:
            progress(n + 1, steps)
    data: dict[str, FloatArray] = {name: np.concatenate([p[name] for p in parts], axis=1) for name in parts[0]}
    nodes = heave_nodes(model.array, float(gaps.min()), model.spectral)
    data["heave_damping"], _ = plate_heave_damping_limit(nodes, plate, gaps, speeds)
    if progress:
        progress(len(blocks) + 1, steps)
    # on the graded nodes, like the heave damping: the uniform ones were 2 % off at 110 m/s
    data["lateral_damping"] = plate_sway_damping_limit(nodes, plate, gaps, speeds)
    if progress:
        progress(len(blocks) + 2, steps)
    del nodes  # 1.4 million nodes: not held through the end damping's map
    # the lateral and heave damping's derivatives: second-order differences (secondary channels)
    for channel in ("lateral_damping", "heave_damping"):
        data[channel + "_dgap"] = np.gradient(data[channel], gaps, axis=0)
        data[channel + "_dspeed"] = np.gradient(data[channel], speeds, axis=1)  # non-uniform ok
        data[channel + "_dgap_dspeed"] = np.gradient(data[channel + "_dgap"], speeds, axis=1)
    if model.damping_plates is not None:
        d = end_damping_map(model.array, model.damping_plates, relative, grid=model.spectral)
        data["damping"], data["damping_dspeed"] = d["force"][0], d["force_dspeed"][0]
    else:
        data["damping"] = data["damping_dspeed"] = np.zeros_like(relative)
    if progress:
        progress(steps, steps)
    data.update(
        gaps=gaps,
        speeds=speeds,
        speed_scale=np.array(grid.speed_scale),
        relative_speeds=relative,
        has_damping=np.array(model.damping_plates is not None),
    )
    return data


def load_tables(
    model: Electromagnetics,
    cache_dir: Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> ForceTables:
    """The tables for `model`, from the cache (`table_cache.load_tables`) when a usable
    file is there, else built and stored."""
    from pmeds_ros.physics.electromagnetics import table_cache

    return table_cache.load_tables(model, cache_dir, progress)
