"""Benchmark goals as data, and the one function that decides them.

Each benchmark states its goals in a table beside it (a tuple of `Goal`: the figure each
reads, its bound and direction, the unit), computes its figures (a mapping from figure
name to `Figure`) and hands both to `evaluate`, which gives each goal's verdict and the
line the benchmark prints: `  <label>: PASS|FAIL|n/a (<note>)`.

A figure that was not measured (absent from the mapping, or its value None) gives the
goal's `if_missing` verdict: n/a where the invocation cannot decide the goal (a ratio
across durations from one duration), FAIL where the figure should have been there. A
figure measured only in part (`incomplete`: a process that did not report) is FAIL
whatever its value.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum

INDENT = "  "  # every goal line is printed under a heading


class Direction(Enum):
    """Which side of its bound a figure must be on (the bound itself meets the goal)."""

    AT_MOST = "<="
    AT_LEAST = ">="


class Verdict(Enum):
    PASS = "PASS"
    FAIL = "FAIL"
    NOT_APPLICABLE = "n/a"


@dataclass(frozen=True)
class Goal:
    """One goal of a benchmark.

    `label` is printed before the verdict; it may hold `{field}` placeholders, filled from
    the figure's `label_fields`, else from `placeholders` (what each says when the figure
    does not give it). `unit` is that of the figure and the bound ("" for a pure number);
    `ratio_of` says what the figure is a ratio of, where it is one; `value_format` formats
    the figure in the printed note when the figure brings no note of its own.
    """

    label: str
    figure: str  # the key of the figure it reads
    bound: float  # in `unit`
    direction: Direction
    unit: str = ""
    ratio_of: str | None = None
    if_missing: Verdict = Verdict.NOT_APPLICABLE
    placeholders: Mapping[str, str] = field(default_factory=dict)
    value_format: str = ".3g"

    def met_by(self, value: float) -> bool:
        """Whether `value` (in `unit`) is on the goal's side of the bound."""
        if self.direction is Direction.AT_MOST:
            return value <= self.bound
        return value >= self.bound

    @property
    def bound_text(self) -> str:
        """The bound as printed, e.g. '<= 400 MB'."""
        return f"{self.direction.value} {self.bound:g}" + (f" {self.unit}" if self.unit else "")


@dataclass(frozen=True)
class Figure:
    """A measured figure, in the unit of the goals that read it.

    `value` None: not measured (`note` says why). `note` is printed in parentheses after
    the verdict (how the figure came about: the worst process, the runs it spans); empty,
    the evaluator prints the value itself. `incomplete`: a part the figure should cover was
    not measured, so it cannot pass. `label_fields` fill the goal label's placeholders.
    """

    value: float | None
    note: str = ""
    incomplete: bool = False
    label_fields: Mapping[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Evaluation:
    goal: Goal
    verdict: Verdict
    line: str  # as printed, indented by INDENT


def evaluate(goal: Goal, figures: Mapping[str, Figure]) -> Evaluation:
    """Decide `goal` from the benchmark's `figures` and give the line to print."""
    figure = figures.get(goal.figure)
    label = goal.label.format_map({**goal.placeholders, **(figure.label_fields if figure else {})})
    if figure is None or figure.value is None:
        verdict = Verdict.FAIL if figure is not None and figure.incomplete else goal.if_missing
        note = figure.note if figure is not None and figure.note else "not measured"
    else:
        verdict = Verdict.PASS if goal.met_by(figure.value) and not figure.incomplete else Verdict.FAIL
        note = figure.note or _value_note(goal, figure.value)
    return Evaluation(goal, verdict, f"{INDENT}{label}: {verdict.value} ({note})")


def goal_lines(table: Iterable[Goal], figures: Mapping[str, Figure], heading: str = "goals:") -> list[str]:
    """The heading, then `evaluate`'s line for every goal of `table`, in its order."""
    return [heading, *(evaluate(goal, figures).line for goal in table)]


def _value_note(goal: Goal, value: float) -> str:
    text = f"{value:{goal.value_format}}" + (f" {goal.unit}" if goal.unit else "")
    return f"{text}: {goal.ratio_of}" if goal.ratio_of else text
