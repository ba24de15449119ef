"""numpy <-> message fields, derived from the physics core's dataclasses.

A message carries a dataclass of per-unit arrays (ForceSample in MagnetForces, Kinematics
in UnitKinematics, UnitExcitation rows in TrackExcitation) as float64[] fields of the same
names, so the conversion follows the dataclass's fields and no field list is written twice.
"""

from __future__ import annotations

import dataclasses
from array import array
from collections.abc import Sequence
from typing import Any, TypeVar

import numpy as np

from pmeds_ros.physics.arrays import FloatArray

T = TypeVar("T")


def values(field: Sequence[float]) -> FloatArray:
    """A float64[] message field as a numpy array (no copy for array('d'))."""
    if isinstance(field, array):
        return np.frombuffer(field, dtype=np.float64)
    return np.asarray(field, dtype=np.float64)


def pack(x: FloatArray) -> array[float]:
    """A numpy array as the array('d') a float64[] message field takes (row-major)."""
    out = array("d")
    out.frombytes(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    return out


def field_names(cls: type[Any]) -> tuple[str, ...]:
    """The array fields of a dataclass, in declaration order."""
    return tuple(f.name for f in dataclasses.fields(cls))


def fill(msg: T, data: Any) -> T:
    """Set every field of dataclass instance `data` on `msg` (arrays packed row-major)."""
    for name in field_names(type(data)):
        setattr(msg, name, pack(getattr(data, name)))
    return msg


def unpack(cls: type[T], msg: Any, rows: int | None = None) -> T:
    """A `cls` from the message fields of its names; with `rows`, each reshaped to (rows, -1)."""
    arrays = {name: values(getattr(msg, name)) for name in field_names(cls)}
    if rows is not None:
        arrays = {name: a.reshape(rows, -1) for name, a in arrays.items()}
    return cls(**arrays)
