"""Where the files that ship with pmeds-ros are: the configurations and the message definitions.

They are package data of `pmeds_ros`, found with `importlib.resources`, so an installed
wheel reads its own copies and runs from any folder. In the repository they stay at the top
level (`config/`, `msg_defs/`); `pmeds_ros/data/config` and `pmeds_ros/data/msg_defs` are
links to them, which an editable install and a run from the checkout follow, and which
`pip install .` copies into the wheel as files (`[tool.setuptools.package-data]`).

Every path here is absolute. A scenario given on the command line is a file or the name of
a shipped scenario: `scenario_path`.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

SCENARIOS = ("single_unit", "unit_share", "vehicle")  # the shipped scenarios, by name (config/<name>.yaml)


def _shipped(*parts: str) -> Path:
    """A folder of the package data (`pmeds_ros/data/...`), links resolved (the repository's folder in a checkout)."""
    root = importlib.resources.files("pmeds_ros")
    if not isinstance(root, Path):  # a zipped install: every reader here needs real files
        raise RuntimeError(f"pmeds-ros: the package is not on the file system ({root}); install it with pip")
    return root.joinpath("data", *parts).resolve()


CONFIG_DIR = _shipped("config")  # the shipped configurations (config/ of the repository)
MSG_DIR = _shipped("msg_defs", "pmeds_msgs", "msg")  # pmeds_msgs' .msg files, for the bag type store
DEFAULT_SCENARIO = CONFIG_DIR / "single_unit.yaml"
ELECTROMAGNETICS = CONFIG_DIR / "electromagnetics.yaml"  # the magnet unit's model that every scenario references
SWEEP = CONFIG_DIR / "sweep.yaml"  # the paper's study (`pmeds-ros sweep`)
DESIGN_GRID = CONFIG_DIR / "design_grid.yaml"  # the end-damping design grid (`pmeds-ros design --grid`)
FOXGLOVE_LAYOUT = CONFIG_DIR / "foxglove_layout.json"  # the Foxglove layout of the rig (`pmeds-ros view`)
# the force tables of the shipped scenarios' models (`pmeds_ros/tables.py`; `pmeds-ros tables --ship`), a folder of
# the package itself (not a link: they are built from the package's code)
SHIPPED_TABLES = _shipped("tables")


def scenario_path(text: str) -> Path:
    """The scenario file that a command-line argument names.

    `text` is a path to a file (relative to the current folder, or absolute), or the name of a
    shipped scenario (`vehicle` or `vehicle.yaml`, one of `SCENARIOS`): a file of that name in
    the current folder comes first. Anything else is a ConfigError listing the shipped names.
    """
    path = Path(text).expanduser()
    if path.is_file():
        return path
    name = text.removesuffix(".yaml")
    if name in SCENARIOS:
        return CONFIG_DIR / f"{name}.yaml"
    from pmeds_ros.config import ConfigError  # config reads this module's paths at import

    raise ConfigError(f"{text}: no such file, nor a shipped scenario (shipped: {', '.join(SCENARIOS)})")
