"""The problem-file grammar, as a table of rules.

One :class:`ProblemRule` per keyword (built on
:class:`analogsim.io.grammar.StatementRule`, which the board grammar shares).
The generic parser in :mod:`.parser` looks up a line's first word here and
reads the rest of the line as the rule's head fields, then either ``= EXPR``
(``value``) or ``key=value`` options.  ``docs/problem-format.md`` shows
:func:`rules_markdown` (a test keeps the two in step).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..io.grammar import MAX_FILE_BYTES, MAX_STATEMENTS, Field, StatementRule, markdown_cell, rule_table
from .statements import (
    EqStatement,
    FunctionStatement,
    IndependentStatement,
    InitStatement,
    MaxStatement,
    OutputStatement,
    ParamStatement,
    Statement,
    TableStatement,
    TitleStatement,
    VarStatement,
)

__all__ = [
    "Field",
    "StatementRule",
    "ProblemRule",
    "STATEMENTS",
    "FILE_EXTENSION",
    "MAX_FILE_BYTES",
    "MAX_STATEMENTS",
    "FIELD_TYPES",
    "DERIVATIVE",
    "rules_markdown",
    "field_types_markdown",
]

#: The one extension of problem files.
FILE_EXTENSION = ".problem"
# Resource limits (a problem of the period fitted on a page): MAX_FILE_BYTES and
# MAX_STATEMENTS, those of every file (analogsim.io.grammar).

#: What each field type accepts.
FIELD_TYPES: dict[str, str] = {
    "name": "a new name: ASCII letter, then letters, digits, `_`; no `__`; not a built-in function or constant",
    "ref": "a declared variable with primes for its derivative: `x`, `x'`, `x''` ...",
    "signature": "`NAME(ARG)`, ARG being the independent variable",
    "text": "free text to the end of the line",
    "expr": "an expression (see below); may contain spaces",
    "unit": "a unit, written without spaces: `m`, `m/s^2`, `N*s/m`, `rad/km`",
    "file": "a CSV path relative to the problem file, inside its folder",
    "column": "a CSV column: its header name or its number from 1",
}


@dataclass(frozen=True)
class ProblemRule(StatementRule):
    """A problem-file statement: its head fields, then ``= EXPR`` (``value``)
    and/or ``key=value`` options, read into a ``statement``."""

    statement: type[Statement] = Statement
    head: tuple[Field, ...] = ()
    value: Field | None = None  # "= EXPR" after the head
    options: tuple[Field, ...] = ()  # key=value after the head
    repeat: str = "any number"  # "once", "at most once", "any number"

    @property
    def form(self) -> str:
        parts = [self.keyword]
        for f in self.head:
            parts.append(_HEAD_FORMS[f.type])
        if self.value is not None:
            parts.append("= EXPR")
        for f in self.options:
            parts.append(f.shown(f"{f.name}={f.type.upper()}"))
        return " ".join(parts)


#: The field type of a variable written with primes for a derivative (``x''``).
DERIVATIVE = "ref"

_HEAD_FORMS = {"name": "NAME", DERIVATIVE: "NAME'…", "signature": "NAME(ARG)", "text": "TEXT…"}

_NAME = Field("name", "name", doc="the name being declared")
_REF = Field("name", DERIVATIVE, doc="variable and derivative order (primes)")

STATEMENTS: dict[str, ProblemRule] = rule_table(
    (
        ProblemRule(
            "title",
            "a one-line description of the problem",
            "title Damped mass-spring oscillator",
            statement=TitleStatement,
            head=(Field("text", "text", doc="the title"),),
            repeat="at most once",
        ),
        ProblemRule(
            "independent",
            "the independent variable (time, altitude ...) and the range to solve over, from < to",
            "independent t unit=s from=0 to=20",
            statement=IndependentStatement,
            head=(_NAME,),
            options=(
                Field("unit", "unit", False, "its unit (default: none)"),
                Field("from", "expr", True, "start of the range (numbers and params)", attr="start"),
                Field("to", "expr", True, "end of the range, greater than from", attr="stop"),
            ),
            repeat="once",
        ),
        ProblemRule(
            "param",
            "a named constant; its expression may use numbers, pi, e and params declared above it",
            "param w = 2*pi*0.5",
            statement=ParamStatement,
            head=(_NAME,),
            value=Field("value", "expr", doc="its value"),
        ),
        ProblemRule(
            "var",
            "a dependent variable; its order comes from its eq",
            "var x unit=m max=1",
            statement=VarStatement,
            head=(_NAME,),
            options=(
                Field("unit", "unit", False, "its unit (default: none)"),
                Field("max", "expr", False, "estimated maximum magnitude of the variable (numbers and params)"),
            ),
        ),
        ProblemRule(
            "max",
            "estimated maximum magnitude of a derivative, for derivatives 0 .. n of a variable of order n",
            "max x' = 2",
            statement=MaxStatement,
            head=(_REF,),
            value=Field("value", "expr", doc="a positive number (numbers and params)"),
        ),
        ProblemRule(
            "init",
            "initial value of a variable or of a derivative below its order (default 0)",
            "init x' = 0",
            statement=InitStatement,
            head=(_REF,),
            value=Field("value", "expr", doc="numbers and params"),
        ),
        ProblemRule(
            "table",
            "a piecewise-linear coefficient of the independent variable, constant beyond its ends; "
            "with file= the points come from a CSV file, without it from the lines up to `end`",
            "table a0 file=coeffs.csv x=altitude_km y=a0",
            statement=TableStatement,
            head=(_NAME,),
            options=(
                Field("file", "file", False, "CSV file beside the problem file"),
                Field("x", "column", False, "column of x (default: the first)", attr="x_column"),
                Field("y", "column", False, "column of y (default: the second)", attr="y_column"),
                Field("unit", "unit", False, "unit of the values (default: none)"),
            ),
            block="inline form: lines of two numbers `x y` (or `x, y`), then a line `end`",
        ),
        ProblemRule(
            "function",
            "a coefficient given by an expression of the independent variable",
            "function u(t) = sin(2*t)",
            statement=FunctionStatement,
            head=(Field("name", "signature", doc="name and argument"),),
            value=Field("value", "expr", doc="numbers, params, the argument, tables and functions declared above"),
        ),
        ProblemRule(
            "eq",
            "the equation of one variable: its highest derivative on the left; one per variable",
            "eq x'' = -2*zeta*w*x' - w**2*x + u(t)",
            statement=EqStatement,
            head=(_REF,),
            value=Field(
                "value",
                "expr",
                doc="params, the independent variable, variables and their derivatives below their order, "
                "table and function calls",
            ),
        ),
        # outputs (issue 13): algebraic combinations of the state, e.g. a bending moment
        ProblemRule(
            "output",
            "an algebraic output: a named expression of the state, not a state itself; the exact solver traces it "
            "and a scaled board forms it with a summer",
            "output BM = 2*x + x'",
            statement=OutputStatement,
            head=(_NAME,),
            value=Field(
                "value",
                "expr",
                doc="as the right side of an eq: params, the independent variable, variables and their derivatives "
                "below their order, table and function calls; it runs to the first option",
            ),
            options=(
                Field("unit", "unit", False, "its unit (default: none)"),
                Field("max", "expr", False, "estimated maximum magnitude (numbers and params)"),
            ),
        ),
    )
)


def rules_markdown() -> str:
    """The statement table of ``docs/problem-format.md``."""
    lines = [
        "| keyword | form | fields | meaning | how often | example |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for rule in STATEMENTS.values():
        fields = []
        for f in rule.head:
            fields.append(f"{_HEAD_FORMS[f.type]} ({f.type}): {f.doc}")
        if rule.value is not None:
            fields.append(f"EXPR: {rule.value.doc}")
        for f in rule.options:
            need = "required" if f.required else "optional"
            fields.append(f"`{f.name}=` ({f.type}, {need}): {f.doc}")
        meaning = rule.doc + (f"; {rule.block}" if rule.block else "")
        lines.append(
            f"| `{rule.keyword}` | `{rule.form}` | {markdown_cell('<br>'.join(fields))} | {markdown_cell(meaning)} | {rule.repeat} "
            f"| `{rule.example}` |"
        )
    return "\n".join(lines)


def field_types_markdown() -> str:
    """The field-type table of ``docs/problem-format.md``."""
    lines = ["| type | accepts |", "| --- | --- |"]
    lines += [f"| {name} | {markdown_cell(doc)} |" for name, doc in FIELD_TYPES.items()]
    return "\n".join(lines)
