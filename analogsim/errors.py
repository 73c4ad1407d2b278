"""The exception hierarchy.

Everything a user can cause (a bad file, a bad option, a board the machine
cannot run) raises a subclass of :class:`AnalogsimError`, which carries the
location it is about.  The command line prints ``str(error)`` -- one line,
``FILE:LINE:COL: error: message`` -- and exits with status 2.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "Location",
    "AnalogsimError",
    "ParseError",
    "BoardError",
    "ProblemError",
    "ExpressionError",
    "ProfileError",
    "RunError",
    "Diagnostic",
    "DiagnosticsError",
    "did_you_mean",
    "counted",
]


@dataclass(frozen=True)
class Location:
    """Where a statement came from: file, 1-based line and column."""

    path: str | None = None
    line: int | None = None
    col: int | None = None

    def __str__(self) -> str:
        parts = [self.path or "<board>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.col is not None:
                parts.append(str(self.col))
        return ":".join(parts)


class AnalogsimError(Exception):
    """Base of every error a user can cause.

    ``path``, ``line`` and ``col`` say where; ``message`` says what is wrong
    and, where it helps, what was expected.
    """

    def __init__(self, message: str, location: Location | None = None):
        self.message = message
        self.location = location or Location()
        super().__init__(str(self))

    @property
    def path(self) -> str | None:
        return self.location.path

    @property
    def line(self) -> int | None:
        return self.location.line

    @property
    def col(self) -> int | None:
        return self.location.col

    def __str__(self) -> str:
        if self.location.path is None and self.location.line is None:
            return f"error: {self.message}"
        return f"{self.location}: error: {self.message}"


def did_you_mean(word: str, choices, quote: str = "'", suffix: str = "") -> str:
    """`` (did you mean 'int'?)`` for the choice closest to ``word`` (difflib's ratio), or ``""``.

    Of equally close choices, one with the same letters wins (``itn``: ``int``, not ``inv``),
    then the first given."""
    import difflib

    word = str(word)
    scored = []
    for k, choice in enumerate(dict.fromkeys(str(c) for c in choices)):
        ratio = difflib.SequenceMatcher(None, word, choice).ratio()
        if ratio >= 0.6:
            scored.append((-ratio, sorted(choice) != sorted(word), k, choice))
    return f" (did you mean {quote}{min(scored)[3]}{suffix}{quote}?)" if scored else ""


def counted(n: int, word: str) -> str:
    """``1 input``, ``2 inputs``: a count and its noun, for messages."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


class ParseError(AnalogsimError):
    """A line of a file does not follow its grammar."""


class ExpressionError(AnalogsimError):
    """An expression uses something outside the whitelist, or cannot be evaluated."""


class BoardError(AnalogsimError):
    """A board is well formed but wrong: unknown nets, loops, limits."""


class ProblemError(AnalogsimError):
    """A problem file is well formed but cannot be solved or scaled."""


class ProfileError(AnalogsimError):
    """An unknown machine profile, or a board beyond what a profile offers."""


class RunError(AnalogsimError):
    """The solver could not carry a run through (NaN, divergence, step limit)."""


@dataclass(frozen=True)
class Diagnostic:
    """One finding of a check pass."""

    severity: str  # "error" or "warning"
    message: str
    location: Location = Location()

    def __str__(self) -> str:
        return f"{self.location}: {self.severity}: {self.message}"


class DiagnosticsError(BoardError):
    """A check pass found errors; all its diagnostics travel together."""

    def __init__(self, diagnostics: list[Diagnostic]):
        self.diagnostics = list(diagnostics)
        first = next(d for d in self.diagnostics if d.severity == "error")
        super().__init__(first.message, first.location)

    def __str__(self) -> str:
        return "\n".join(str(d) for d in self.diagnostics if d.severity == "error")
