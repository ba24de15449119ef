"""Vehicle models by name: `vehicle.model` in a scenario picks one.

A model is a frozen dataclass of its parameters (validated from YAML by pydantic; it has
`model: Literal[NAME]` and `damped: bool`) and a function that builds the trimmed
`Vehicle` from it. A new model is one module with both, plus one `register_vehicle` call
(the built-in ones register in `vehicles/__init__.py`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from pydantic import TypeAdapter

from pmeds_ros.physics.vehicles.vehicle import Vehicle

if TYPE_CHECKING:
    from pmeds_ros.physics.electromagnetics.force_tables import ForceTables


class VehicleSpec(Protocol):
    """What every vehicle model's parameters have."""

    @property
    def model(self) -> str: ...  # the registered name

    @property
    def damped(self) -> bool: ...  # False: the original design, magnets without damping plates


Builder = Callable[[Any, "ForceTables", float], Vehicle]  # (spec, tables, speed m/s) -> trimmed vehicle


@dataclass(frozen=True)
class VehicleModel:
    name: str
    spec: type[Any]
    build: Builder


MODELS: dict[str, VehicleModel] = {}


def register_vehicle(name: str, spec: type[Any], build: Builder) -> None:
    """Make the model `name` available to scenarios (`vehicle.model: NAME`)."""
    if name in MODELS:
        raise ValueError(f"a vehicle model named {name!r} is registered already")
    MODELS[name] = VehicleModel(name, spec, build)


def vehicle_spec(data: Any) -> VehicleSpec:
    """A vehicle mapping from YAML as its model's parameter dataclass (pydantic validator:
    errors name the keys below `vehicle`)."""
    if any(isinstance(data, m.spec) for m in MODELS.values()):
        return data  # type: ignore[no-any-return]
    if not isinstance(data, dict):
        raise ValueError(f"expected a mapping with a model key ({', '.join(MODELS)})")
    name = data.get("model")
    if name not in MODELS:
        raise ValueError(f"unknown vehicle model {name!r}; registered: {', '.join(MODELS)}")
    return TypeAdapter(MODELS[name].spec).validate_python(data)  # type: ignore[no-any-return]


def build_vehicle(spec: VehicleSpec, tables: ForceTables, speed: float) -> Vehicle:
    """The vehicle of `spec`, trimmed at `speed` m/s."""
    return MODELS[spec.model].build(spec, tables, speed)
