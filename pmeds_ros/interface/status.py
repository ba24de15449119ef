"""Status lines from a node process to the orchestrator, on the node's stdout.

Each line is `PMEDS <json>` with a `kind`: `ready` (the node's topics are connected),
`progress` (simulated time and real-time factor) or `waiting` (what a block waits for).
Anything else on stdout is ignored. The orchestrator does not join the ROS graph, so
it cannot be seen by, or disturb, the run's discovery; stdout is its one channel.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any, Literal

PREFIX = "PMEDS "


@dataclass(frozen=True)
class Ready:
    node: str
    kind: Literal["ready"] = "ready"


@dataclass(frozen=True)
class Progress:
    time: float  # s of simulated time
    real_time_factor: float
    kind: Literal["progress"] = "progress"


@dataclass(frozen=True)
class Waiting:
    topic: str  # the topic whose message the current block waits for
    step: int
    seconds: float  # wall time waited so far
    kind: Literal["waiting"] = "waiting"


Status = Ready | Progress | Waiting
_KINDS: dict[str, type[Any]] = {"ready": Ready, "progress": Progress, "waiting": Waiting}


def line(status: Status) -> str:
    """The line a node prints for `status`."""
    return PREFIX + json.dumps(asdict(status))


def parse(text: str) -> Status | None:
    """The status a line carries, or None for any other output."""
    if not text.startswith(PREFIX):
        return None
    try:
        data = json.loads(text[len(PREFIX) :])
        status: Status = _KINDS[data.pop("kind")](**data)
    except (ValueError, KeyError, TypeError):
        return None
    return status


def report(status: Status) -> None:
    """Print `status` for the orchestrator (flushed at once)."""
    print(line(status), flush=True)
