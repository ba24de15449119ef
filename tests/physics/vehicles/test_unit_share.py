"""The unit's share of the car (config/unit_share.yaml): what it carries, and that its
body mode is damped by the secondary suspension where the seed's single-unit rig has
almost none."""

from __future__ import annotations

import numpy as np
import pytest

from pmeds_ros.config import CONFIG_DIR, load_scenario
from pmeds_ros.physics.constants import STANDARD_GRAVITY
from pmeds_ros.physics.electromagnetics.force_tables import load_tables
from pmeds_ros.physics.simulation.block_step import build_vehicle
from pmeds_ros.physics.vehicles.linear_model import linearise, modes


@pytest.mark.parametrize("damped", ["true", "false"])
def test_the_share_carries_its_three_masses_and_its_body_mode_is_the_series_spring(damped: str) -> None:
    """Trim: the lift carries (body + bogie + unit) g. The body mode, the body on the
    secondary, the elastic element and the levitation stiffness in series (the bogie and
    the unit are light beside it): sqrt(k / m_body) / 2 pi within 2 %."""
    scenario = load_scenario(CONFIG_DIR / "unit_share.yaml", [f"vehicle.damped={damped}"])[0]
    tables = load_tables(scenario.electromagnetics)
    vehicle = build_vehicle(scenario, tables)
    spec = scenario.vehicle
    weight = (spec.body_mass + spec.bogie_mass + spec.magnet_mass) * STANDARD_GRAVITY  # type: ignore[attr-defined]
    assert vehicle.trim_lift[0] == pytest.approx(weight, rel=1e-9)
    lift = tables.evaluate(vehicle.trim_heights, scenario.run.speed, np.zeros(1)).lift
    assert lift[0] == pytest.approx(weight, rel=1e-6)
    model = linearise(vehicle, tables, scenario.run.speed)
    springs = [spec.secondary_stiffness, -model.lift_stiffness[0]]  # type: ignore[attr-defined]
    if damped == "true":
        springs.append(spec.spring_stiffness)  # type: ignore[attr-defined]
    k = 1.0 / sum(1.0 / s for s in springs)
    body = modes(model)[0]
    assert body.dominant[0] == "body_z"
    assert body.frequency == pytest.approx(np.sqrt(k / spec.body_mass) / (2 * np.pi), rel=0.02)  # type: ignore[attr-defined]


def test_its_body_mode_is_damped_where_the_seed_rig_is_not() -> None:
    share = load_scenario(CONFIG_DIR / "unit_share.yaml")[0]
    seed_rig = load_scenario(CONFIG_DIR / "single_unit.yaml")[0]
    tables = load_tables(share.electromagnetics)
    zeta = [modes(linearise(build_vehicle(s, tables), tables, s.run.speed))[0].damping_ratio for s in (share, seed_rig)]
    assert zeta[0] > 0.3 and zeta[1] < 0.01, zeta
