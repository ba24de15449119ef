"""Loading configuration files into the physics core's typed dataclasses.

Every file is checked against the dataclass's types and constraints before anything
starts; a bad file raises ConfigError with one line per problem, naming the file, the
key and what was expected.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import TypeAdapter, ValidationError

from pmeds_ros import resources
from pmeds_ros.errors import ConfigurationError
from pmeds_ros.physics.electromagnetics.model import Electromagnetics
from pmeds_ros.physics.scenario import Scenario

T = TypeVar("T")

CONFIG_DIR = resources.CONFIG_DIR  # the shipped configurations (package data)
DEFAULT_ELECTROMAGNETICS = resources.ELECTROMAGNETICS


class ConfigError(ConfigurationError, ValueError):
    """A configuration file that cannot be used; the message says where and why."""


def read_yaml(path: Path) -> dict[str, Any]:
    """The mapping at the top of a YAML file."""
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read it: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start}): not a YAML file?") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}".replace("\n", " ")) from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level, got {type(data).__name__}")
    return data


def validate(cls: type[T], data: dict[str, Any], source: str) -> T:
    """`data` as a `cls`, or ConfigError naming `source`, each bad key and the expectation."""
    try:
        return TypeAdapter(cls).validate_python(data)
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            key = ".".join(str(p) for p in err["loc"]) or "(top level)"
            shown = err["type"] != "missing" and not isinstance(err.get("input"), dict)  # a mapping is too long
            got = f" (got {err.get('input')!r})" if shown else ""
            message = "unknown key" if err["type"] == "unexpected_keyword_argument" else err["msg"]
            message = message.removeprefix("Value error, ")
            lines.append(f"{source}: {key}: {message}{got}")
        raise ConfigError("\n".join(lines)) from None


def load_electromagnetics(path: Path = DEFAULT_ELECTROMAGNETICS) -> Electromagnetics:
    """The magnet unit's electromagnetic model from a YAML file."""
    return validate(Electromagnetics, read_yaml(path), str(path))


DEFAULT_SCENARIO = resources.DEFAULT_SCENARIO


def apply_override(data: dict[str, Any], override: str, source: str) -> None:
    """Set `key.sub=value` (value parsed as YAML) in `data`; the key must exist."""
    if "=" not in override:
        raise ConfigError(f"{source}: override {override!r}: expected KEY=VALUE, e.g. run.speed=100")
    dotted, text = override.split("=", 1)
    *parents, leaf = dotted.strip().split(".")
    node: Any = data
    for i, part in enumerate(parents):
        if not isinstance(node, dict) or part not in node:
            raise ConfigError(f"{source}: override {dotted}: unknown key {'.'.join(parents[: i + 1])}")
        node = node[part]
    if not isinstance(node, dict) or leaf not in node:
        raise ConfigError(f"{source}: override {dotted}: unknown key {dotted}")
    try:
        node[leaf] = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: override {dotted}: value is not valid YAML: {text!r}") from exc


def resolve_scenario(path: Path, overrides: list[str] | None = None) -> dict[str, Any]:
    """The scenario file as one mapping, with referenced files inlined and overrides applied."""
    data = read_yaml(path)
    em = data.get("electromagnetics")
    if isinstance(em, str):
        em_path = (path.parent / em).resolve()
        if not em_path.is_file():
            raise ConfigError(f"{path}: electromagnetics: no such file {em_path}")
        data["electromagnetics"] = validate_mapping(read_yaml(em_path), str(em_path))
    for override in overrides or []:
        apply_override(data, override, "command line")
    track = data.get("track")
    if isinstance(track, dict) and isinstance(track.get("profile_csv"), str):
        csv = Path(track["profile_csv"]).expanduser()
        csv = csv if csv.is_absolute() else (path.parent / csv).resolve()
        if not csv.is_file():
            raise ConfigError(f"{path}: track.profile_csv: no such file {csv}")
        track["profile_csv"] = str(csv)
    return data


def validate_mapping(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Check an electromagnetics mapping on its own, so errors name its own file."""
    validate(Electromagnetics, data, source)
    return data


def load_scenario(
    path: Path | str = DEFAULT_SCENARIO, overrides: list[str] | None = None
) -> tuple[Scenario, dict[str, Any]]:
    """(scenario, resolved mapping) from a scenario YAML and KEY=VALUE overrides.

    `path` is a scenario file or the name of a shipped one (`resources.scenario_path`)."""
    file = resources.scenario_path(str(path))
    data = resolve_scenario(file, overrides)
    return validate(Scenario, data, str(file)), data
