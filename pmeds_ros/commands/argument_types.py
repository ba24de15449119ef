"""argparse `type=` checks of command-line values: a value that cannot be used is a usage
error that argparse reports with the command's usage (exit status 2), before anything
starts. Numbers are finite and in range, names and paths are not empty, a folder to write
in can be written (`folder_problem`, also used by preflight for --bag-dir)."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

# ROS 2 domain IDs whose ports are valid on Linux for any number of participants (215-232 allow only a few)
DOMAIN_IDS = range(0, 102)
NAME_BYTES = 255  # of one file or folder name (Linux NAME_MAX)
RUN_FILES_SUFFIX = ".run"  # a run's files go beside its bag, in <name>.run (orchestrator.run_files)


def positive_seconds(text: str) -> float:
    """A finite duration > 0 s."""
    value = float(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"{text}: a duration must be > 0 s and finite")
    return value


def every_nth(text: str) -> int:
    """A count N >= 1 of 'one in every N' (1: every one)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 1 (1: every one)")
    return value


def at_least(lo: int) -> Callable[[str], int]:
    """A whole number >= lo (e.g. a count where 0 means no limit)."""

    def check(text: str) -> int:
        value = int(text)
        if value < lo:
            raise argparse.ArgumentTypeError(f"{text}: must be >= {lo}")
        return value

    check.__name__ = "whole number"  # argparse names the type in its message
    return check


def whole(lo: int, hi: int) -> Callable[[str], int]:
    """A whole number in [lo, hi] (e.g. a port)."""

    def check(text: str) -> int:
        value = int(text)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{text}: must be >= {lo} and <= {hi}")
        return value

    check.__name__ = "whole number"
    return check


def within(lo: float, hi: float, *, above: bool = False) -> Callable[[str], float]:
    """A finite float in [lo, hi] (in (lo, hi] with `above`): an option whose value a node
    takes as a parameter with that range, checked here so that nothing starts with it."""

    def check(text: str) -> float:
        value = float(text)
        low_ok = value > lo if above else value >= lo
        if not (math.isfinite(value) and low_ok and value <= hi):
            raise argparse.ArgumentTypeError(f"{text}: must be {'>' if above else '>='} {lo:g} and <= {hi:g}")
        return value

    check.__name__ = "number"  # argparse names the type in its message
    return check


def domain_id(text: str) -> int:
    """A ROS 2 domain ID that works for a run's participants (`DOMAIN_IDS`)."""
    value = int(text)
    if value not in DOMAIN_IDS:
        raise argparse.ArgumentTypeError(
            f"{text}: use a ROS 2 domain ID in {DOMAIN_IDS.start}-{DOMAIN_IDS.stop - 1} "
            "(215-232 allow only a few participants)"
        )
    return value


def name_problem(name: str) -> str | None:
    """Why `name` cannot be a run's name (one folder inside --bag-dir, with its files
    beside it in <name>.run), or None."""
    if not name or name in (".", "..") or "/" in name or "\0" in name or name.startswith("-"):
        return "a run name is one folder name inside --bag-dir (no '/', not empty, . or .., no leading '-')"
    if len((name + RUN_FILES_SUFFIX).encode()) > NAME_BYTES:
        return f"{len(name.encode())} bytes: a run name has at most {NAME_BYTES - len(RUN_FILES_SUFFIX)}"
    return None


def run_name(text: str) -> str:
    """A run's name (`name_problem`)."""
    problem = name_problem(text)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return text


def nonempty(text: str) -> str:
    """A word that is not empty (a host, an address)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text


def path(text: str) -> Path:
    """A path that is not empty (Path('') would silently be the current folder)."""
    if not text:
        raise argparse.ArgumentTypeError("a path must not be empty")
    return Path(text)


def existing_ancestor(folder: Path) -> Path:
    """`folder` if it exists, else its nearest ancestor that does."""
    here = folder.absolute()
    while not here.exists() and here != here.parent:
        here = here.parent
    return here


def folder_problem(folder: Path) -> str | None:
    """Why files cannot be written in `folder` (created with its parents when missing), or
    None. A real probe: a folder is made and removed at once in `folder` or its nearest
    existing ancestor (permissions alone do not say: root, read-only mounts, /proc), so
    nothing is left behind."""
    if any(len(part.encode()) > NAME_BYTES for part in folder.parts):
        return f"cannot create it: a name in it is longer than {NAME_BYTES} bytes"
    here = existing_ancestor(folder)
    missing = here != folder.absolute()
    if not here.is_dir():
        return f"cannot create it: {here} is a file" if missing else "exists and is not a folder"
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".pmeds-probe-", dir=here))
    except OSError as exc:
        reason = exc.strerror or str(exc)
        return f"cannot create it: {reason} in {here}" if missing else f"not writable: {reason}"
    return None


def output_folder(text: str) -> Path:
    """A folder to write in (`folder_problem`)."""
    folder = path(text)
    problem = folder_problem(folder)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return folder


def output_file(text: str) -> Path:
    """A file to write: not a folder, in a folder that can be written (`folder_problem`)."""
    file = path(text)
    if file.is_dir():
        raise argparse.ArgumentTypeError("is a folder, not a file")
    if len(file.name.encode()) > NAME_BYTES:
        raise argparse.ArgumentTypeError(f"a file name has at most {NAME_BYTES} bytes")
    problem = folder_problem(file.parent)
    if problem is not None:
        raise argparse.ArgumentTypeError(f"its folder {file.parent}: {problem}")
    return file
