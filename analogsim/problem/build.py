"""Statements → :class:`~.model.Problem`: the checks that span statements.

The builder is a checklist of small passes, each raising the first error it
finds with the location of the offending field:

1. declarations: one namespace for the independent variable, params,
   variables, tables and functions; ``title`` at most once, ``independent``
   exactly once;
2. params, in file order (each may use those above it), with overrides;
3. the independent range;
4. equations: one per variable, for declared variables only, order >= 1;
5. maxima and initial values, against each variable's order;
6. tables and functions (functions may call tables and functions above them);
7. the right sides of the equations: every name known, no derivative at or
   above its variable's order;
8. the right-hand side, compiled once.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..errors import ExpressionError, Location, ProblemError, did_you_mean
from ..expr import CONSTANTS
from .compiled import compile_expr
from .formula import Formula
from .model import Function, Independent, Output, Problem, ResolvedSystem, Variable
from .names import call_name, derivative_name, prime_name, split_name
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
from .tables import Table

__all__ = ["build_problem"]

_KINDS = {
    IndependentStatement: "the independent variable",
    ParamStatement: "a param",
    VarStatement: "a variable",
    TableStatement: "a table",
    FunctionStatement: "a function",
    OutputStatement: "an output",
}


def build_problem(
    statements: tuple[Statement, ...], path: str = "<string>", overrides: Mapping[str, float] | None = None
) -> Problem:
    """Check ``statements`` against each other and build the :class:`Problem`.

    ``overrides`` replace params by value (see :meth:`Problem.with_params`).

    Raises
    ------
    ProblemError, ExpressionError
        for the first inconsistency, located at the offending field.
    """
    return _Builder(tuple(statements), path, dict(overrides or {})).build()


class _Builder:
    def __init__(self, statements, path, overrides):
        self.statements = statements
        self.path = path
        self.overrides = overrides
        self.declared: dict[str, Statement] = {}

    def build(self) -> Problem:
        title = self.declarations()
        params = self.params()
        independent = self.independent_range(params)
        orders, eqs = self.orders()
        variables = self.variables(params, orders)
        tables = self.tables()
        functions = self.functions()
        equations = self.equations(eqs, variables)
        outputs = self.outputs(params, variables)
        system = self.system(params, variables, tables, functions, equations, outputs)
        return Problem(
            title=title,
            independent=independent,
            params=params,
            variables=variables,
            equations={name: f.expr for name, f in equations.items()},
            formulas=equations,
            tables=tables,
            functions=functions,
            statements=self.statements,
            path=self.path,
            overrides=self.overrides,
            outputs=outputs,
            resolved=system,
        )

    def of(self, kind: type) -> list:
        return [s for s in self.statements if isinstance(s, kind)]

    # 1 ---------------------------------------------------------------------
    def declarations(self) -> str:
        for st in self.statements:
            kind = _KINDS.get(type(st))
            if kind is None:
                continue
            first = self.declared.get(st.name)
            if first is not None:
                raise ProblemError(
                    f"{st.name!r} is already declared as {_KINDS[type(first)]} at line {first.line}; "
                    "the independent variable, params, variables, tables and functions need distinct names",
                    st.at("name"),
                )
            self.declared[st.name] = st
        titles = self.of(TitleStatement)
        if len(titles) > 1:
            raise ProblemError(f"second title (the first is at line {titles[0].line}); expected at most one", titles[1].location)
        independents = self.of(IndependentStatement)
        if not independents:
            raise ProblemError(
                "no independent statement: expected one such as 'independent t unit=s from=0 to=10'", self.first_location()
            )
        if len(independents) > 1:
            raise ProblemError(
                f"second independent statement (the first is at line {independents[0].line}); expected exactly one",
                independents[1].location,
            )
        self.ind = independents[0]
        if not self.of(VarStatement):
            raise ProblemError("no variables: expected at least one 'var NAME' with its 'eq'", self.first_location())
        return titles[0].text if titles else ""

    def first_location(self) -> Location:
        return self.statements[0].location if self.statements else Location(self.path)

    def kind(self, name: str) -> str | None:
        st = self.declared.get(name)
        return _KINDS[type(st)] if st is not None else None

    # 2 ---------------------------------------------------------------------
    def params(self) -> dict[str, float]:
        names = {s.name for s in self.of(ParamStatement)}
        for name, value in self.overrides.items():
            if name not in names:
                known = ", ".join(sorted(names)) or "none"
                raise ProblemError(f"cannot override {name!r}: it is not a param (the params are: {known})", Location(self.path))
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
                raise ProblemError(f"override {name}={value!r}: expected a finite number", Location(self.path))
        values: dict[str, float] = {}
        for st in self.of(ParamStatement):
            context = f"param {st.name!r}"
            for n in st.value.names:
                if n in CONSTANTS or n in values:
                    continue
                later = self.declared.get(n)
                if isinstance(later, ParamStatement):
                    why = (
                        f"{context} uses itself" if later is st else f"{context} uses {n!r}, which is declared below it (line {later.line})"
                    )
                    raise ExpressionError(f"{why}; a param may use only numbers, pi, e and params declared above it", st.value.location_of(n))
                self.unknown(st.value, n, context, "numbers, pi, e and params declared above it")
            values[st.name] = float(self.overrides[st.name]) if st.name in self.overrides else _value(st.value, values, context)
        return values

    def constant(self, formula: Formula, params: dict, context: str) -> float:
        """Value of a formula that may use numbers and params only."""
        for n in formula.names:
            if n not in CONSTANTS and n not in params:
                self.unknown(formula, n, context, "numbers, pi, e and params")
        return _value(formula, params, context)

    def unknown(self, formula: Formula, name: str, context: str, expected: str):
        """Raise the error for ``name``, which ``context`` does not allow."""
        shown = self.shown(name)
        kind, base, _ = split_name(name)
        where = formula.location_of(name)
        declared_as = self.kind(base)
        if kind == "derivative" and declared_as is not None and not isinstance(self.declared[base], VarStatement):
            raise ExpressionError(f"{shown} in {context}: {base!r} is {declared_as}, and only variables have derivatives", where)
        if declared_as is not None:
            raise ExpressionError(f"{shown} ({declared_as}) cannot be used in {context}: expected {expected}", where)
        what = f"unknown variable {base!r} (in {shown})" if kind == "derivative" else f"unknown name {shown!r}"
        hint = did_you_mean(base, [*self.declared, *CONSTANTS])
        raise ExpressionError(f"{what} in {context}{hint}: expected {expected}", where)

    def shown(self, name: str) -> str:
        kind, base, order = split_name(name)
        if kind == "call":
            return f"{base}({self.ind.name})"
        return prime_name(base, order)

    # 3 ---------------------------------------------------------------------
    def independent_range(self, params) -> Independent:
        st = self.ind
        start = self.constant(st.start, params, "from=")
        stop = self.constant(st.stop, params, "to=")
        if not stop > start:
            raise ProblemError(
                f"the range of {st.name!r} is from={start!r} to={stop!r}: expected to= greater than from=", st.at("stop")
            )
        return Independent(st.name, st.unit, start, stop, st.location)

    # 4 ---------------------------------------------------------------------
    def orders(self) -> tuple[dict[str, int], dict[str, EqStatement]]:
        eqs: dict[str, EqStatement] = {}
        for st in self.of(EqStatement):
            decl = self.declared.get(st.name)
            if decl is None:
                raise ProblemError(
                    f"eq for undeclared variable {st.name!r}: expected a 'var {st.name}' statement", st.at("name")
                )
            if not isinstance(decl, VarStatement):
                raise ProblemError(
                    f"eq for {st.name!r}, which is {self.kind(st.name)} (line {decl.line}), not a variable", st.at("name")
                )
            if st.order == 0:
                raise ProblemError(
                    f"eq {st.name} = ...: the left side must be the highest derivative, {st.name}' or higher", st.at("name")
                )
            if st.name in eqs:
                raise ProblemError(
                    f"second eq for {st.name!r} (the first is at line {eqs[st.name].line}); expected one eq per variable",
                    st.location,
                )
            eqs[st.name] = st
        for st in self.of(VarStatement):
            if st.name not in eqs:
                raise ProblemError(
                    f"variable {st.name!r} has no eq: expected a line such as eq {st.name}' = ... or eq {st.name}'' = ...",
                    st.at("name"),
                )
        return {name: st.order for name, st in eqs.items()}, eqs

    # 5 ---------------------------------------------------------------------
    def variables(self, params, orders) -> dict[str, Variable]:
        maxima = {s.name: {k: None for k in range(orders[s.name] + 1)} for s in self.of(VarStatement)}
        max_from: dict[tuple[str, int], Statement] = {}
        for st in self.of(VarStatement):
            if st.max is not None:
                maxima[st.name][0] = self.positive(st.max, params, f"max= of {st.name!r}")
                max_from[st.name, 0] = st
        for st in self.of(MaxStatement):
            n = self.order_of(st, orders, "max")
            if st.order > n:
                raise ProblemError(
                    f"max {prime_name(st.name, st.order)}: {st.name!r} is of order {n} (its eq gives "
                    f"{prime_name(st.name, n)}), so maxima go up to {prime_name(st.name, n)}",
                    st.at("name"),
                )
            if (st.name, st.order) in max_from:
                raise ProblemError(
                    f"second maximum for {prime_name(st.name, st.order)} (the first is at line "
                    f"{max_from[st.name, st.order].line}); expected one",
                    st.location,
                )
            max_from[st.name, st.order] = st
            maxima[st.name][st.order] = self.positive(st.value, params, f"max {prime_name(st.name, st.order)}")
        initial = {s.name: [0.0] * orders[s.name] for s in self.of(VarStatement)}
        init_from: dict[tuple[str, int], Statement] = {}
        for st in self.of(InitStatement):
            n = self.order_of(st, orders, "init")
            if st.order >= n:
                given = ", ".join(prime_name(st.name, k) for k in range(n))
                raise ProblemError(
                    f"init {prime_name(st.name, st.order)}: {st.name!r} is of order {n} (its eq gives "
                    f"{prime_name(st.name, n)}), so its initial values are {given} only",
                    st.at("name"),
                )
            if (st.name, st.order) in init_from:
                raise ProblemError(
                    f"second init for {prime_name(st.name, st.order)} (the first is at line "
                    f"{init_from[st.name, st.order].line}); expected one",
                    st.location,
                )
            init_from[st.name, st.order] = st
            initial[st.name][st.order] = self.constant(st.value, params, f"init {prime_name(st.name, st.order)}")
        return {
            s.name: Variable(s.name, s.unit, orders[s.name], maxima[s.name], tuple(initial[s.name]), s.location)
            for s in self.of(VarStatement)
        }

    def order_of(self, st, orders, keyword) -> int:
        decl = self.declared.get(st.name)
        if not isinstance(decl, VarStatement):
            what = f"undeclared variable {st.name!r}" if decl is None else f"{st.name!r}, which is {self.kind(st.name)}"
            raise ProblemError(f"{keyword} for {what}: expected a variable declared with 'var'", st.at("name"))
        return orders[st.name]

    def positive(self, formula: Formula, params, context: str) -> float:
        value = self.constant(formula, params, context)
        if not value > 0:
            raise ProblemError(
                f"{context} is {value!r}: expected a positive number (an estimated maximum magnitude)", formula.location
            )
        return value

    # 6 ---------------------------------------------------------------------
    def tables(self) -> dict[str, Table]:
        return {
            s.name: Table(s.name, s.x, s.y, s.unit, s.location, s.source) for s in self.of(TableStatement)
        }

    def functions(self) -> dict[str, Function]:
        out: dict[str, Function] = {}
        ind = self.ind.name
        for st in self.of(FunctionStatement):
            if st.argument != ind:
                raise ProblemError(
                    f"function {st.name}({st.argument}): the argument must be the independent variable, "
                    f"{st.name}({ind}); tables and functions take only the independent variable",
                    st.at("argument"),
                )
            context = f"function {st.name!r}"
            for n in st.value.names:
                kind, base, _ = split_name(n)
                if n in CONSTANTS or n == ind or isinstance(self.declared.get(n), ParamStatement):
                    continue
                if kind == "call" and (base in out or isinstance(self.declared.get(base), TableStatement)):
                    continue
                if kind == "call" and isinstance(self.declared.get(base), FunctionStatement):
                    where = "itself" if base == st.name else f"{base!r}, which is declared below it (line {self.declared[base].line})"
                    raise ExpressionError(
                        f"{context} calls {where}; a function may call tables and functions declared above it",
                        st.value.location_of(n),
                    )
                self.unknown(st.value, n, context, f"numbers, params, {ind}, and calls of tables and functions above it")
            self.check_calls(st.value, context)
            out[st.name] = Function(st.name, st.argument, st.value.expr, st.value, st.location)
        return out

    def check_calls(self, formula: Formula, context: str) -> None:
        ind = self.ind.name
        for call in formula.calls:
            if call.argument != ind:
                raise ExpressionError(
                    f"{call.function}({call.argument}) in {context}: tables and functions take only the "
                    f"independent variable; write {call.function}({ind})",
                    Location(formula.location.path, formula.location.line, call.col),
                )

    # 7 ---------------------------------------------------------------------
    def equations(self, eqs: dict[str, EqStatement], variables: dict[str, Variable]) -> dict[str, Formula]:
        ind = self.ind.name
        out: dict[str, Formula] = {}
        expected = (
            f"params, {ind}, variables and their derivatives below their order, and calls of tables and functions"
        )
        for var in variables:  # declaration order, so the state layout follows it
            st = eqs[var]
            context = f"eq {prime_name(var, st.order)}"
            self.check_right_side(st, context, variables, expected)
            out[var] = st.value
        return out

    def check_right_side(self, st, context: str, variables: dict[str, Variable], expected: str) -> None:
        """The names of a right side (of an eq or an output): known, and no derivative at or above its order."""
        ind = self.ind.name
        for n in sorted(st.value.names):
            kind, base, order = split_name(n)
            decl = self.declared.get(base)
            if n in CONSTANTS or n == ind or isinstance(decl, ParamStatement) and kind == "name":
                continue
            if kind == "call" and isinstance(decl, (TableStatement, FunctionStatement)):
                continue
            if kind == "name" and isinstance(decl, (TableStatement, FunctionStatement)):
                raise ExpressionError(
                    f"{self.kind(base).split()[-1]} {base!r} used without its argument in {context}: write {base}({ind})",
                    st.value.location_of(n),
                )
            if kind == "call" and decl is not None:
                raise ExpressionError(
                    f"{base}({ind}) in {context}: {base!r} is {self.kind(base)}, not a table or function",
                    st.value.location_of(n),
                )
            if kind != "call" and isinstance(decl, VarStatement):
                n_order = variables[base].order
                if order < n_order:
                    continue
                allowed = ", ".join(prime_name(base, k) for k in range(n_order))
                raise ProblemError(
                    f"{prime_name(base, order)} on the right of {context}: {base!r} is of order {n_order} "
                    f"(its eq gives {prime_name(base, n_order)}), so a right side may use {allowed} only",
                    st.value.location_of(n),
                )
            if kind == "call":
                raise ExpressionError(
                    f"unknown table or function {base!r} in {context}: expected a table, a function, "
                    "or a built-in function (sin, cos, exp, ...)",
                    st.value.location_of(n),
                )
            self.unknown(st.value, n, context, expected)
        self.check_calls(st.value, context)

    # 7b (outputs) -----------------------------------------------------------
    def outputs(self, params, variables: dict[str, Variable]) -> dict[str, Output]:
        ind = self.ind.name
        expected = (
            f"params, {ind}, variables and their derivatives below their order, and calls of tables and functions "
            "(not other outputs)"
        )
        out: dict[str, Output] = {}
        for st in self.of(OutputStatement):
            self.check_right_side(st, f"output {st.name}", variables, expected)
            mx = self.positive(st.max, params, f"max= of output {st.name!r}") if st.max is not None else None
            out[st.name] = Output(st.name, st.unit, st.value.expr, st.value, mx, st.location)
        return out

    # 8 ---------------------------------------------------------------------
    def system(self, params, variables, tables, functions, equations, outputs=None) -> ResolvedSystem:
        ind = self.ind.name
        keys, chains, eq_rows = [], [], []
        for v in variables.values():
            offset = len(keys)
            keys.extend(derivative_name(v.name, k) for k in range(v.order))
            chains.extend((offset + k, offset + k + 1) for k in range(v.order - 1))
            eq_rows.append((offset + v.order - 1, equations[v.name].expr))
        known = set(params) | set(keys) | {ind} | {call_name(n) for n in [*tables, *functions]}
        calls = [(call_name(name), _table_call(table, ind)) for name, table in tables.items()]
        calls += [(call_name(name), compile_expr(f.expr, known)) for name, f in functions.items()]
        return ResolvedSystem(
            n=len(keys),
            independent=ind,
            params={k: np.float64(v) for k, v in params.items()},  # numpy semantics: 1/0 is inf, not an exception
            state_keys=tuple(keys),
            calls=tuple(calls),
            chains=tuple(chains),
            equations=tuple((i, compile_expr(expr, known)) for i, expr in eq_rows),
            outputs=tuple((name, compile_expr(o.expr, known)) for name, o in (outputs or {}).items()),
        )


def _value(formula: Formula, env: dict, context: str) -> float:
    try:
        return formula.expr.value(env)
    except ExpressionError as err:
        raise ExpressionError(f"{context}: {err.message}", err.location) from None


def _table_call(table: Table, independent: str):
    x, y = table.x, table.y
    return lambda env: _interp(env[independent], x, y)


def _interp(t, x, y):
    # np.interp returns a float for a scalar t; keep numpy scalars for uniform arithmetic
    return np.interp(t, x, y) if np.ndim(t) else np.float64(np.interp(t, x, y))
