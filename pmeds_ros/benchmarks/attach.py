"""`pmeds-ros bench attach`: how soon a run attached to a warm graph starts stepping
(`pmeds-ros serve` keeps the nodes up; `pmeds-ros run --attach` hands them a case).

The goal's row is ready before the command: until `pmeds-ros run` has an `--attach`
option, its figure is not measured and the goal reads n/a.
"""

from __future__ import annotations

import argparse

from pmeds_ros.benchmarks.goals import Direction, Figure, Goal, goal_lines
from pmeds_ros.commands import run
from pmeds_ros.interface.exit_codes import ExitCode

ATTACH_START = 1.0  # s from the command to the dynamics' first step, at most

GOALS = (
    Goal(
        label=f"`run --attach` steps within {ATTACH_START:g} s of the command",
        figure="attach_start",
        bound=ATTACH_START,
        direction=Direction.AT_MOST,
        unit="s",
        value_format=".2f",
    ),
)


def has_attach() -> bool:
    """Whether `pmeds-ros run` takes `--attach`."""
    parser = argparse.ArgumentParser()
    run.add_arguments(parser)
    return any("--attach" in action.option_strings for action in parser._actions)


def figures(attach: bool) -> dict[str, Figure]:
    """The figure GOALS read: not measured while the command does not exist."""
    if not attach:
        return {"attach_start": Figure(None, "`pmeds-ros run --attach` does not exist yet")}
    return {"attach_start": Figure(None, "`pmeds-ros run --attach` exists; its measurement is not written yet")}


def bench_attach(machine: str) -> int:
    print(f"machine: {machine}")
    print("`pmeds-ros run --attach`: seconds from the command to the dynamics' first step on a served graph")
    print("\n".join(goal_lines(GOALS, figures(has_attach()))))
    return ExitCode.OK
