"""The rig's error family: every error that ends a command or a node process is a
`RigError`, and its class names the exit status (`exit_code`, an `ExitCode`). The command
line (`cli.main`) and the node processes (`nodes.runtime.run_node`) turn an error into one
message and that status, each in one place; the code that finds a problem only raises.

Plain Python (no ROS): the physics core raises these classes too. The classes live beside
the code that raises them and derive from a base here, which sets the status:

- status 1, `RigError`: `RunError` (orchestrator.py: a run did not start or finish),
  `LifecycleRequestError` (nodes/base.py: another client changed a node's state mid-run),
  `OutOfTableError` (physics/electromagnetics/force_tables.py: outside the model's range),
  `CommandRejectedError` (physics/control.py), `CommandFailedError`, `OrchestratorGoneError`
- status 2, `ConfigurationError`: `ConfigError` (config.py), `TrimError`
  (physics/vehicles/trim.py: no static trim), `UsageError` (a command line or node parameter)
- status 3, `GapLimitError`: `GapEventError` (physics/simulation/gap_events.py: a gap limit,
  touchdown or lift-off, reached in the integration) and `TouchdownError`
  (physics/electromagnetics/magnet_forces.py: the force model's last guard); neither is a
  subclass of the other
- status 4: `CommandTimeoutError` (interface/lockstep.py)
- status 5: `DataLossError` (interface/continuity.py)

Interrupts (status 130) stay KeyboardInterrupt.
"""

from __future__ import annotations

import reprlib
from typing import ClassVar

from pmeds_ros.interface.exit_codes import ExitCode


class RigError(Exception):
    """An error of the rig that ends the command or node process with `exit_code`; `kind`
    says in a few words what went wrong, before the message, on the command line."""

    exit_code: ClassVar[ExitCode] = ExitCode.FAILED
    kind: ClassVar[str] = "failed"


class ConfigurationError(RigError):
    """A configuration or command line that cannot be used: nothing was started."""

    exit_code = ExitCode.CONFIGURATION
    kind = "configuration error"


class UsageError(ConfigurationError):
    """Command-line arguments (or a node's parameters) that cannot be used together or at
    all; argparse's own checks (`parser.error`, an argument's type) exit with the same status."""

    kind = "usage error"


class GapLimitError(RigError):
    """A magnet unit's gap reached a limit: the physics ended the run."""

    exit_code = ExitCode.GAP_EVENT
    kind = "gap event"


class CommandFailedError(RigError):
    """A command that could not do what it was asked (a bag it cannot read, subscribers
    that never came); the message says why."""


class OrchestratorGoneError(RigError):
    """A node process whose orchestrator has died: it stops at once."""

    kind = "orphaned"


SHOWN_CHARACTERS = 60  # of a value a user gave, echoed in a message
LINE_CHARACTERS = 500  # of one line of an error message
MESSAGE_LINES = 25  # of one error message


def shorten(text: str, limit: int) -> str:
    """`text`, or its first `limit` characters and how many more there were."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit:,} more characters)"


def shown(value: object, limit: int = SHOWN_CHARACTERS) -> str:
    """A value a user gave, as echoed in an error message: its repr, shortened (a
    configuration value or a command-line word can be megabytes; reprlib never writes out
    more than a few items of a list or mapping)."""
    brief = reprlib.Repr()
    brief.maxlevel, brief.maxlist, brief.maxtuple, brief.maxdict = 3, 6, 6, 4
    brief.maxstring = brief.maxother = limit
    return shorten(brief.repr(value), limit)


def bounded_lines(lines: list[str], limit: int = MESSAGE_LINES) -> list[str]:
    """The first `limit` lines, each shortened, and a line saying how many more there were."""
    kept = [shorten(line, LINE_CHARACTERS) for line in lines[:limit]]
    return [*kept, f"... and {len(lines) - limit:,} more"] if len(lines) > limit else kept


def error_line(error: RigError, program: str) -> str:
    """The message of `error` for stderr: `program: kind: message`; a message of several
    lines (every bad key of a file) follows `program: kinds:` on lines of its own. Lines
    and their number are bounded (`bounded_lines`), whatever the message echoes."""
    text = "\n".join(bounded_lines(str(error).split("\n")))
    if "\n" in text:
        return f"{program}: {error.kind}s:\n{text}"
    return f"{program}: {error.kind}: {text}"
