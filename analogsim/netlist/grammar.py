"""The patchboard grammar, as a table of rules.

One row per statement keyword, plus one row per element kind (taken from
:mod:`analogsim.elements`).  The generic parser in :mod:`.parser` reads a line
by looking up its first word here and binding the remaining words to the
row's fields; ``docs/patchboard-format.md`` shows this table (a test keeps
the two in step).  The rows build on :mod:`analogsim.io.grammar`, which the
problem-file grammar shares.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..elements import ELEMENTS
from ..io.grammar import MAX_FILE_BYTES, MAX_STATEMENTS, MAX_TABLE_POINTS, Field, StatementRule, rule_table

__all__ = [
    "Field",
    "StatementRule",
    "BoardRule",
    "STATEMENTS",
    "ELEMENT_FORM",
    "FILE_EXTENSION",
    "NAME_RE",
    "NET_RE",
    "DESIGNATOR_RE",
    "MAX_FILE_BYTES",
    "MAX_STATEMENTS",
    "MAX_TABLE_POINTS",
    "MAX_INCLUDE_DEPTH",
    "MAX_INPUTS",
    "MAX_CONNECTIONS",
]

#: The one extension of patchboard files.
FILE_EXTENSION = ".board"

# Resource limits: besides those every file keeps (MAX_FILE_BYTES, MAX_STATEMENTS,
# MAX_TABLE_POINTS, from analogsim.io.grammar), a board's own.
#: How deep `include`s may nest (a block including a block ...).
MAX_INCLUDE_DEPTH = 8
#: Inputs of one element, and input connections of a whole board (blocks included).
MAX_INPUTS = 256
MAX_CONNECTIONS = 20_000

NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}\Z")
# nets are labels, written as on a diagram: "x", "-x", "x'", "-h.bar"; no arithmetic
NET_RE = re.compile(r"[A-Za-z+\-][A-Za-z0-9_'.+\-]{0,63}\Z")
DESIGNATOR_RE = re.compile(r"[A-Za-z]{1,3}[0-9]{1,4}[A-Za-z]?\Z")


@dataclass(frozen=True)
class BoardRule(StatementRule):
    """A board statement: its words, bound in order (field types: name, net,
    expr, number, text, path, word); ``block`` is the rule of the lines of a
    block it opens."""

    fields: tuple[Field, ...] = ()

    @property
    def form(self) -> str:
        parts = [self.keyword]
        for f in self.fields:
            word = f"{f.name}=…" if f.keyword else f.name.upper()
            if f.type == "text":
                word += "…"
            parts.append(f.shown(word))
        return " ".join(parts)


STATEMENTS: dict[str, BoardRule] = rule_table(
    (
        BoardRule(
            "title",
            "what the board computes",
            "title Harmonic oscillator x'' = -x",
            fields=(Field("text", "text", doc="free text to the end of the line"),),
        ),
        BoardRule(
            "profile",
            "the machine the board is patched for (default ideal)",
            "profile reac",
            fields=(Field("name", "name", doc="a machine profile: ideal, reac"),),
        ),
        BoardRule(
            "operate",
            "how long OP mode lasts (the default of `run --until`)",
            "operate 62.83",
            fields=(Field("seconds", "expr", doc="machine seconds (number or formula of params)"),),
        ),
        BoardRule(
            "time",
            "the time scale: t_problem = start + per_second · t_machine",
            "time km per_second=0.1 start=2",
            fields=(
                Field("unit", "word", doc="unit of the problem's independent variable"),
                Field("per_second", "number", False, "problem units per machine second (default 1)", True),
                Field("start", "number", False, "problem value at machine time 0 (default 0)", True),
            ),
        ),
        BoardRule(
            "problem",
            "the equations in problem units this board implements (for `check`)",
            "problem harmonic_oscillator.problem",
            fields=(Field("path", "path", doc="a .problem file, relative to the board"),),
        ),
        BoardRule(
            "param",
            "a board parameter, usable in settings and changed with `--set NAME=VALUE`",
            "param h1 = 7",
            fields=(
                Field("name", "name"),
                Field("=", "word", doc="a literal ="),
                Field("expr", "text", doc="a formula of numbers and earlier params"),
            ),
        ),
        BoardRule(
            "channel",
            "a recorder channel (probe)",
            "channel x x scale=1 unit=m",
            fields=(
                Field("name", "name", doc="recorder channel name"),
                Field("net", "net", doc="the net it records"),
                Field("scale", "number", False, "problem units per machine unit (default 1; negative reverses the pen)", True),
                Field("unit", "word", False, "problem unit of the channel", True),
                Field("var", "word", False, "problem variable (or derivative, x') it shows (default: its name)", True),
            ),
        ),
        BoardRule(
            "table",
            "a function table in machine units; inline rows `X Y` follow until `end`",
            "table a0bar file=wind.csv x=altitude_km y=a0 xscale=0.05 yscale=20",
            block="X Y (two numbers a row), closed by a line `end`",
            fields=(
                Field("name", "name"),
                Field("file", "path", False, "CSV beside the board; without it, an inline block follows", True),
                Field("x", "word", False, "CSV column of the breakpoints (default: first)", True),
                Field("y", "word", False, "CSV column of the values (default: second)", True),
                Field("xscale", "number", False, "factor taking CSV x to machine units (default 1)", True),
                Field("yscale", "number", False, "factor taking CSV y to machine units (default 1)", True),
            ),
        ),
        BoardRule(  # parsed by _BoardParser.on_include (its bindings are free-form)
            "include",
            "a block: another board's elements placed here, prefixed, its nets connected and params set "
            "(params become PREFIX_NAME)",
            "include X1 blocks/oscillator.board x=theta w=2*pi",
            fields=(
                Field("prefix", "name", doc="instance name: the block's designators and nets become PREFIX.A1, PREFIX.x"),
                Field("path", "path", doc="the block: a .board file beside the board (its headers and channels are not used)"),
                Field(
                    "bindings",
                    "text",
                    False,
                    "NET=NET connects a block net to a net of this board (every net the block reads but does "
                    "not drive must be connected); PARAM=FORMULA sets a block param (a formula of this board's params)",
                ),
            ),
        ),
    )
)

#: The form of an element line (every line whose first word is a designator).
ELEMENT_FORM = "DESIGNATOR KIND OUTPUT [INPUT[*GAIN]]… [KEY=VALUE]…"

ELEMENT_KINDS = ELEMENTS
