"""Runs that cannot grow without bound: over 120 s, the r.m.s. acceleration of the body
over the last third against the first third (after the settling second). A mode that
gains energy grows exponentially and fails this by far; a stationary response scatters
around 1. Measured over seeds 1-3 at 80 and 110 m/s on the default maglev guideway: single
unit (body mode damping ratio 0.004, a narrow band, so 40 s estimates scatter widely)
0.77-1.70; the unit's share of the car 0.97-1.05; car body centre 0.97-1.09. The 600 s
runs are in `pmeds-ros bench endurance` (every sweep case) and `bench long` (the graph)."""

from __future__ import annotations

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.monolithic import simulate

pytestmark = pytest.mark.slow  # long computations: outside the quick tier


@pytest.mark.parametrize(
    "config,point,speed,bound",
    [
        ("single_unit.yaml", "body", 110.0, 2.5),
        ("unit_share.yaml", "body", 110.0, 1.3),
        ("vehicle.yaml", "body_centre", 110.0, 1.3),
    ],
)
def test_the_body_response_does_not_grow_over_120_s(config: str, point: str, speed: float, bound: float) -> None:
    scenario = load_scenario(CONFIG_DIR / config, ["run.duration=120", f"run.speed={speed}"])[0]
    result = simulate(scenario, load_tables(scenario.electromagnetics))
    _, a = result.point(point)
    third = a.size // 3
    start = round(scenario.run.settle_time / scenario.run.time_step)
    ratio = float(np.sqrt(np.mean(a[-third:] ** 2)) / np.sqrt(np.mean(a[start:third] ** 2)))
    assert 1.0 / bound < ratio < bound, ratio
