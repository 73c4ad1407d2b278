"""Problem → problem-file text (the inverse of the parser).

The text is self-contained: tables are written inline, params replaced by
:meth:`Problem.with_params` are written as their numbers, and everything
else as it was written.  Parsing the output gives the same problem.
"""

from __future__ import annotations

from .grammar import STATEMENTS
from .model import Problem
from .names import prime_name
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

__all__ = ["format_problem", "format_statement"]


def format_problem(problem: Problem) -> str:
    """The problem as problem-file text, one statement per line."""
    lines = []
    for st in problem.statements:
        if isinstance(st, ParamStatement) and st.name in problem.overrides:
            lines.append(f"param {st.name} = {float(problem.overrides[st.name])!r}")
        else:
            lines.append(format_statement(st))
    return "\n".join(lines) + "\n"


def format_statement(st: Statement) -> str:
    """One statement as text (an inline table takes several lines)."""
    if isinstance(st, TitleStatement):
        return f"title {st.text}"
    if isinstance(st, IndependentStatement):
        unit = f" unit={st.unit}" if st.unit else ""
        return f"independent {st.name}{unit} from={st.start.text} to={st.stop.text}"
    if isinstance(st, ParamStatement):
        return f"param {st.name} = {st.value.text}"
    if isinstance(st, VarStatement):
        unit = f" unit={st.unit}" if st.unit else ""
        mx = f" max={st.max.text}" if st.max is not None else ""
        return f"var {st.name}{unit}{mx}"
    if isinstance(st, (MaxStatement, InitStatement, EqStatement)):
        keyword = {MaxStatement: "max", InitStatement: "init", EqStatement: "eq"}[type(st)]
        return f"{keyword} {prime_name(st.name, st.order)} = {st.value.text}"
    if isinstance(st, TableStatement):
        unit = f" unit={st.unit}" if st.unit else ""
        rows = [f"  {x!r} {y!r}" for x, y in zip(st.x, st.y)]
        return "\n".join([f"table {st.name}{unit}", *rows, "end"])
    if isinstance(st, FunctionStatement):
        return f"function {st.name}({st.argument}) = {st.value.text}"
    if isinstance(st, OutputStatement):
        unit = f" unit={st.unit}" if st.unit else ""
        mx = f" max={st.max.text}" if st.max is not None else ""
        return f"output {st.name} = {st.value.text}{unit}{mx}"
    raise TypeError(f"not a problem statement: {st!r} (statements: {', '.join(STATEMENTS)})")
