"""The statements of a problem file, as immutable objects.

The parser turns each line (or inline table block) into one of these; the
builder (:mod:`.build`) turns the statements into a :class:`~.model.Problem`.
Every statement remembers where it came from (``location``; ``at(field)``
gives the column of one of its fields).  Locations take no part in
comparisons, so two files that say the same thing have equal statements.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import Location
from .formula import Formula

__all__ = [
    "Statement",
    "TitleStatement",
    "IndependentStatement",
    "ParamStatement",
    "VarStatement",
    "MaxStatement",
    "InitStatement",
    "TableStatement",
    "FunctionStatement",
    "EqStatement",
    "OutputStatement",
]


@dataclass(frozen=True, kw_only=True)
class Statement:
    """Base of all statements: where it is, and where its fields are."""

    location: Location = field(default=Location(), compare=False)
    cols: tuple[tuple[str, int], ...] = field(default=(), compare=False, repr=False)

    @property
    def path(self) -> str | None:
        return self.location.path

    @property
    def line(self) -> int | None:
        return self.location.line

    @property
    def col(self) -> int | None:
        return self.location.col

    def at(self, name: str) -> Location:
        """Location of field ``name`` (the statement's own location if unknown)."""
        for key, col in self.cols:
            if key == name:
                return Location(self.location.path, self.location.line, col)
        return self.location


@dataclass(frozen=True, kw_only=True)
class TitleStatement(Statement):
    text: str


@dataclass(frozen=True, kw_only=True)
class IndependentStatement(Statement):
    name: str
    start: Formula
    stop: Formula
    unit: str = ""


@dataclass(frozen=True, kw_only=True)
class ParamStatement(Statement):
    name: str
    value: Formula


@dataclass(frozen=True, kw_only=True)
class VarStatement(Statement):
    name: str
    unit: str = ""
    max: Formula | None = None


@dataclass(frozen=True, kw_only=True)
class MaxStatement(Statement):
    name: str
    order: int
    value: Formula


@dataclass(frozen=True, kw_only=True)
class InitStatement(Statement):
    name: str
    order: int
    value: Formula


@dataclass(frozen=True, kw_only=True)
class TableStatement(Statement):
    """A table with its points already read (from its CSV file or inline block)."""

    name: str
    x: tuple[float, ...] = ()
    y: tuple[float, ...] = ()
    unit: str = ""
    file: str | None = None
    x_column: str | None = None
    y_column: str | None = None
    source: str | None = field(default=None, compare=False)  # resolved CSV path


@dataclass(frozen=True, kw_only=True)
class FunctionStatement(Statement):
    name: str
    argument: str
    value: Formula


@dataclass(frozen=True, kw_only=True)
class EqStatement(Statement):
    name: str
    order: int
    value: Formula


@dataclass(frozen=True, kw_only=True)
class OutputStatement(Statement):
    """``output NAME = EXPR [unit=U] [max=M]``: an algebraic output of the state."""

    name: str
    value: Formula
    unit: str = ""
    max: Formula | None = None
