"""The adjoint of a linear time-varying problem with one white-noise input.

A problem file in state-space form,

    s' = A(t) s + B(t) x,      output y = s_k,

with ``x`` a table or function of the independent variable named as the
input, is read term by term (:func:`linear_system`): every term of every
equation must be a coefficient (numbers, params, tables, functions and the
independent variable) times one state, or times the input.  Its adjoint,
run in a reversed variable ``T = t1 - τ`` that starts at the output instant
``t1`` and runs down to the start ``t0``,

    dλ/dT = A(t1 - T)ᵀ λ,   λ(0) = e_k,
    g(t1, τ) = λ · B(τ)                      (the weighting function)
    σ²' = Q g²,  σ²(t1) = Q ∫_{t0}^{t1} g(t1, τ)² dτ

gives the variance of ``y(t1)`` for white noise of intensity ``Q``
(``E[x(t) x(t')] = Q δ(t - t')``) switched on at ``t0`` with zero state:
one run per output instant (docs/adjoint.md).

:func:`adjoint_problem` writes this as a problem file of its own (the
reference ``analogsim check`` compares the adjoint board with), with the
output instant ``t1`` a param and a count-down variable ``tau = t1 - T``.
A problem file calls a table only at its independent variable, so every
coefficient ``f(t)`` of the forward problem becomes a function of ``T``:
a table as the sum of hinges ``c + Σ dₖ·|t1 - T - xₖ|`` (the same
piecewise-linear function, constant beyond its ends), a function by putting
``t1 - T`` for its argument.

An equation that needs a derivative of the input (``b1 x'`` in the wind
filter) is written in state-space form first (docs/adjoint.md derives the
realization); a problem file has no derivative of a table to offer anyway.
Terms that hold neither a state nor the input (a deterministic forcing)
move the mean, not the variance: they are left out, with a warning.
"""

from __future__ import annotations

import ast
import copy
import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from ..errors import ProblemError, did_you_mean
from ..netlist.writer import format_number
from ..problem import Problem, parse_problem, solve_exact
from ..problem.names import call_name, prime_name, split_name
from .linear import LinearSystem, LinearTerm, dependencies
from .maxima import MARGIN, nice_ceiling
from .terms import expand_terms

__all__ = [
    "LinearTerm",
    "LinearSystem",
    "linear_system",
    "AdjointNames",
    "AdjointProblem",
    "adjoint_problem",
    "adjoint_names",
    "adjoint_text",
    "coefficient_values",
    "fresh_name",
    "signed_sum",
    "hinge_terms",
    "HINGES_PER_FUNCTION",
    "ESTIMATE_RUNS",
]

#: Hinges written into one function of the adjoint problem (expressions are limited to 2,000 characters).
HINGES_PER_FUNCTION = 24
#: Output instants the maxima of the adjoint are estimated at (evenly over the forward range).
ESTIMATE_RUNS = 8


def linear_system(problem: Problem, input: str, output: str) -> LinearSystem:
    """Read ``s' = A s + B x`` off ``problem``, ``x`` the table or function ``input``.

    Raises
    ------
    ProblemError
        naming the equation, for an input that is not a table or function, an
        output that is not a state, a term that is not linear in the state and
        the input, a function that uses the input, or an input that enters no
        equation.
    """
    coefficients = [*problem.tables, *problem.functions]
    if input not in coefficients:
        kind = "a variable" if input in problem.variables else "not a table or function of the problem"
        raise ProblemError(
            f"--input {input}: {kind}{did_you_mean(input, coefficients)}; the white-noise input must be a table or function of "
            f"{problem.independent.name} (there are: {', '.join(coefficients) or 'none'}); an input whose "
            "derivative the equations need is written in state-space form first (docs/adjoint.md, the forward board)",
            problem.location,
        )
    names, keys = problem.state_names(), problem.state_keys()
    if output not in names:
        raise ProblemError(f"--output {output}: not a state of the problem{did_you_mean(output, names)} (the state is {', '.join(names)})", problem.location)
    for name, fn in problem.functions.items():
        if name != input and input in dependencies(problem, {name}) - {name}:
            raise ProblemError(
                f"function {name} uses the input {input}: write the input only directly in the equations",
                fn.location,
            )
    x = call_name(input)
    ind = problem.independent.name
    factors = set(keys) | {call_name(n) for n in coefficients} | {ind}
    rows_a: list[list[LinearTerm]] = [[] for _ in keys]
    rows_b: list[list[LinearTerm]] = [[] for _ in keys]
    warnings: list[str] = []
    row = 0
    for v in problem.variables.values():
        for k in range(v.order - 1):  # the chain: d x^(k) = x^(k+1)
            rows_a[row + k].append(LinearTerm(1.0, (), row + k + 1))
        top = row + v.order - 1
        where = f"eq {prime_name(v.name, v.order)}"
        loc = problem.formulas[v.name].location if v.name in problem.formulas else problem.location
        try:
            poly = expand_terms(problem.equations[v.name].tree, dict(problem.params), factors, where)
        except ProblemError as err:
            raise ProblemError(err.message, loc) from None
        for key, c in poly.items():
            states = [f for f in key if f in keys]
            inputs = [f for f in key if f == x]
            rest = tuple(f for f in key if f not in keys and f != x)
            shown = " ".join(_display(f, ind) for f in key) or "1"
            if len(states) > 1 or (states and inputs) or len(inputs) > 1:
                raise ProblemError(
                    f"{where}: the term {c:.6g} {shown} is not linear in the state and the input {input}; "
                    "the adjoint needs s' = A(t) s + B(t) x",
                    loc,
                )
            if states:
                rows_a[top].append(LinearTerm(float(c), rest, keys.index(states[0])))
            elif inputs:
                rows_b[top].append(LinearTerm(float(c), rest, None))
            else:
                warnings.append(
                    f"{where}: the term {c:.6g} {shown} holds neither a state nor the input: a deterministic "
                    "forcing moves the mean, not the variance; left out of the adjoint"
                )
        row += v.order
    if not any(rows_b):
        raise ProblemError(f"the input {input} enters no equation of the problem", problem.location)
    return LinearSystem(
        problem, input, output, keys=tuple(keys), names=tuple(names), a_terms=tuple(tuple(r) for r in rows_a),
        b_terms=tuple(tuple(r) for r in rows_b), warnings=tuple(warnings),
    )


def _display(factor: str, ind: str) -> str:
    kind, base, order = split_name(factor)
    if kind == "call":
        return f"{base}({ind})"
    return prime_name(base, order) if kind == "derivative" else base


# ---------------------------------------------------------------------------
# The adjoint problem
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AdjointNames:
    """The names of the adjoint problem, none of them a name of the forward problem."""

    T: str  # the reversed independent variable, t1 - τ
    t1: str  # param: the output instant
    t0: str  # param: where the noise is switched on
    q: str  # param: the intensity
    tau: str  # variable: the count-down, τ = t1 - T
    sigma2: str  # variable: the accumulated variance
    lam: tuple[str, ...]  # one variable per forward state
    reversed: dict = field(default_factory=dict)  # forward table/function -> its function of T
    g: str = "g"  # output: the weighting function g = lam . B


def fresh_name(taken: set[str], base: str) -> str:
    """The first of ``base``, ``base_2``, ``base_3``, ... not in ``taken``; added to it."""
    name, i = base, 2
    while name in taken:
        name, i = f"{base}_{i}", i + 1
    taken.add(name)
    return name


def adjoint_names(system: LinearSystem) -> AdjointNames:
    """Names for the adjoint problem of ``system``, each the first of ``base``, ``base_2``, ... that the
    forward problem does not declare."""
    p = system.problem
    ind = p.independent.name
    taken = {ind, *p.params, *p.variables, *p.tables, *p.functions}

    fresh = partial(fresh_name, taken)

    T, t1, t0 = fresh("T"), fresh(f"{ind}1"), fresh(f"{ind}0")
    q, tau, sigma2 = fresh("q"), fresh("tau"), fresh("sigma2")
    lam = tuple(fresh("lam_" + key.replace("__d", "_d")) for key in system.keys)
    rev = {name: fresh(f"{name}_r") for name in system.calls}
    return AdjointNames(T, t1, t0, q, tau, sigma2, lam, rev, fresh("g"))


def hinge_terms(xs, ys) -> tuple[float, list[tuple[float, float]]]:
    """``f(u) = c + Σ d·|u - x|``: the piecewise-linear interpolant of ``(xs, ys)``,
    constant beyond its ends, as ``(c, [(d, x), ...])``."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    slopes = np.concatenate([[0.0], np.diff(ys) / np.diff(xs), [0.0]])
    d = np.diff(slopes) / 2.0  # at each corner, half the change of slope
    c = float(ys[0] - np.sum(d * np.abs(xs[0] - xs)))
    return c, [(float(dk), float(xk)) for dk, xk in zip(d, xs) if dk != 0.0]


def hinge_sums(xs, ys, argument: str) -> list[str]:
    """The table ``(xs, ys)`` as formulas in ``argument`` (see :func:`hinge_terms`):
    one signed sum per chunk of at most :data:`HINGES_PER_FUNCTION` hinges; the
    constant goes in the first.  Their sum is the interpolant."""
    c, hinges = hinge_terms(xs, ys)
    chunks = [hinges[i : i + HINGES_PER_FUNCTION] for i in range(0, len(hinges), HINGES_PER_FUNCTION)] or [[]]
    sums = []
    for n, chunk in enumerate(chunks):
        terms = [(d, f"abs({argument} - {_num(x)})" if x >= 0 else f"abs({argument} + {_num(-x)})") for d, x in chunk]
        if n == 0:
            terms.insert(0, (c, ""))
        sums.append(signed_sum(terms))
    return sums


def _num(x: float) -> str:
    return format_number(float(x))


def signed_sum(parts: list[tuple[float, str]]) -> str:
    """``c1*t1 + c2*t2 ...`` from ``[(c1, "t1"), ...]``, the signs written as operators (``"2"`` for
    ``(2, "")``, ``"0"`` for no parts)."""
    out = []
    for c, text in parts:
        mag = abs(c)
        body = text if mag == 1.0 and text else (f"{_num(mag)}*{text}" if text else _num(mag))
        sign = "-" if c < 0 else "+"
        out.append(f"{sign} {body}" if out else (f"-{body}" if c < 0 else body))
    return " ".join(out) if out else "0"


class _Reverse(ast.NodeTransformer):
    """A forward function body in the reversed variable: ``t -> (t1 - T)``, ``f(t) -> f_r(T)``."""

    def __init__(self, ind: str, names: AdjointNames):
        self.ind, self.names = ind, names

    def visit_Name(self, node: ast.Name):
        kind, base, _ = split_name(node.id)
        if kind == "call":
            return ast.Call(ast.Name(self.names.reversed[base], ast.Load()), [ast.Name(self.names.T, ast.Load())], [])
        if node.id == self.ind:
            return ast.BinOp(ast.Name(self.names.t1, ast.Load()), ast.Sub(), ast.Name(self.names.T, ast.Load()))
        return node


def _reversed_functions(system: LinearSystem, names: AdjointNames) -> list[str]:
    """``function ..._r(T) = ...`` lines for every coefficient the adjoint uses."""
    p = system.problem
    u = f"{names.t1} - {names.T}"
    lines = []
    for name in system.calls:
        target = names.reversed[name]
        if name in p.tables:
            sums = hinge_sums(*p.tables[name], u)
            if len(sums) == 1:
                lines.append(f"function {target}({names.T}) = {sums[0]}")
            else:
                parts = []
                for n, text in enumerate(sums):
                    part = f"{target}_{n + 1}"
                    lines.append(f"function {part}({names.T}) = {text}")
                    parts.append(f"{part}({names.T})")
                lines.append(f"function {target}({names.T}) = {' + '.join(parts)}")
        else:
            tree = _Reverse(p.independent.name, names).visit(copy.deepcopy(p.functions[name].expr.tree))
            lines.append(f"function {target}({names.T}) = {ast.unparse(ast.fix_missing_locations(tree))}")
    return lines


def _term_text(t: LinearTerm, system: LinearSystem, names: AdjointNames) -> tuple[float, str]:
    ind = system.problem.independent.name
    words = []
    for f in t.factors:
        kind, base, _ = split_name(f)
        words.append(f"{names.reversed[base]}({names.T})" if kind == "call" else f"({names.t1} - {names.T})" if f == ind else f)
    words.append(names.lam[t.state])
    return t.coefficient, "*".join(words)


@dataclass(frozen=True)
class AdjointProblem:
    """The adjoint of a :class:`LinearSystem` as a problem file (``text``) and a :class:`Problem`.

    ``maxima`` (by adjoint variable name, and ``"g"`` for the weighting
    function) are the estimated peaks over output instants spread across the
    forward range, times the scaler's margin, rounded up to 1, 2, 2.5, 5 × 10ⁿ;
    ``peaks`` are the estimated peaks themselves.
    """

    system: LinearSystem
    names: AdjointNames
    intensity: float
    text: str
    problem: Problem
    t0: float  # the forward start: the noise is switched on here
    t_top: float  # the forward end: the largest output instant
    maxima: dict = field(default_factory=dict)
    peaks: dict = field(default_factory=dict)

    def at(self, t1: float) -> Problem:
        """The adjoint problem for output instant ``t1`` (``t0 < t1``)."""
        if not t1 > self.t0:
            raise ProblemError(f"{self.names.t1} = {t1:g}: the output instant must lie above {self.names.t0} = {self.t0:g}")
        return self.problem.with_params(**{self.names.t1: float(t1)})

    def solve(self, t1: float, points: int = 801):
        """The exact digital solution of the adjoint for output instant ``t1``."""
        return solve_exact(self.at(t1), t_eval=np.linspace(0.0, t1 - self.t0, points))

    def variance(self, t1: float) -> float:
        """σ²(t1), digitally (the end value of the accumulated variance)."""
        return float(self.solve(t1, 2).traces[self.names.sigma2][-1])

    def weighting(self, t1: float, points: int = 801) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, g)``: the weighting function g(t1, τ) on ``points`` instants from t1 down to t0."""
        traces = self.solve(t1, points).traces
        return traces[self.names.tau], self.g_from(traces)

    def g_from(self, traces: dict) -> np.ndarray:
        """g = Σ λ_i B_i(τ) from a solution's (or a run's) traces of tau and the λ's."""
        tau = np.asarray(traces[self.names.tau], dtype=float)
        g = np.zeros_like(tau)
        for t in self.system.weighting_terms():
            g = g + t.coefficient * coefficient_values(self.system, t.factors, tau) * traces[self.names.lam[t.state]]
        return g

    def estimated_maxima(self, margin: float) -> tuple[dict, dict]:
        """``(maxima, peaks)`` from exact solutions of this adjoint for :data:`ESTIMATE_RUNS` output
        instants spread evenly over the forward range (its top included): the largest |value| of each
        variable and of g, times ``margin``, rounded up to 1, 2, 2.5 or 5 × 10ⁿ; the count-down's
        maximum covers the forward range."""
        names = self.names
        peaks: dict[str, float] = {}
        for t1 in np.linspace(self.t0, self.t_top, ESTIMATE_RUNS + 1)[1:]:
            traces = self.solve(float(t1), 401).traces
            for name in (*names.lam, names.sigma2):
                peaks[name] = max(peaks.get(name, 0.0), float(np.max(np.abs(traces[name]))))
            peaks["g"] = max(peaks.get("g", 0.0), float(np.max(np.abs(self.g_from(traces)))))
        maxima = {name: nice_ceiling(margin * v) if v > 0 else 1.0 for name, v in peaks.items()}
        maxima[names.tau] = nice_ceiling(max(abs(self.t0), abs(self.t_top)))
        return maxima, peaks


def coefficient_values(system: LinearSystem, factors: tuple[str, ...], t) -> np.ndarray:
    """``Π factors`` at the forward independent variable ``t``."""
    p = system.problem
    out = np.ones_like(np.asarray(t, dtype=float))
    for f in factors:
        kind, base, _ = split_name(f)
        out = out * (np.asarray(p.coefficient(base, t), dtype=float) if kind == "call" else t)
    return out


def adjoint_problem(problem: Problem, input: str, output: str, intensity: float = 1.0,
                    path: str = "<adjoint>", margin: float | None = None) -> AdjointProblem:
    """The adjoint problem of ``problem`` (see the module doc), with its maxima estimated.

    The maxima are :meth:`AdjointProblem.estimated_maxima` with ``margin``
    (default the scaler's).

    Raises
    ------
    ProblemError
        as :func:`linear_system`, for an intensity that is not a positive
        number, or if the adjoint cannot be solved.
    """
    if not (isinstance(intensity, (int, float)) and math.isfinite(intensity) and intensity > 0):
        raise ProblemError(f"--intensity {intensity!r}: expected a positive number")
    margin = MARGIN if margin is None else float(margin)
    system = linear_system(problem, input, output)
    names = adjoint_names(system)
    ind = problem.independent
    draft = AdjointProblem(system, names, float(intensity), "", parse_problem(adjoint_text(system, names, intensity), path),
                           float(ind.start), float(ind.stop))
    maxima, peaks = draft.estimated_maxima(margin)
    text = adjoint_text(system, names, intensity, maxima)
    return AdjointProblem(system, names, float(intensity), text, parse_problem(text, path), float(ind.start),
                          float(ind.stop), maxima, peaks)


def _g_text(system: LinearSystem, names: AdjointNames) -> str:
    return signed_sum([_term_text(t, system, names) for t in system.weighting_terms()])


def adjoint_text(system: LinearSystem, names: AdjointNames, intensity: float, maxima: dict | None = None, *,
                 header: list[str] | None = None, starts: dict[int, str] | None = None, setup: tuple[str, ...] = ()) -> str:
    """The adjoint problem file (see the module doc); ``maxima`` (by variable name) are written as ``max=``.

    ``header`` (the comment lines and the title) and ``starts`` (λ(0) by state index, as a number or
    a param; the other λ start at 0) default to those of the output state, ``λ(0) = e_k``;
    ``setup`` lines follow the forward params (the params a start uses).
    """
    p = system.problem
    ind = p.independent
    maxima = maxima or {}
    unit = f" unit={ind.unit}" if ind.unit else ""
    starts = {system.output_state: "1"} if starts is None else starts

    def var(name: str, extra: str = "") -> str:
        m = maxima.get(name)
        return f"var {name}{extra}" + (f" max={_num(m)}" if m else "")

    out_name = system.output
    header = header or [
        f"# The adjoint of {Path(p.path).name} for white noise {system.input}({ind.name}) of intensity {names.q}, output {out_name};",
        "# written by analogsim adjoint (analogsim.analysis.adjoint): edit the forward problem, not this file.",
        f"# {names.T} = {names.t1} - tau runs from 0 at the output instant {names.t1} down to {names.t0}; the forward",
        f"# coefficients appear as functions of {names.T} (a table as a sum of hinges: the same straight segments,",
        "# constant beyond the ends).",
        f"#   {names.lam[0]}... : the adjoint state, d lam/d{names.T} = A({names.t1} - {names.T})^T lam, lam(0) = e_{out_name}",
        f"#   {names.sigma2}' = {names.q}*g^2, g = lam . B: the weighting function g({names.t1}, tau);",
        f"#   {names.sigma2}({names.t1} - {names.t0}) is the variance of {out_name}({names.t1}).",
        f"title Adjoint of {p.title or out_name}: weighting function and variance of {out_name} at {names.t1}",
    ]
    lines = [
        *header,
        "",
        f"independent {names.T}{unit} from=0 to={names.t1} - {names.t0}",
        "",
        f"param {names.t1} = {_num(ind.stop)}              # the output instant ({ind.unit or 'units'})",
        f"param {names.t0} = {_num(ind.start)}              # the noise is switched on here, the state at rest",
        f"param {names.q} = {_num(intensity)}               # white-noise intensity: E[x(t) x(t')] = q delta(t - t')",
    ]
    lines += [f"param {k} = {_num(v)}" for k, v in p.params.items()]
    lines += [*setup, "", *_reversed_functions(system, names), ""]
    lines += [var(names.tau, unit), f"init {names.tau} = {names.t1}", f"eq {names.tau}' = -1", ""]
    for j, lam in enumerate(names.lam):
        lines.append(var(lam))
        if j in starts:
            lines.append(f"init {lam} = {starts[j]}")
        lines.append(f"eq {lam}' = {signed_sum([_term_text(t, system, names) for t in system.adjoint_terms(j)])}")
    g = _g_text(system, names)
    lines += ["", var(names.sigma2), f"eq {names.sigma2}' = {names.q}*({g})**2",
              f"output {names.g} = {g}    # the weighting function, which the board's channel g shows"]
    return "\n".join(lines) + "\n"
