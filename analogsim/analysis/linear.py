"""A linear time-varying problem with one input ``x`` and one output ``y``.

Two readings of a problem file give a :class:`LinearSystem`:

* :func:`analogsim.analysis.zadeh.linear_system` reads the output's own
  equation as operators, ``A(p, t) y = B(p, t) x`` (``alpha``, ``beta``): the
  form of the system function, whose input may be a variable and enter with
  its derivatives;
* :func:`analogsim.analysis.adjoint.linear_system` reads every equation as a
  row of ``s' = A(t) s + B(t) x`` (``a_terms``, ``b_terms``): the form of the
  adjoint, whose input is a table or function and whose output is one state.

A system holds the form it was read in; the other form's fields stay empty.
What does not depend on the form -- the problem, the input and the output,
the tables and functions the coefficients use and the corners of those
tables -- is answered the same way for both.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass

import numpy as np

from ..expr import Expr, parse_source
from ..problem import Problem
from ..problem.names import call_name, prime_name, split_name

__all__ = ["Coefficient", "LinearTerm", "LinearSystem", "dependencies", "needs_parentheses"]


@dataclass(frozen=True)
class Coefficient:
    """One coefficient ``α_k(t)`` or ``β_k(t)``: an expression of the independent variable.

    ``text`` is written as in a problem file (``a1(h)``, ``1 / (a + t)``);
    ``expr`` is the parsed expression with rewritten names (``a1__call``).
    """

    text: str
    expr: Expr

    @property
    def calls(self) -> frozenset[str]:
        """Tables and functions it calls (by name)."""
        return frozenset(split_name(n)[1] for n in self.expr.names if split_name(n)[0] == "call")

    @property
    def is_one(self) -> bool:
        return self.text == "1"


@dataclass(frozen=True)
class LinearTerm:
    """``coefficient · Π factors · (state or input)``: ``factors`` are call names
    (``a0__call``) and the independent variable; ``state`` the state's index,
    None for a term of the input."""

    coefficient: float
    factors: tuple[str, ...]
    state: int | None


def dependencies(problem: Problem, names) -> set[str]:
    """``names`` (tables and functions of ``problem``) and every table or function the functions among them call."""
    out, todo = set(), list(names)
    while todo:
        name = todo.pop()
        if name in out:
            continue
        out.add(name)
        if name in problem.functions:
            todo += [split_name(n)[1] for n in problem.functions[name].expr.names if split_name(n)[0] == "call"]
    return out


def needs_parentheses(text: str) -> bool:
    """Whether the expression ``text`` must be parenthesized to stand as a factor of a product."""
    try:
        node = parse_source(text, mode="eval").body
    except SyntaxError:
        return True
    return not isinstance(node, (ast.Name, ast.Call, ast.Constant))


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """A linear time-varying problem with the input ``input`` and the output ``output`` (as written: ``y``, ``y'``).

    The operator form ``A(p, t) y = B(p, t) x`` with ``A = Σ_{k<=n} α_k p^k``
    (α_n = 1), ``B = Σ_{k<=m} β_k p^k``: ``alpha[k]``/``beta[k]`` are
    :class:`Coefficient` or None where the problem has no such term, and
    their values come from the problem's params, tables and functions
    (:meth:`alpha_value`, :meth:`beta_value`).

    The state-space form ``s' = A s + B x``: ``keys`` and ``names`` are the
    state as rewritten (``y, s2, x__d1``) and as written (``y, s2, x'``);
    ``a_terms[i]`` and ``b_terms[i]`` the :class:`LinearTerm` of row i of ``A``
    and ``B``; ``warnings`` the terms left out as a deterministic forcing.
    """

    problem: Problem
    input: str
    output: str
    alpha: tuple = ()
    beta: tuple = ()
    input_is_variable: bool = False
    keys: tuple[str, ...] = ()
    names: tuple[str, ...] = ()
    a_terms: tuple[tuple[LinearTerm, ...], ...] = ()
    b_terms: tuple[tuple[LinearTerm, ...], ...] = ()
    warnings: tuple[str, ...] = ()

    # -- either form ---------------------------------------------------------------------------

    @property
    def independent(self):
        return self.problem.independent

    @property
    def span(self) -> tuple[float, float]:
        ind = self.problem.independent
        return float(ind.start), float(ind.stop)

    @property
    def calls(self) -> list[str]:
        """The tables and functions the coefficients use (names as declared), in declaration order."""
        used = dependencies(self.problem, self._direct_calls())
        return [n for n in [*self.problem.tables, *self.problem.functions] if n in used]

    def _direct_calls(self) -> set[str]:
        operators = {n for c in (*self.alpha, *self.beta) if c is not None for n in c.calls}
        rows = {split_name(f)[1] for rows in (self.a_terms, self.b_terms) for row in rows for t in row
                for f in t.factors if split_name(f)[0] == "call"}
        return operators | rows

    def tables_used(self, coefficients=None) -> set[str]:
        """The tables that ``coefficients`` (default: every coefficient of the system) use, directly or
        through functions."""
        if coefficients is None:
            used = self.calls
        else:
            used = dependencies(self.problem, {n for c in coefficients if c is not None for n in c.calls})
        return {n for n in used if n in self.problem.tables}

    def corners(self, lo: float | None = None, hi: float | None = None) -> np.ndarray:
        """Corners of the tables the coefficients use, strictly inside ``(lo, hi)``."""
        lo = self.span[0] if lo is None else lo
        hi = self.span[1] if hi is None else hi
        found = [c for name in self.tables_used() for c in self.problem.tables[name].corners if lo < c < hi]
        return np.unique(np.array(found, dtype=float))

    # -- the operator form ---------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Order of the output's equation."""
        return len(self.alpha) - 1

    @property
    def m(self) -> int:
        """Highest derivative of the input."""
        return len(self.beta) - 1

    def value(self, coefficient: Coefficient | None, t) -> np.ndarray:
        """A coefficient at ``t`` (float or array), as a float array of the shape of ``t``."""
        t_arr = np.asarray(t, dtype=float)
        if coefficient is None:
            return np.zeros(t_arr.shape)
        env = dict(self.problem.params)
        env[self.problem.independent.name] = t_arr
        for name in coefficient.calls:
            env[call_name(name)] = np.asarray(self.problem.coefficient(name, t_arr), dtype=float)
        with np.errstate(all="ignore"):
            out = np.broadcast_to(np.asarray(coefficient.expr.evaluate(env), dtype=float), t_arr.shape)
        return np.array(out, dtype=float)

    def alpha_value(self, k: int, t) -> np.ndarray:
        return self.value(self.alpha[k], t)

    def beta_value(self, k: int, t) -> np.ndarray:
        return self.value(self.beta[k], t) if k <= self.m else np.zeros(np.shape(t))

    def A(self, s, t):
        """``A(s, t) = Σ α_k(t) s^k`` (complex ``s``, broadcast against ``t``)."""
        return sum(self.alpha_value(k, t) * np.asarray(s) ** k for k in range(self.n + 1))

    def B(self, s, t):
        """``B(s, t) = Σ β_k(t) s^k``."""
        return sum(self.beta_value(k, t) * np.asarray(s) ** k for k in range(self.m + 1))

    def describe(self) -> str:
        """The equation as ``A(p, t) y = B(p, t) x``, in the problem's own spelling."""
        ind = self.problem.independent.name

        def side(coefs, var):
            parts = []
            for k in range(len(coefs) - 1, -1, -1):
                c = coefs[k]
                if c is None:
                    continue
                name = prime_name(var, k)
                parts.append(name if c.is_one else f"({c.text})*{name}" if needs_parentheses(c.text) else f"{c.text}*{name}")
            return " + ".join(parts) or "0"

        return f"{side(self.alpha, self.output)} = {side(self.beta, self.input)}  ({ind} the independent variable)"

    # -- the state-space form ------------------------------------------------------------------

    @property
    def output_state(self) -> int:
        """The index of the output in the state."""
        return self.names.index(self.output)

    def adjoint_terms(self, j: int) -> list[LinearTerm]:
        """The terms of dλ_j/dT = Σ_i A_ij λ_i (``state`` = i)."""
        return [LinearTerm(t.coefficient, t.factors, i) for i, row in enumerate(self.a_terms) for t in row if t.state == j]

    def weighting_terms(self) -> list[LinearTerm]:
        """The terms of g = Σ_i λ_i B_i (``state`` = i)."""
        return [LinearTerm(t.coefficient, t.factors, i) for i, row in enumerate(self.b_terms) for t in row]
