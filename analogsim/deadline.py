"""The wall-clock budget of one command.

Every command of the command line runs under a deadline (``--timeout``,
default :data:`DEFAULT_SECONDS`; ``0``: none): the loops that may run long
-- the solver's steps and every evaluation of a right-hand side in a run,
the exact digital solver, the scaler's searches -- look at it and stop with
one :class:`WallTimeError` saying what they were doing.  In Python the same
holds within ``with deadline(seconds):``; outside one, nothing but a run's
own ``timeout=`` limits the wall time.

The step budgets are deterministic (the same board stops at the same step
on every computer); the wall-clock budget is the backstop for what no step
count sees.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

from .errors import Location, RunError

__all__ = ["DEFAULT_SECONDS", "Deadline", "WallTimeError", "deadline", "current", "check"]

#: The wall-clock budget of a command, seconds (generous: the longest shipped study takes seconds).
DEFAULT_SECONDS = 600.0


class WallTimeError(RunError):
    """A run or a command took longer than its wall-time limit."""


@dataclass(frozen=True)
class Deadline:
    """``seconds`` of wall time from ``start`` (time.monotonic), set by ``source``."""

    seconds: float
    start: float
    source: str = "--timeout"

    @property
    def ends(self) -> float:
        return self.start + self.seconds

    def passed(self) -> bool:
        return time.monotonic() > self.ends

    def error(self, doing: str, location: Location | None = None) -> WallTimeError:
        """The error of a command stopped by this deadline while ``doing`` something."""
        return WallTimeError(f"the command took more than its wall-time limit of {self.seconds:g} s ({self.source}): {doing}", location)


_CURRENT: ContextVar[Deadline | None] = ContextVar("analogsim_deadline", default=None)


def limit_of(value, source: str, unit: str) -> float | None:
    """A limit as given to ``source`` (a wall time, a memory budget): a finite number of
    ``unit``, at least 0; None for 0 (no limit).  One error naming ``source`` otherwise."""
    given = f"{source}{value!r}" if source.endswith("=") else f"{source} {value!r}"  # (an argument, an option)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise RunError(f"{given}: expected a number of {unit} (0: no limit)") from None
    if not (number >= 0 and math.isfinite(number)):
        raise RunError(f"{given}: expected a finite number of {unit}, at least 0 (0: no limit)")
    return number or None


@contextmanager
def deadline(seconds, source: str = "--timeout"):
    """Within the block, the loops that may run long stop after ``seconds`` of wall
    time (None or 0: no limit of this block's own; an enclosing deadline still holds)."""
    limit = None if seconds is None else limit_of(seconds, source, "seconds")
    outer = _CURRENT.get()
    mine = Deadline(limit, time.monotonic(), source) if limit is not None else None
    if mine is None or (outer is not None and outer.ends <= mine.ends):
        mine = outer
    token = _CURRENT.set(mine)
    try:
        yield mine
    finally:
        _CURRENT.reset(token)


def current() -> Deadline | None:
    """The deadline in force, if any."""
    return _CURRENT.get()


def check(doing: str, location: Location | None = None) -> None:
    """Raise :class:`WallTimeError` if the deadline in force has passed (``doing``: what for)."""
    limit = _CURRENT.get()
    if limit is not None and limit.passed():
        raise limit.error(doing, location)
