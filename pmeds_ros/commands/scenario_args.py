"""The scenario on a command line, the same for every command that takes one: an optional
SCENARIO (a YAML file, or a shipped scenario's name: `resources.scenario_path`), KEY=VALUE
overrides of any scenario value and `--speed`.

`pmeds-ros VERB [SCENARIO] [KEY=VALUE ...] [--speed S]`: when the first word is an
override (it has a `=` and names no file), the default scenario is meant; overrides may
also follow options (`cli.parse` collects them).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pmeds_ros.config import DEFAULT_SCENARIO, load_scenario
from pmeds_ros.physics.scenario import Scenario
from pmeds_ros.resources import scenario_path


@dataclass(frozen=True)
class ScenarioChoice:
    """The scenario a command line names: its file, the overrides in the order applied
    (the command line's, then --speed, then the command's own), the validated Scenario and
    the resolved mapping (referenced files inlined, overrides applied)."""

    path: Path
    overrides: list[str]
    scenario: Scenario
    resolved: dict[str, Any]


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """SCENARIO, KEY=VALUE ... and --speed (read back with `scenario_from_args`)."""
    parser.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help=f"scenario YAML (default: {DEFAULT_SCENARIO})",
    )
    parser.add_argument(
        "overrides",
        nargs="*",
        metavar="KEY=VALUE",
        help="change any scenario value, e.g. run.speed=100 vehicle.damped=false run.duration=5",
    )
    parser.add_argument(
        "--speed",
        type=float,
        default=None,
        help="forward speed, m/s (run.speed=SPEED, applied after the KEY=VALUE overrides)",
    )


def is_override(text: str) -> bool:
    """Whether a command line's first positional word is a KEY=VALUE override rather than
    a file: it has a `=` and no file of that name exists."""
    return "=" in text and not Path(text).exists()


def split_first(first: str | None, overrides: Sequence[str]) -> tuple[str | None, list[str]]:
    """(the file's text or None for the default, every override): the first positional
    word joins the overrides when it is one (`is_override`)."""
    if first is not None and is_override(first):
        return None, [first, *overrides]
    return first, list(overrides)


def scenario_from_args(args: argparse.Namespace, extra: Sequence[str] = ()) -> ScenarioChoice:
    """The scenario of arguments parsed with `add_scenario_arguments`, with the command's
    own overrides `extra` applied last; ConfigError if it cannot be used."""
    text, overrides = split_first(args.scenario, args.overrides)
    path = DEFAULT_SCENARIO if text is None else scenario_path(text)
    if args.speed is not None:
        overrides.append(f"run.speed={args.speed!r}")
    overrides += extra
    scenario, resolved = load_scenario(path, overrides)
    return ScenarioChoice(path, overrides, scenario, resolved)
