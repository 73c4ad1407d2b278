"""What the line grammars of analogsim's files share.

A board (:mod:`analogsim.netlist.grammar`) and a problem file
(:mod:`analogsim.problem.grammar`) are both read line by line: a line's first
word is looked up in a table of :class:`StatementRule` rows and the rest of it
bound to the row's :class:`Field` s.  Each grammar subclasses the rule with
the shape of its own lines (and its own ``form``, the line as its docs show
it); the limits below are those both keep.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, TypeVar

from .files import MAX_FILE_BYTES
from .tables import MAX_TABLE_POINTS

__all__ = [
    "Field",
    "StatementRule",
    "rule_table",
    "markdown_cell",
    "MAX_FILE_BYTES",
    "MAX_STATEMENTS",
    "MAX_TABLE_POINTS",
]

#: Statements of one file (its size: MAX_FILE_BYTES; points of one table: MAX_TABLE_POINTS).
MAX_STATEMENTS = 5_000


@dataclass(frozen=True)
class Field:
    """One field of a statement.

    ``type`` names what it accepts, in the grammar's own words; ``keyword``
    marks a field written ``key=value`` where a grammar lists such fields among
    positional ones (a board's); ``attr`` is the attribute of the parsed
    statement it fills (default: its name).
    """

    name: str
    type: str
    required: bool = True
    doc: str = ""
    keyword: bool = False
    attr: str = ""

    @property
    def attribute(self) -> str:
        return self.attr or self.name

    def shown(self, word: str) -> str:
        """``word`` as a statement's form shows this field: bracketed when optional."""
        return word if self.required else f"[{word}]"


@dataclass(frozen=True)
class StatementRule:
    """One statement keyword: what it means, an example line and, when it opens
    a block of lines, what the block holds."""

    keyword: str
    doc: str
    example: str
    block: str = ""

    @property
    def form(self) -> str:
        """The line as the documentation shows it."""
        raise NotImplementedError


Rule = TypeVar("Rule", bound=StatementRule)


def rule_table(rules: Iterable[Rule]) -> dict[str, Rule]:
    """Keyword -> rule, in the order given; a keyword given twice is a mistake of the grammar."""
    table: dict[str, Rule] = {}
    for rule in rules:
        if rule.keyword in table:
            raise ValueError(f"statement {rule.keyword!r} defined twice")
        table[rule.keyword] = rule
    return table


def markdown_cell(text: str) -> str:
    """``text`` in a cell of a Markdown table (its ``|`` escaped)."""
    return text.replace("|", "\\|")
