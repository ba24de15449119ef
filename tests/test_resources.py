"""The shipped files and how a scenario argument resolves: a path from the current folder
or an absolute one, else the name of a shipped scenario; scenarios find their
electromagnetics next to themselves wherever they are."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from pmeds_ros import resources
from pmeds_ros.config import ConfigError, load_electromagnetics, load_scenario
from pmeds_ros.resources import CONFIG_DIR, SCENARIOS, scenario_path


def test_every_shipped_file_is_there() -> None:
    for path in (
        resources.DEFAULT_SCENARIO,
        resources.ELECTROMAGNETICS,
        resources.SWEEP,
        resources.DESIGN_GRID,
        resources.FOXGLOVE_LAYOUT,
    ):
        assert path.is_absolute() and path.is_file(), path
    assert {p.stem for p in resources.MSG_DIR.glob("*.msg")} >= {"VehicleState", "RunStatus", "MagnetForces"}
    for name in SCENARIOS:
        assert (CONFIG_DIR / f"{name}.yaml").is_file(), name


@pytest.mark.parametrize("name", SCENARIOS)
def test_a_shipped_scenario_by_name_from_any_folder(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert scenario_path(name) == scenario_path(f"{name}.yaml") == CONFIG_DIR / f"{name}.yaml"
    scenario, resolved = load_scenario(name)  # its electromagnetics.yaml is found next to it
    assert isinstance(resolved["electromagnetics"], dict)
    assert scenario.electromagnetics == load_electromagnetics(resources.ELECTROMAGNETICS)


def test_a_path_is_relative_to_the_current_folder_or_absolute(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    own = tmp_path / "mine"
    own.mkdir()
    for name in ("vehicle.yaml", "electromagnetics.yaml"):
        shutil.copy(CONFIG_DIR / name, own / name)
    monkeypatch.chdir(tmp_path)
    assert scenario_path("mine/vehicle.yaml") == Path("mine/vehicle.yaml")
    assert scenario_path(str(own / "vehicle.yaml")) == own / "vehicle.yaml"
    monkeypatch.chdir(own)
    assert scenario_path("vehicle.yaml") == Path("vehicle.yaml")  # a file here comes before the shipped one
    assert scenario_path("vehicle") == CONFIG_DIR / "vehicle.yaml"  # no file named `vehicle` here
    monkeypatch.chdir(tmp_path)
    (own / "electromagnetics.yaml").unlink()  # a user scenario references its electromagnetics relative to itself
    with pytest.raises(ConfigError, match=f"electromagnetics: no such file {own / 'electromagnetics.yaml'}"):
        load_scenario("mine/vehicle.yaml")


@pytest.mark.parametrize("text", ["vehicles", "mine/vehicle.yaml", "/nowhere/vehicle.yaml", "electromagnetics"])
def test_anything_else_names_the_shipped_scenarios(text: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as info:
        scenario_path(text)
    assert (
        str(info.value) == f"{text}: no such file, nor a shipped scenario (shipped: single_unit, unit_share, vehicle)"
    )
