"""argparse `type=` checks for numbers with a range: a value out of range is a usage error
that argparse reports with the command's usage (exit status 2), before anything starts."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def non_negative(text: str) -> float:
    """A float >= 0 (e.g. a rate where 0 means as fast as possible)."""
    value = float(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0")
    return value


def positive_seconds(text: str) -> float:
    """A duration > 0 s."""
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text}: a duration must be > 0 s")
    return value


def every_nth(text: str) -> int:
    """A count N >= 1 of 'one in every N' (1: every one)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 1 (1: every one)")
    return value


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
