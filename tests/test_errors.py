"""The rig's error family: each class carries its exit status, `pmeds-ros` and the node
processes map an error to it in one place each, usage errors exit 2, and every command
that takes a scenario reads it (and its overrides) the same way."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pmeds_ros.cli import build_parser, parse
from pmeds_ros.commands.scenario_args import scenario_from_args
from pmeds_ros.config import CONFIG_DIR, DEFAULT_SCENARIO, ConfigError
from pmeds_ros.errors import CommandFailedError, OrchestratorGoneError, RigError, UsageError
from pmeds_ros.interface.continuity import DataLossError
from pmeds_ros.interface.exit_codes import ExitCode
from pmeds_ros.interface.lockstep import CommandTimeoutError
from pmeds_ros.orchestrator import RunError
from pmeds_ros.physics.control import CommandRejectedError
from pmeds_ros.physics.electromagnetics.force_tables import OutOfTableError
from pmeds_ros.physics.electromagnetics.magnet_forces import TouchdownError
from pmeds_ros.physics.simulation.gap_events import GapEventError
from pmeds_ros.physics.vehicles.trim import TrimError
from tests.conftest import cli

CAR = CONFIG_DIR / "vehicle.yaml"

STATUS = [
    (ConfigError, ExitCode.CONFIGURATION),
    (TrimError, ExitCode.CONFIGURATION),
    (UsageError, ExitCode.CONFIGURATION),
    (TouchdownError, ExitCode.GAP_EVENT),
    (GapEventError, ExitCode.GAP_EVENT),
    (CommandTimeoutError, ExitCode.COMMAND_TIMEOUT),
    (DataLossError, ExitCode.DATA_LOSS),
    (RunError, ExitCode.FAILED),
    (OutOfTableError, ExitCode.FAILED),
    (CommandRejectedError, ExitCode.FAILED),
    (CommandFailedError, ExitCode.FAILED),
    (OrchestratorGoneError, ExitCode.FAILED),
]


@pytest.mark.parametrize("cls,status", STATUS, ids=[c.__name__ for c, _ in STATUS])
def test_every_class_of_the_family_carries_its_exit_status(cls: type[RigError], status: ExitCode) -> None:
    assert issubclass(cls, RigError)
    assert cls.exit_code is status
    assert ExitCode.GAP_EVENT == 3 and ExitCode.CONFIGURATION == 2 and ExitCode.DATA_LOSS == 5


def test_a_gap_event_is_not_a_touchdown() -> None:
    assert not issubclass(GapEventError, TouchdownError)
    assert not issubclass(TouchdownError, GapEventError)


def test_config_errors_stay_value_errors() -> None:
    """A bad scenario value is refused like any bad value (the gap limits' test catches
    ValueError from load_scenario)."""
    assert issubclass(ConfigError, ValueError)


def choice_of(verb: str, *words: str) -> tuple[Path, list[str], float]:
    """(scenario file, overrides, speed) of `pmeds-ros VERB WORDS`, as the command reads them."""
    args = parse(build_parser(verb), [verb, *words])
    choice = scenario_from_args(args)
    return choice.path, choice.overrides, choice.scenario.run.speed


COMMAND_LINES = [
    ((), (DEFAULT_SCENARIO, [], 80.0)),
    (("run.speed=100",), (DEFAULT_SCENARIO, ["run.speed=100"], 100.0)),
    (("run.speed=100", "run.duration=5"), (DEFAULT_SCENARIO, ["run.speed=100", "run.duration=5"], 100.0)),
    ((str(CAR), "--speed", "70", "run.duration=5"), (CAR, ["run.duration=5", "run.speed=70.0"], 70.0)),
    (("--speed", "70", str(CAR), "run.duration=5"), (CAR, ["run.duration=5", "run.speed=70.0"], 70.0)),
    (("--speed", "70", "run.duration=5"), (DEFAULT_SCENARIO, ["run.duration=5", "run.speed=70.0"], 70.0)),
]


@pytest.mark.parametrize("words,expected", COMMAND_LINES, ids=[" ".join(w) or "(none)" for w, _ in COMMAND_LINES])
def test_run_and_modes_read_the_scenario_alike(words: tuple[str, ...], expected: tuple[Path, list[str], float]) -> None:
    assert choice_of("run", *words) == choice_of("modes", *words) == expected


def test_a_missing_scenario_file_is_a_configuration_error_naming_it(tmp_path: Path) -> None:
    for verb in ("run", "modes"):
        with pytest.raises(ConfigError, match=f"{tmp_path / 'absent.yaml'}: no such file"):
            choice_of(verb, str(tmp_path / "absent.yaml"))


USAGE = [
    ["run", "--rate", "-1"],
    ["run", "--rate", "inf"],
    ["run", "--rate", "2e6"],
    ["run", "--scene", "--exaggeration", "nan"],
    ["run", "--scene", "--exaggeration", "-1"],
    ["modes", "--max-frequency", "-1"],
    ["run", "--thin-state", "0"],
    ["run", "--fit-excitation", "--compare-undamped"],
    ["run", "--no-such-option"],
    ["modes", "--no-such-option"],
    ["modes", "--speed", "fast"],
]


@pytest.mark.parametrize("words", USAGE, ids=[" ".join(w) for w in USAGE])
def test_usage_errors_exit_2_before_anything_starts(tmp_path: Path, words: list[str]) -> None:
    bags = tmp_path / "bags"
    extra = ["--bag-dir", str(bags)] if words[0] == "run" else []
    result = cli(*words, *extra, timeout=120)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith(("pmeds-ros: ", f"pmeds-ros {words[0]}: error: "))
    assert "Traceback" not in result.stderr
    assert not bags.exists()  # no bag, no node


def test_run_takes_overrides_like_modes_and_stops_at_configuration(tmp_path: Path) -> None:
    for words in (["run.no_such_key=1"], [str(CAR), "--speed", "80", "run.no_such_key=1"]):
        result = cli("run", *words, "--bag-dir", str(tmp_path / "bags"), "--quiet", timeout=120)
        assert result.returncode == 2, result.stdout + result.stderr
        assert result.stderr.strip() == (
            "pmeds-ros: configuration error: command line: override run.no_such_key: unknown key run.no_such_key"
        )
        assert not (tmp_path / "bags").exists()


def test_modes_takes_overrides_like_run() -> None:
    result = cli("modes", "run.speed=100", timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"{DEFAULT_SCENARIO}: 2 DOF, 1 magnet units, speed 100 m/s" in result.stdout
    car = cli("modes", str(CAR), "--speed", "80", "run.duration=5", timeout=300)
    assert car.returncode == 0, car.stdout + car.stderr
    assert f"{CAR}: 93 DOF, 48 magnet units, speed 80 m/s" in car.stdout


def test_a_command_error_is_one_line_with_its_status(tmp_path: Path) -> None:
    result = cli("play", str(tmp_path), timeout=120)
    assert result.returncode == ExitCode.FAILED
    assert result.stderr.strip() == f"pmeds-ros: failed: {tmp_path}: not a rosbag2 bag (no metadata.yaml)"


NODE = """
import sys
from pmeds_ros.interface.continuity import DataLossError
from pmeds_ros.nodes.base import RigNode
from pmeds_ros.nodes.runtime import run_node


class Losing(RigNode):
    def finished(self) -> bool:
        raise DataLossError("/pmeds/vehicle_state: steps 10..19 missing")


sys.exit(run_node(lambda: Losing("losing"), sys.argv))
"""


@pytest.mark.graph
def test_a_node_maps_the_family_to_a_fatal_line_and_the_class_status() -> None:
    """A real node process: an error raised while it runs is logged as fatal and is its
    exit status; a bad parameter stops it before it is built, with status 2."""
    result = subprocess.run([sys.executable, "-c", NODE], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == ExitCode.DATA_LOSS, result.stderr
    assert "[FATAL]" in result.stderr and "/pmeds/vehicle_state: steps 10..19 missing" in result.stderr
    bad = subprocess.run(
        [sys.executable, "-c", NODE, "--ros-args", "-p", "expected_subscribers:=100"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert bad.returncode == ExitCode.CONFIGURATION, bad.stderr
    assert "losing: parameter expected_subscribers: Invalid parameter value (100)" in bad.stderr
    assert "Traceback" not in bad.stderr
