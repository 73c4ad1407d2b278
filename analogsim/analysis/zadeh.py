"""Zadeh's system function of any linear time-varying problem ``A(p, t) Y = B(p, t) X``.

A problem file states the equation of its output ``y`` (order n) as

    eq y^(n) = -α_{n-1}(t) y^(n-1) - ... - α_0(t) y + β_m(t) x^(m) + ... + β_0(t) x

with coefficients that are expressions of the independent variable (numbers,
params, tables, functions), and an input ``x``: either a variable whose
derivatives below its order are states (``var x`` of order r > m, its own
equation a test signal that only makes the file a complete problem), or a
table or function of the independent variable (then m = 0).
:func:`linear_system` reads the operators ``A = Σ α_k p^k`` (α_n = 1) and
``B = Σ β_k p^k`` out of such a problem; everything else here works on the
resulting :class:`~analogsim.analysis.linear.LinearSystem`:

* :func:`frozen_system_function` -- (30), ``B(jω, t)/A(jω, t)``, any order;
* :func:`system_function_problem` -- the differential equation (26) of ``H``
  split into real and imaginary parts (the general form of (28)-(29)), as a
  problem file of its own, from a zero-state, frozen or given start;
* :func:`solve_system_function` -- its exact digital solution;
* :func:`successive_approximations` -- the slowly-varying series (32)-(33);
* :func:`weighting_function` and :func:`system_function_from_weighting` -- the
  weighting function ``W(t1, τ)`` by the adjoint of the system, and ``H`` from
  it by (5)/(7), a route that shares nothing with (26) but the coefficients;
* :func:`system_function_from_samples` -- (5) from a weighting function sampled
  elsewhere (the state-space adjoint of :mod:`analogsim.analysis.adjoint`, or
  the recorded trace of an adjoint board).

The real form of (26).  With ``P_k(t) = (1/k!) ∂^k A(jω, t)/∂(jω)^k
= Σ_{i>=k} C(i, k) α_i (jω)^{i-k} = R_k + j I_k`` and ``B(jω, t) = Br + j Bi``:

    Hr^(n) = Br - Σ_{k<n} (R_k Hr^(k) - I_k Hi^(k))
    Hi^(n) = Bi - Σ_{k<n} (R_k Hi^(k) + I_k Hr^(k))

**The zero-state start.**  With the input switched on at ``t0`` and the system
at rest before, ``H(jω, t) = ∫_{t0}^t W(t, τ) e^{-jω(t-τ)} dτ`` (5).  Then
``H e^{jω(t-t0)}`` is the response ``y`` to ``x = e^{jω(t-t0)}`` switched on at
``t0``; matching the impulses that the switch-on puts into ``x^(k)`` against
those of ``y^(k)`` gives ``y^(k)(t0+)`` by a triangular solve (it needs the
coefficients' one-sided derivatives at ``t0`` up to order n - 2), and so
``H^(k)(t0)``.  For the wind filter it is ``H = 0, H' = b1(t0)``.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Mapping, NamedTuple

import numpy as np
from numpy.polynomial import Chebyshev
from scipy.integrate import solve_ivp

from ..errors import ProblemError, RunError, did_you_mean
from ..expr import CONSTANTS, parse_expr
from ..problem import Problem, parse_problem, solve_exact
from ..problem.names import call_name, demangle_text, derivative_name, prime_name, split_name
from ..problem.writer import format_statement
from ..problem.statements import FunctionStatement, ParamStatement, TableStatement
from . import sysfun
from .linear import Coefficient, LinearSystem, needs_parentheses
from .terms import MAX_DEGREE, expand_terms

__all__ = [
    "Coefficient",
    "LinearSystem",
    "linear_system",
    "frozen_system_function",
    "zero_state_start",
    "frozen_start",
    "SystemFunctionProblem",
    "system_function_problem",
    "SystemFunction",
    "solve_system_function",
    "successive_approximations",
    "weighting_function",
    "system_function_from_weighting",
    "system_function_from_samples",
]

#: Chebyshev degrees tried for a coefficient on one segment (derivatives are taken from it).
_DEGREES = (8, 16, 32, 64, 128)
#: A segment interpolant is resolved when its last coefficients are below this (relative).
_RESOLVED = 1e-13


# ---------------------------------------------------------------------------
# The operators A and B, read from a problem
# ---------------------------------------------------------------------------


_ONE = Coefficient("1", parse_expr("1"))


def linear_system(problem: Problem, input: str | None = None, output: str | None = None) -> LinearSystem:
    """Read ``A(p, t) y = B(p, t) x`` out of ``problem``.

    Parameters
    ----------
    problem : Problem
    input : str, optional
        The input ``x``: a variable (its derivatives below its order may
        appear) or a table or function.  Default: the one variable other than
        the output that the output's equation uses.
    output : str, optional
        The output ``y``.  Default: the only variable, or the only one whose
        equation uses another variable.

    Raises
    ------
    ProblemError
        Naming the file and line, when the output's equation is not linear in
        the output and the input, has a term with neither, uses a third
        variable, has no input term, or uses input derivatives of order >= n.
    """
    output = _choose_output(problem, output, input)
    y = problem.variables[output]
    formula = problem.formulas[output]
    loc = formula.location
    names = formula.expr.names
    input = _choose_input(problem, output, input, names, loc)
    ind = problem.independent.name

    signals: dict[str, tuple[str, int]] = {derivative_name(output, k): ("y", k) for k in range(y.order)}
    if input in problem.variables:
        x = problem.variables[input]
        signals.update({derivative_name(input, k): ("x", k) for k in range(x.order)})
        uses_output = {n for n in problem.equations[input].names if split_name(n)[1] == output and split_name(n)[0] != "call"}
        if uses_output:
            raise ProblemError(
                f"the input {input!r} depends on the output {output!r} (eq {prime_name(input, x.order)} uses "
                f"{', '.join(sorted(demangle_text(n, ind) for n in uses_output))}): it is not an input",
                problem.formulas[input].location,
            )
        input_is_variable = True
    else:
        signals[call_name(input)] = ("x", 0)
        input_is_variable = False
    for name in sorted(names):
        kind, base, _ = split_name(name)
        if kind != "call" and base in problem.variables and base not in (output, input):
            raise ProblemError(
                f"eq {prime_name(output, y.order)} uses {demangle_text(name, ind)}, a variable that is neither the "
                f"output {output!r} nor the input {input!r}: a system function has one output and one input",
                formula.location_of(name),
            )

    where = f"eq {prime_name(output, y.order)}"
    split = _Splitter(signals, where, output, input, ind, loc).split(formula.expr.tree)
    free = split.pop(None, [])
    if any(c != 0.0 for c, parts in free if not parts) or any(parts for _, parts in free):
        text = _terms_text(free, ind)
        raise ProblemError(
            f"{where} has the term {text} with neither {output!r} nor the input {input!r} in it: the form "
            f"A(p, {ind}) {output} = B(p, {ind}) {input} has no other forcing (make it part of the input)",
            loc,
        )
    n = y.order
    alpha: list = [None] * n + [_ONE]
    for k in range(n):
        terms = split.get(("y", k))
        if terms:
            alpha[k] = _coefficient([(-c, parts) for c, parts in terms], ind)
    x_terms = {k: t for (kind, k), t in split.items() if kind == "x"}
    if not x_terms:
        raise ProblemError(f"{where} has no term in the input {input!r}: B(p, {ind}) = 0, so H = 0", loc)
    m = max(x_terms)
    if m >= n:
        raise ProblemError(
            f"{where} uses {prime_name(input, m)}: the input's derivatives must stay below the order {n} of "
            f"{output!r} (m < n), or the weighting function has impulses",
            loc,
        )
    beta = [(_coefficient(x_terms[k], ind) if k in x_terms else None) for k in range(m + 1)]
    return LinearSystem(problem, input, output, alpha=tuple(alpha), beta=tuple(beta), input_is_variable=input_is_variable)


def _choose_output(problem: Problem, output, input) -> str:
    names = list(problem.variables)
    if output is not None:
        if output not in problem.variables:
            raise ProblemError(
                f"no variable {output!r} to take as the output (variables: {', '.join(names) or 'none'})",
                problem.location,
            )
        return output
    candidates = [v for v in names if v != input]
    if len(candidates) == 1:
        return candidates[0]
    using = [v for v in candidates if any(split_name(n)[1] in problem.variables and split_name(n)[1] != v
                                          and split_name(n)[0] != "call" for n in problem.equations[v].names)]
    if len(using) == 1:
        return using[0]
    raise ProblemError(
        f"cannot tell which variable is the output (variables: {', '.join(names) or 'none'}): name it "
        "(--output-var NAME)",
        problem.location,
    )


def _choose_input(problem: Problem, output: str, input, names, loc) -> str:
    ind = problem.independent.name
    if input is not None:
        if input == output:
            raise ProblemError(f"the input and the output are both {output!r}", problem.location)
        known = [*problem.variables, *problem.tables, *problem.functions]
        if input not in known:
            raise ProblemError(
                f"no variable, table or function {input!r} to take as the input (there are: {', '.join(known) or 'none'})",
                problem.location,
            )
        used = {split_name(n)[1] for n in names}
        if input not in used:
            raise ProblemError(
                f"the eq of {output!r} does not use the input {input!r}: B(p, {ind}) = 0", loc
            )
        return input
    others = sorted({split_name(n)[1] for n in names if split_name(n)[0] != "call"
                     and split_name(n)[1] in problem.variables and split_name(n)[1] != output})
    if len(others) == 1:
        return others[0]
    if others:
        raise ProblemError(
            f"the eq of {output!r} uses the variables {', '.join(others)}: name the input (--input NAME)", loc
        )
    raise ProblemError(
        f"the eq of {output!r} uses no other variable: name the input (--input NAME), a table or function "
        "of the independent variable or a variable",
        loc,
    )


Term = tuple  # (number, tuple of free ast nodes multiplied)


class _Splitter:
    """An expression as ``Σ_signal (coefficient terms) · signal + free terms``."""

    def __init__(self, signals, where, output, input, ind, loc):
        self.signals, self.where, self.output, self.input, self.ind, self.loc = signals, where, output, input, ind, loc

    def has_signal(self, node) -> bool:
        return any(isinstance(n, ast.Name) and n.id in self.signals for n in ast.walk(node))

    def nonlinear(self, node, why: str) -> ProblemError:
        text = demangle_text(ast.unparse(node), self.ind)
        return ProblemError(
            f"{self.where} is not linear in {self.output!r} and the input {self.input!r}: {text} ({why}); "
            f"expected a sum of coefficient * derivative terms, coefficients being expressions of {self.ind}",
            self.loc,
        )

    def split(self, node) -> dict:
        if not self.has_signal(node):
            return {None: _free_terms(node)}
        if isinstance(node, ast.Name):
            return {self.signals[node.id]: [(1.0, ())]}
        if isinstance(node, ast.UnaryOp):
            inner = self.split(node.operand)
            return inner if isinstance(node.op, ast.UAdd) else _scale(inner, -1.0)
        if isinstance(node, ast.BinOp):
            if isinstance(node.op, (ast.Add, ast.Sub)):
                left, right = self.split(node.left), self.split(node.right)
                return _merge(left, right if isinstance(node.op, ast.Add) else _scale(right, -1.0))
            if isinstance(node.op, ast.Mult):
                left, right = self.split(node.left), self.split(node.right)
                if set(left) == {None}:
                    return _times(right, left[None])
                if set(right) == {None}:
                    return _times(left, right[None])
                raise self.nonlinear(node, "a product of two signals")
            if isinstance(node.op, ast.Div):
                if self.has_signal(node.right):
                    raise self.nonlinear(node, "division by a signal")
                number = _constant(node.right)
                if number is not None:
                    if number == 0:
                        raise ProblemError(f"{self.where}: division by zero", self.loc)
                    return _scale(self.split(node.left), 1.0 / number)
                reciprocal = ast.BinOp(ast.Constant(1), ast.Div(), node.right)
                return _times(self.split(node.left), [(1.0, (reciprocal,))])
            raise self.nonlinear(node, "a power of a signal")
        if isinstance(node, ast.Call):
            raise self.nonlinear(node, f"{node.func.id}() of a signal")
        raise self.nonlinear(node, "not a sum of products")


def _free_terms(node) -> list:
    """A sub-expression without signals as terms: signs and numeric factors pulled out."""
    number = _constant(node)
    if number is not None:
        return [(number, ())]
    if isinstance(node, ast.UnaryOp):
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        return [(sign * c, parts) for c, parts in _free_terms(node.operand)]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        return [(a * b, pa + pb) for a, pa in _free_terms(node.left) for b, pb in _free_terms(node.right)]
    return [(1.0, (node,))]


def _constant(node) -> float | None:
    """The value of a sub-expression of numbers only (None if it has names)."""
    if any(isinstance(n, ast.Name) and n.id not in CONSTANTS for n in ast.walk(node)):
        return None
    if any(isinstance(n, ast.Call) for n in ast.walk(node)):
        return None
    return parse_expr(ast.unparse(node)).value()


def _scale(split: dict, c: float) -> dict:
    return {k: [(c * a, parts) for a, parts in terms] for k, terms in split.items()}


def _merge(a: dict, b: dict) -> dict:
    out = {k: list(v) for k, v in a.items()}
    for k, v in b.items():
        out.setdefault(k, []).extend(v)
    return out


def _times(split: dict, free: list) -> dict:
    return {k: [(a * c, parts + fparts) for a, parts in terms for c, fparts in free] for k, terms in split.items()}


def _atom(node) -> str:
    text = ast.unparse(node)
    return text if isinstance(node, (ast.Name, ast.Call, ast.Constant)) else f"({text})"


def _number(c: float) -> str:
    return repr(int(c)) if float(c).is_integer() and abs(c) < 1e15 else repr(float(c))


def _terms_text(terms, ind: str) -> str:
    """``c·parts + ...`` in problem-file spelling (constants summed first)."""
    constant = sum(c for c, parts in terms if not parts)
    pieces = []
    if constant != 0.0 or all(not parts for _, parts in terms):
        pieces.append((constant, ""))
    lone = len(terms) == 1 and len(terms[0][1]) == 1 and terms[0][0] == 1.0
    for c, parts in terms:
        if not parts or c == 0.0:
            continue
        body = ast.unparse(parts[0]) if lone else "*".join(_atom(p) for p in parts)
        pieces.append((c, body))
    out = ""
    for i, (c, body) in enumerate(pieces):
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        text = body if body and mag == 1.0 else (f"{_number(mag)}*{body}" if body else _number(mag))
        out += (("-" if sign == "-" else "") + text) if i == 0 else f" {sign} {text}"
    return demangle_text(out, ind)


def _coefficient(terms, ind: str) -> Coefficient | None:
    terms = [(c, parts) for c, parts in terms if c != 0.0]
    if not terms:
        return None
    text = _terms_text(terms, ind)
    pieces = []  # the same sum in rewritten names, for evaluation
    for c, parts in terms:
        body = "*".join(_atom(p) for p in parts)
        pieces.append(f"({_number(c)})*{body}" if body else f"({_number(c)})")
    expr = parse_expr(" + ".join(pieces))
    if text in ("0", "-0"):
        return None
    return Coefficient(text, expr)


# ---------------------------------------------------------------------------
# The frozen system function (30)
# ---------------------------------------------------------------------------


def frozen_system_function(system: LinearSystem, t, omega):
    """The frozen system function (30): ``B(jω, t) / A(jω, t)``, coefficients frozen at ``t``.

    ``t`` and ``omega`` broadcast against each other; returns a complex or a
    complex array.
    """
    t_arr, w_arr = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(omega, dtype=float))
    jw = 1j * w_arr
    with np.errstate(all="ignore"):
        value = system.B(jw, t_arr) / system.A(jw, t_arr)
    return complex(value) if np.ndim(value) == 0 else value


# ---------------------------------------------------------------------------
# Coefficients on one segment, and their derivatives
# ---------------------------------------------------------------------------


def _segment_series(system: LinearSystem, coefficient, a: float, b: float) -> Chebyshev:
    """Chebyshev interpolant of a coefficient on ``[a, b]`` (no table corner inside)."""
    if coefficient is None:
        return Chebyshev([0.0], domain=[a, b])
    func = lambda t: system.value(coefficient, t)  # noqa: E731
    for degree in _DEGREES:
        series = Chebyshev.interpolate(func, degree, domain=[a, b])
        magnitude = np.abs(series.coef)
        scale = max(float(magnitude.max()), 1e-300)
        if magnitude[-3:].max() <= _RESOLVED * scale:
            series.coef[magnitude <= 1e-15 * scale] = 0.0
            return series
    raise ProblemError(
        f"the coefficient {coefficient.text} is not smooth enough on [{a:g}, {b:g}] to take its derivatives "
        f"(not resolved by a degree-{_DEGREES[-1]} Chebyshev interpolant)",
        system.problem.location,
    )


def _derivatives_at(system: LinearSystem, coefficient, t0: float, upto: int, toward: float) -> list[float]:
    """One-sided derivatives 0..upto of a coefficient at ``t0``, on the side of ``toward``."""
    if coefficient is None:
        return [0.0] * (upto + 1)
    ends = [t0, *system.corners(min(t0, toward), max(t0, toward)).tolist(), toward]
    near = sorted(ends, key=lambda c: abs(c - t0))[1]
    a, b = sorted((t0, near))
    series = _segment_series(system, coefficient, a, b)
    return [float(series.deriv(k)(t0)) if k else float(series(t0)) for k in range(upto + 1)]


# ---------------------------------------------------------------------------
# Starts
# ---------------------------------------------------------------------------


def zero_state_start(system: LinearSystem, omega: float, t0: float | None = None) -> np.ndarray:
    """``H^(k)(t0)``, k = 0..n-1, for the input switched on at ``t0`` with the system at rest.

    With this start the solution of (26) is exactly the transform (5) of the
    weighting function from ``t0``.  See the module notes for the derivation.
    """
    n, m = system.n, system.m
    t0 = system.span[0] if t0 is None else float(t0)
    omega = _finite(omega, "omega")
    toward = system.span[1] if t0 < system.span[1] else t0 + 1.0
    da = [_derivatives_at(system, system.alpha[k], t0, max(n - 2, 0), toward) for k in range(n)] + [[1.0] + [0.0] * n]
    db = [_derivatives_at(system, system.beta[k], t0, max(m - 1, 0), toward) for k in range(m + 1)]
    f = [(1j * omega) ** k for k in range(n)]  # derivatives of e^{jω(t - t0)} at t0

    def rhs(j: int) -> complex:
        total = 0j
        for k in range(m + 1):
            for i in range(j, k):
                total += (-1) ** (i - j) * math.comb(i, j) * db[k][i - j] * f[k - 1 - i]
        return total

    Y = [0j] * n
    for j in range(n - 1, -1, -1):
        known = 0j
        for k in range(j + 1, n + 1):
            for i in range(j, k):
                idx = k - 1 - i
                if k == n and i == j:
                    continue  # the unknown Y[n-1-j], with coefficient 1
                known += (-1) ** (i - j) * math.comb(i, j) * da[k][i - j] * Y[idx]
        Y[n - 1 - j] = rhs(j) - known
    return np.array(
        [sum(math.comb(k, l) * Y[l] * (-1j * omega) ** (k - l) for l in range(k + 1)) for k in range(n)],
        dtype=complex,
    )


def frozen_start(system: LinearSystem, omega: float, t0: float | None = None) -> np.ndarray:
    """The report's Figure 30 start: ``H(t0) = H_f(jω, t0)``, derivatives zero."""
    t0 = system.span[0] if t0 is None else float(t0)
    out = np.zeros(system.n, dtype=complex)
    out[0] = frozen_system_function(system, t0, omega)
    if not np.isfinite(out[0]):
        raise ProblemError(
            f"the frozen system function is not finite at {system.independent.name} = {t0:g} "
            f"(A(j omega, {t0:g}) = 0 at omega = {omega:g}): no frozen start",
            system.problem.location,
        )
    return out


def _finite(value, what: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ProblemError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(value):
        raise ProblemError(f"{what} must be finite, got {value}")
    return value


# ---------------------------------------------------------------------------
# Equation (26) as a problem of its own
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SystemFunctionProblem:
    """The (26)-problem: its text, the parsed :class:`Problem`, and how it was made.

    ``real``/``imag`` name its two variables (``Hr``, ``Hi``); ``start`` is
    ``H^(k)`` at the start, k = 0..n-1; ``omega_param`` is the param that
    holds ω; ``wrapped`` maps each ``function`` the builder declared for a
    coefficient the scaler could not patch as written to that coefficient.
    """

    text: str
    problem: Problem
    system: LinearSystem
    omega: float
    real: str
    imag: str
    start: np.ndarray
    start_name: str
    omega_param: str
    wrapped: Mapping[str, str] = field(default_factory=dict)

    def names(self, k: int) -> tuple[str, str]:
        """The written names of derivative k of the real and imaginary parts."""
        return prime_name(self.real, k), prime_name(self.imag, k)


def _declared(problem: Problem) -> set[str]:
    return {problem.independent.name, *problem.params, *problem.variables, *problem.tables, *problem.functions}


def _fresh(name: str, taken: set[str]) -> str:
    out, i = name, 1
    while out in taken:
        out = f"{name}_{i}"
        i += 1
    taken.add(out)
    return out


def _j_power(p: int) -> tuple[int, int]:
    """``j^p`` as (real, imaginary)."""
    return ((1, 0), (0, 1), (-1, 0), (0, -1))[p % 4]


def _patchable(coefficient: Coefficient, problem: Problem) -> bool:
    """Whether the scaler can patch ``coefficient · state`` as written."""
    factors = {problem.independent.name, *(call_name(n) for n in (*problem.tables, *problem.functions))}
    try:
        poly = expand_terms(coefficient.expr.tree, dict(problem.params), factors, "coefficient")
    except ProblemError:
        return False
    return all(len(key) <= MAX_DEGREE - 1 for key in poly)


def _unit_of_ratio(num: str, den: str) -> str:
    if not den:
        return num
    den = f"({den})" if any(ch in den for ch in "/*") else den
    if not num:
        return f"1/{den}"
    num = f"({num})" if any(ch in num for ch in "/*") else num
    return f"{num}/{den}"


def system_function_problem(
    system: LinearSystem,
    omega: float,
    *,
    start: str = "zero",
    init: Mapping[str, float] | None = None,
    maxima: Mapping[int, float] | None = None,
    names: tuple[str, str] | None = None,
    source: str | None = None,
) -> SystemFunctionProblem:
    """Equation (26) of ``system`` at ``omega``, split into real and imaginary parts, as a problem.

    Parameters
    ----------
    system : LinearSystem
    omega : float
        The frequency (rad per unit of the independent variable).
    start : {"zero", "frozen"}
        ``zero``: the input switched on at the start with the system at rest
        (:func:`zero_state_start`); ``frozen``: on the frozen system function,
        derivatives zero (:func:`frozen_start`).
    init : mapping, optional
        Initial values that replace the start's, by written name: ``Hr``,
        ``Hi'`` ... (problem units).
    maxima : mapping, optional
        ``k -> maximum`` of derivative k of both parts (k = 0..n); written as
        the problem's ``max`` statements.  Default: none (the scaler then
        estimates them).
    names : (str, str), optional
        Names of the real and imaginary parts (default ``Hr``, ``Hi``, or with a
        suffix where the problem already uses those names).
    source : str, optional
        How to name the source problem in the header comment.

    Returns
    -------
    SystemFunctionProblem

    Raises
    ------
    ProblemError
        For a bad ``omega``, ``start`` or ``init``.
    """
    omega = _finite(omega, "omega")
    problem = system.problem
    taken = _declared(problem)
    real, imag = names or (_fresh("Hr", taken), _fresh("Hi", taken))
    w = _fresh("omega", taken)
    values, start_text = _start_values(system, omega, start, init, real, imag)
    alpha, beta, wrapped, functions = _spelled_coefficients(system, taken)
    lines = [
        *_header_lines(system, omega, w, real, imag, start_text, source),
        *_source_lines(problem, w, omega, functions),
        "",
        *_variable_lines(system, real, imag, values, maxima),
        "",
        *_equation_lines(alpha, beta, system.n, real, imag, w),
    ]
    text = "\n".join(lines) + "\n"
    parsed = parse_problem(text, f"<system function of {source or problem.path}>")
    return SystemFunctionProblem(text, parsed, system, omega, real, imag, values, start, w, wrapped)


def _start_values(system: LinearSystem, omega: float, start: str, init, real: str, imag: str) -> tuple[np.ndarray, str]:
    """``H^(k)`` at the start, k = 0..n-1, with the given ``init`` values put in; and the start in words."""
    ind = system.problem.independent
    n = system.n
    if start == "zero":
        values = zero_state_start(system, omega)
        start_text = f"zero state: the input switched on at {ind.name} = {ind.start:g} with the system at rest"
    elif start == "frozen":
        values = frozen_start(system, omega)
        start_text = f"frozen: H = H_f(j omega, {ind.start:g}) from (30), derivatives zero"
    else:
        raise ProblemError(f"start must be 'zero' or 'frozen', got {start!r}")
    values = np.array(values, dtype=complex)
    if init:
        allowed = {prime_name(real, k): (k, "r") for k in range(n)} | {prime_name(imag, k): (k, "i") for k in range(n)}
        for key, value in init.items():
            if key not in allowed:
                raise ProblemError(f"init {key}: expected one of {', '.join(allowed)}{did_you_mean(key, allowed)}")
            k, part = allowed[key]
            v = _finite(value, f"init {key}")
            values[k] = complex(v, values[k].imag) if part == "r" else complex(values[k].real, v)
        start_text += "; given: " + ", ".join(f"{k} = {_number(float(v))}" for k, v in init.items())
    return values, start_text


def _spelled_coefficients(system: LinearSystem, taken: set[str]):
    """``(alpha, beta, wrapped, functions)``: each coefficient as written where the scaler can patch it,
    else as a ``function`` of the independent variable (its declaration in ``functions``); ``""`` for 1,
    None for an absent one."""
    problem = system.problem
    ind = problem.independent
    wrapped: dict[str, str] = {}
    functions: list[str] = []

    def spelled(coef: Coefficient, prefix: str, k: int) -> str:
        if coef.is_one:
            return ""
        if _patchable(coef, problem):
            return coef.text if not needs_parentheses(coef.text) else f"({coef.text})"
        name = _fresh(f"{prefix}{k}", taken)
        wrapped[name] = coef.text
        functions.append(f"function {name}({ind.name}) = {coef.text}")
        return f"{name}({ind.name})"

    alpha = [spelled(c, "alpha", k) if c is not None else None for k, c in enumerate(system.alpha)]
    beta = [spelled(c, "beta", k) if c is not None else None for k, c in enumerate(system.beta)]
    return alpha, beta, wrapped, functions


def _header_lines(system: LinearSystem, omega: float, w: str, real: str, imag: str, start_text: str, source) -> list[str]:
    problem = system.problem
    ind = problem.independent
    title = problem.title or (source or "the problem")
    return [
        f"# Zadeh's system function H(j {w}, {ind.name}) = {real} + j {imag} of",
        f"#   {system.describe()}",
        f"# ({source or problem.path}), at {w} = {_number(omega)}: equation (26),",
        "#   sum_k (1/k!) d^k A(j w, t)/d(j w)^k * d^k H/dt^k = B(j w, t),",
        "# split into its real and imaginary parts (the general form of (28)-(29)).",
        f"# Start: {start_text}.",
        "# Written by analogsim sysfun; the params, tables and functions are the source problem's.",
        "",
        f"title System function (26) of {title}, {w} = {_number(omega)}",
        "",
        f"independent {ind.name}{f' unit={ind.unit}' if ind.unit else ''} from={_number(ind.start)} to={_number(ind.stop)}",
        "",
    ]


def _source_lines(problem: Problem, w: str, omega: float, functions: list[str]) -> list[str]:
    """The source problem's params (overrides as set), ω, its tables and functions, and the wrapped coefficients."""
    lines = []
    for st in problem.statements:
        if isinstance(st, ParamStatement):
            if st.name in problem.overrides:
                lines.append(f"param {st.name} = {float(problem.overrides[st.name])!r}")
            else:
                lines.append(format_statement(st))
    lines.append(f"param {w} = {_number(omega)}")
    for st in problem.statements:
        if isinstance(st, (TableStatement, FunctionStatement)):
            lines.append(format_statement(st))
    if functions:
        lines.append("# coefficients the scaler patches as function generators")
        lines += functions
    return lines


def _variable_lines(system: LinearSystem, real: str, imag: str, values: np.ndarray, maxima) -> list[str]:
    """``var``, ``max`` and ``init`` statements of the two parts."""
    problem, n = system.problem, system.n
    y = problem.variables[system.output] if system.output in problem.variables else None
    if system.input in problem.variables:
        x_unit = problem.variables[system.input].unit
    else:
        x_unit = problem.tables[system.input].unit if system.input in problem.tables else ""
    unit = _unit_of_ratio(y.unit if y else "", x_unit or "")
    lines = []
    for name in (real, imag):
        lines.append(f"var {name}{f' unit={unit}' if unit else ''}" + (f" max={_number(maxima[0])}" if maxima and maxima.get(0) else ""))
        for k in range(1, n + 1):
            if maxima and maxima.get(k):
                lines.append(f"max {prime_name(name, k)} = {_number(maxima[k])}")
    lines.append("")
    for k in range(n):
        lines.append(f"init {prime_name(real, k)} = {float(values[k].real)!r}")
        lines.append(f"init {prime_name(imag, k)} = {float(values[k].imag)!r}")
    return lines


def _equation_lines(alpha, beta, n: int, real: str, imag: str, w: str) -> list[str]:
    """The real form of (26): ``Hr^(n) = Br - Σ (R_k Hr^(k) - I_k Hi^(k))`` and its imaginary twin."""
    real_terms, imag_terms = [], []  # (number, omega power, coefficient text, state)
    for mm, b in enumerate(beta):
        if b is None:
            continue
        re, im = _j_power(mm)
        real_terms.append((re, mm, b, ""))
        imag_terms.append((im, mm, b, ""))
    for k in range(n):
        for mm in range(k, n + 1):
            a = alpha[mm]
            if a is None:
                continue
            c = math.comb(mm, k)
            re, im = _j_power(mm - k)
            p = mm - k
            real_terms += [(-c * re, p, a, prime_name(real, k)), (c * im, p, a, prime_name(imag, k))]
            imag_terms += [(-c * re, p, a, prime_name(imag, k)), (-c * im, p, a, prime_name(real, k))]
    return [f"eq {prime_name(real, n)} = {_equation_text(real_terms, w)}",
            f"eq {prime_name(imag, n)} = {_equation_text(imag_terms, w)}"]


def _equation_text(terms, w: str) -> str:
    """``number · ω^p · coefficient · state + ...`` with the signs written as operators."""
    out = ""
    for number, p, coef, state in terms:
        if number == 0:
            continue
        factors = [f for f in ((w if p == 1 else f"{w}**{p}") if p else "", coef, state) if f]
        mag = abs(number)
        body = "*".join(factors)
        text = body if body and mag == 1 else (f"{_number(mag)}*{body}" if body else _number(mag))
        if not out:
            out = ("-" if number < 0 else "") + text
        else:
            out += f" {'-' if number < 0 else '+'} {text}"
    return out or "0"


# ---------------------------------------------------------------------------
# The exact digital solution of (26)
# ---------------------------------------------------------------------------


class SystemFunction(NamedTuple):
    """``H`` and its derivatives against the independent variable ``t``.

    ``derivatives[k]`` is ``d^k H/dt^k`` (complex), k = 0..n; ``H`` is ``derivatives[0]``.
    """

    t: np.ndarray
    H: np.ndarray
    derivatives: tuple


def solve_system_function(
    system: LinearSystem,
    omega: float,
    *,
    start: str = "zero",
    init: Mapping[str, float] | None = None,
    t_eval=None,
    rtol: float = 1e-11,
) -> SystemFunction:
    """The exact digital solution of (26) over the problem's range (see :func:`system_function_problem`)."""
    sfp = system_function_problem(system, omega, start=start, init=init)
    solution = solve_exact(sfp.problem, t_eval=t_eval, rtol=rtol)
    derivatives = tuple(
        solution.traces[prime_name(sfp.real, k)] + 1j * solution.traces[prime_name(sfp.imag, k)]
        for k in range(system.n + 1)
    )
    return SystemFunction(solution.t, derivatives[0], derivatives)


# ---------------------------------------------------------------------------
# Successive approximations (32)-(33)
# ---------------------------------------------------------------------------


def successive_approximations(
    system: LinearSystem,
    omega: float,
    order: int = 2,
    span: tuple[float, float] | None = None,
    *,
    degree: int = 96,
) -> sysfun.SuccessiveApproximations:
    """The series (32)-(33) for ``system``: ``H ≈ H_0 + ... + H_order``, ``H_0`` the frozen (30).

    A thin layer over :func:`analogsim.analysis.sysfun.successive_approximations`
    with the problem's coefficients.  The series needs smooth coefficients:
    a table corner inside ``span`` (default: the problem's range) is refused.
    """
    span = system.span if span is None else (float(span[0]), float(span[1]))
    corners = system.corners(*span)
    if corners.size:
        raise ProblemError(
            f"the coefficients have table corners at {', '.join(f'{c:g}' for c in corners)} inside "
            f"[{span[0]:g}, {span[1]:g}]: the series (32) needs derivatives of H_0, which a corner breaks; "
            "give a span between corners",
            system.problem.location,
        )
    a = [(lambda t, c=c: system.value(c, t)) if c is not None else 0.0 for c in system.alpha]
    b = [(lambda t, c=c: system.value(c, t)) if c is not None else 0.0 for c in system.beta]
    return sysfun.successive_approximations(a, b, omega, span, order, degree=degree)


# ---------------------------------------------------------------------------
# The weighting function by the adjoint, and H from it by (5)/(7)
# ---------------------------------------------------------------------------


class _Realization:
    """The observer form of ``A y = B x`` on one segment, coefficients as polynomials.

    ``D^n y + Σ_{j<n} D^j (γ_j y - δ_j x) = 0`` with
    ``γ_j = Σ_k (-1)^{k-j} C(k, j) α_k^{(k-j)}``, ``δ_j`` alike from β; states
    ``s_1 = y``, ``s_i' = s_{i+1} - γ_{n-i} s_1 + δ_{n-i} x``.
    """

    def __init__(self, system: LinearSystem, a: float, b: float):
        n, m = system.n, system.m
        alpha = [_segment_series(system, system.alpha[k], a, b) for k in range(n)]
        beta = [_segment_series(system, system.beta[k], a, b) for k in range(m + 1)]

        def combine(series, j):
            total = Chebyshev([0.0], domain=[a, b])
            for k in range(j, len(series)):
                total = total + (-1) ** (k - j) * math.comb(k, j) * (series[k].deriv(k - j) if k > j else series[k])
            return total

        self.gamma = [combine(alpha, j) for j in range(n)]
        self.delta = [combine(beta, j) if j <= m else Chebyshev([0.0], domain=[a, b]) for j in range(n)]
        self.n = n

    def B(self, tau: float) -> np.ndarray:
        return np.array([self.delta[self.n - 1 - i](tau) for i in range(self.n)])

    def adjoint(self, lam: np.ndarray, tau: float) -> np.ndarray:
        """``λ' = -Aᵀ λ``."""
        n = self.n
        out = np.empty(n)
        out[0] = sum(self.gamma[n - 1 - i](tau) * lam[i] for i in range(n))
        out[1:] = -lam[:-1]
        return out


def _check_weighting(system: LinearSystem, lo: float, hi: float) -> None:
    """Refuse table corners where the realization needs second or higher derivatives."""
    for coefs in (system.alpha[:-1], system.beta):
        for k, c in enumerate(coefs):
            if c is None or k < 2:
                continue
            tables = system.tables_used([c])
            corners = [x for name in tables for x in system.problem.tables[name].corners if lo < x < hi]
            if corners:
                raise ProblemError(
                    f"the weighting-function route needs derivatives up to order {k} of {c.text}, which has "
                    f"table corners at {', '.join(f'{x:g}' for x in sorted(set(corners)))}: use a smooth "
                    "function, or the (26) route (solve_system_function)",
                    system.problem.location,
                )


def _adjoint_segments(system: LinearSystem, t1: float, t0: float):
    edges = [t1, *system.corners(t0, t1).tolist()[::-1], t0]
    return [(a, b, _Realization(system, min(a, b), max(a, b))) for a, b in zip(edges[:-1], edges[1:]) if a != b]


def weighting_function(system: LinearSystem, t1: float, tau, rtol: float = 1e-11) -> np.ndarray:
    """``W(t1, τ)``, the response at ``t1`` to a unit impulse at ``τ`` (``τ <= t1``), by the adjoint.

    One backward run of ``λ' = -Aᵀ λ`` from ``λ(t1) = (1, 0, ...)`` gives
    ``W(t1, τ) = λ(τ)·B(τ)`` for every ``τ`` at once: the report's adjoint loops.
    """
    t1 = _finite(t1, "t1")
    tau_arr = np.atleast_1d(np.asarray(tau, dtype=float))
    start = system.span[0]
    slack = 1e-12 * max(abs(start), abs(t1), t1 - start, 1.0)  # a count-down t1 - T may land an ulp outside
    if tau_arr.size and (tau_arr.max() > t1 + slack or tau_arr.min() < start - slack):
        raise ProblemError(f"tau must lie in [{start:g}, {t1:g}]", system.problem.location)
    tau_arr = np.clip(tau_arr, start, t1)
    lo = float(tau_arr.min()) if tau_arr.size else t1
    _check_weighting(system, lo, t1)
    out = np.zeros(tau_arr.shape)
    lam = np.zeros(system.n)
    lam[0] = 1.0
    for a, b, piece in _adjoint_segments(system, t1, lo):
        # at a corner W takes the value of the segment above it (right-continuous in τ)
        inside = ((tau_arr < a) | (tau_arr == t1)) & (tau_arr >= b)
        grid = np.sort(tau_arr[inside])[::-1]
        sol = solve_ivp(lambda s, y, p=piece: p.adjoint(y, s), (a, b), lam, method="DOP853",
                        rtol=rtol, atol=1e-14, dense_output=True)
        if not sol.success:
            raise RunError(f"the adjoint run failed: {sol.message}")
        for v in grid:
            out[(tau_arr == v)] = float(sol.sol(v) @ piece.B(v))
        lam = sol.y[:, -1]
    return out if np.ndim(tau) else float(out[0])


def system_function_from_weighting(system: LinearSystem, t1, omega: float, t0: float | None = None,
                                   rtol: float = 1e-11):
    """``H(jω, t1) = ∫_{t0}^{t1} W(t1, τ) e^{-jω(t1-τ)} dτ`` (5), the input switched on at ``t0``.

    Computed by the adjoint with the transform accumulated as two extra
    states (for the wind filter :func:`analogsim.analysis.variance.zadeh_from_weighting`
    does the same with its own realization).  Equals the zero-state solution
    of (26) (:func:`solve_system_function` with ``start="zero"``).
    """
    omega = _finite(omega, "omega")
    t0 = system.span[0] if t0 is None else _finite(t0, "t0")
    values = []
    for t_end in np.atleast_1d(np.asarray(t1, dtype=float)):
        t_end = float(t_end)
        if t_end < t0:
            raise ProblemError(f"t1 = {t_end:g} is before the switch-on t0 = {t0:g}", system.problem.location)
        _check_weighting(system, t0, t_end)
        y = np.zeros(system.n + 2)
        y[0] = 1.0
        for a, b, piece in _adjoint_segments(system, t_end, t0):

            def rhs(s, state, p=piece, te=t_end):
                lam = state[:-2]
                g = float(lam @ p.B(s))
                phase = omega * (te - s)
                return [*p.adjoint(lam, s), -g * math.cos(phase), g * math.sin(phase)]

            sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=1e-14)
            if not sol.success:
                raise RunError(f"the adjoint run failed: {sol.message}")
            y = sol.y[:, -1]
        values.append(complex(y[-2], y[-1]))
    return values[0] if np.ndim(t1) == 0 else np.array(values)


def system_function_from_samples(tau, g, t1: float, omega: float) -> complex:
    """(5) from a sampled weighting function: ``∫ g(t1, τ) e^{-jω(t1-τ)} dτ`` over the samples.

    ``tau`` (either direction, e.g. the count-down of an adjoint run) and
    ``g = W(t1, τ)`` may come from anywhere: :func:`weighting_function`, the
    digital adjoint of :mod:`analogsim.analysis.adjoint`, or the recorded trace
    of an adjoint board.  Composite Simpson's rule on the (possibly uneven)
    samples; the integral runs from the lowest ``τ`` to the highest.
    """
    from scipy.integrate import simpson

    tau = np.asarray(tau, dtype=float)
    g = np.asarray(g, dtype=float)
    if tau.shape != g.shape or tau.ndim != 1 or tau.size < 3:
        raise ProblemError("tau and g must be matching one-dimensional arrays of at least 3 samples")
    order = np.argsort(tau)
    tau, g = tau[order], g[order]
    if np.any(np.diff(tau) <= 0) or not (np.all(np.isfinite(tau)) and np.all(np.isfinite(g))):
        raise ProblemError("tau must hold distinct finite values and g finite ones")
    omega, t1 = _finite(omega, "omega"), _finite(t1, "t1")
    kernel = g * np.exp(-1j * omega * (t1 - tau))
    return complex(simpson(kernel.real, x=tau), simpson(kernel.imag, x=tau))
