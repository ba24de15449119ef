"""Shared fixtures. Every test that starts ROS nodes sets its own discovery range and domain."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterator

# the nodes run single-threaded BLAS (orchestrator); so does the monolithic reference here,
# so that both add up in the same order and agree bit for bit. Set before numpy loads.
os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = "1"

import pytest

from pmeds_ros.config import load_electromagnetics
from pmeds_ros.physics.electromagnetics.conductor import Plate
from pmeds_ros.physics.electromagnetics.halbach import HalbachArray
from pmeds_ros.physics.electromagnetics.model import Electromagnetics


@pytest.fixture(scope="session", autouse=True)
def _isolated(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Loopback discovery for every ROS process, and one force-table cache for the session
    (built once, about a minute); tests of the cache itself use folders of their own."""
    saved = {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "PMEDS_ROS_CACHE_DIR")}
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["PMEDS_ROS_CACHE_DIR"] = str(tmp_path_factory.mktemp("force-tables"))
    yield
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="session")
def model() -> Electromagnetics:
    return load_electromagnetics()


@pytest.fixture(scope="session")
def array(model: Electromagnetics) -> HalbachArray:
    return model.array


@pytest.fixture(scope="session")
def track(model: Electromagnetics) -> Plate:
    return model.track.plate()


def replace_array(array: HalbachArray, **changes: object) -> HalbachArray:
    return dataclasses.replace(array, **changes)  # type: ignore[arg-type]
