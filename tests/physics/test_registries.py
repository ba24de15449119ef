"""Extension points: a new vehicle model and a new track spectrum are one definition plus
one registration each, and then work from a scenario file like the built-in ones."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import pytest
import yaml
from annotated_types import Gt

from pmeds_ros.config import CONFIG_DIR, ConfigError, load_scenario
from pmeds_ros.physics.arrays import FloatArray
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import ForceTables, load_tables
from pmeds_ros.physics.simulation.block_step import build_rig
from pmeds_ros.physics.simulation.monolithic import simulate
from pmeds_ros.physics.track import spectra
from pmeds_ros.physics.track.irregularity import random_profile
from pmeds_ros.physics.vehicles import registry
from pmeds_ros.physics.vehicles.linear_model import modes
from pmeds_ros.physics.vehicles.trim import trim_height
from pmeds_ros.physics.vehicles.vehicle import MeasuringPoint, Part, PointRole, Vehicle


@dataclass(frozen=True)
class RigidMassSpec:
    """A test model: one rigid mass levitated by one magnet unit (no spring, no plates)."""

    __pydantic_config__: ClassVar[dict[str, Any]] = {"extra": "forbid"}

    model: Literal["rigid_mass"] = "rigid_mass"
    mass: Annotated[float, Gt(0)] = 1000.0  # kg
    damped: bool = False


def build_rigid_mass(spec: RigidMassSpec, tables: ForceTables, speed: float) -> Vehicle:
    weight = spec.mass * STANDARD_GRAVITY
    return Vehicle(
        dof_names=("z",),
        unit_names=("unit",),
        unit_positions=np.zeros(1),
        mass=np.array([[spec.mass]]),
        stiffness=np.zeros((1, 1)),
        damping=np.zeros((1, 1)),
        height_map=np.ones((1, 1)),
        relative_map=np.zeros((1, 1)),
        lateral_map=np.zeros((1, 1)),
        trim_heights=trim_height(tables, speed, np.array([weight])),
        trim_lift=np.array([weight]),
        has_damping_plates=False,
        unit_lateral_positions=np.zeros(1),
        measuring_points={"mass": MeasuringPoint(np.ones(1), np.zeros(1), PointRole(Part.CAR_BODY, place="centre"))},
    )


BAND = (2.0, 50.0)  # m, the test spectrum's wavelength band
LEVEL = 1e-7  # m^2/(rad/m), the test spectrum's flat density


def flat_vertical() -> spectra.Psd:
    def psd(omega: FloatArray) -> FloatArray:
        return np.full_like(np.asarray(omega, dtype=float), LEVEL)

    return psd


@pytest.fixture(scope="module")
def registered() -> Iterator[None]:
    registry.register_vehicle("rigid_mass", RigidMassSpec, build_rigid_mass)
    spectra.register_psd("test_flat_vertical", flat_vertical)
    yield
    del registry.MODELS["rigid_mass"], spectra.PSDS["test_flat_vertical"]


def scenario_file(tmp_path: Path, vertical: str) -> Path:
    data = {
        "run": {"duration": 2.0, "speed": 60.0, "coupling_steps": 1},
        "vehicle": {"model": "rigid_mass", "mass": 1200.0},
        "track": {"vertical": vertical, "wavelength_min": BAND[0], "wavelength_max": BAND[1]},
        "electromagnetics": str(CONFIG_DIR / "electromagnetics.yaml"),
    }
    path = tmp_path / "rigid.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_registered_vehicle_model_runs_from_a_scenario_file(registered: None, tmp_path: Path) -> None:
    scenario, _ = load_scenario(scenario_file(tmp_path, "none"))
    assert isinstance(scenario.vehicle, RigidMassSpec) and scenario.vehicle.mass == 1200.0
    tables = load_tables(scenario.electromagnetics)
    s = build_rig(scenario, tables)
    # one mass on the levitation stiffness: f = sqrt(-dL/dg / m) / 2 pi, from the tables directly
    k = -float(tables.evaluate(s.vehicle.trim_heights, 60.0, np.zeros(1)).lift_dgap[0])
    (mode,) = modes(s.model)
    assert mode.frequency == pytest.approx(np.sqrt(k / 1200.0) / (2 * np.pi), rel=1e-9)
    result = simulate(scenario, tables)  # over a smooth track the trim is an equilibrium
    assert np.max(np.abs(result.position)) < 1e-9


def test_a_registered_spectrum_is_used_by_name(registered: None, tmp_path: Path) -> None:
    scenario, _ = load_scenario(scenario_file(tmp_path, "test_flat_vertical"))
    assert scenario.track.vertical == "test_flat_vertical"
    # a flat one-sided PSD over the band: variance = LEVEL * (2 pi / lambda_min - 2 pi / lambda_max)
    z = random_profile(spectra.psd("test_flat_vertical"), 200_000.0, 0.05, BAND, 2)
    expected = LEVEL * (2 * np.pi / BAND[0] - 2 * np.pi / BAND[1])
    assert float(np.var(z)) == pytest.approx(expected, rel=0.05)
    result = simulate(scenario, load_tables(scenario.electromagnetics))
    assert np.std(result.position[:, 0]) > 1e-5  # the profile reaches the vehicle


def test_unknown_names_are_configuration_errors(registered: None, tmp_path: Path) -> None:
    path = scenario_file(tmp_path, "no_such_vertical")
    with pytest.raises(ConfigError, match=r"track\.vertical: unknown PSD 'no_such_vertical'; registered: "):
        load_scenario(path)
    with pytest.raises(ConfigError, match="unknown vehicle model 'maglev9'; registered: single_unit, car"):
        load_scenario(scenario_file(tmp_path, "none"), ["vehicle.model=maglev9"])
    with pytest.raises(ValueError, match="registered already"):
        spectra.register_psd("test_flat_vertical", flat_vertical)
