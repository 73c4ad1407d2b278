"""The adjoint for an algebraic output: ``y = C(t)·s`` instead of a state.

:mod:`analogsim.analysis.adjoint` derives the adjoint of ``s' = A(t) s + B(t) x``
for an output that is one state, ``λ(t1) = e_k``.  A load such as a bending
moment is an *output* of the state (``output BM = a61(t)*p + ...`` in a
problem file), and its adjoint starts from the output's coefficients at the
output instant:

    dλ/dT = A(t1 - T)ᵀ λ,   λ(0) = C(t1)ᵀ,   g(t1, τ) = λ·B(τ),   σ² = Q ∫ g² dτ.

Everything else is the state adjoint's: the reversed variable ``T``, the
count-down ``tau``, the coefficient tables as sums of hinges of ``T``, the
estimate runs for the maxima.  What changes:

* **the start.**  ``C(t1)`` depends on the output instant, which is a param
  (``t1``), and a problem's ``init`` takes numbers and params only.  Each
  coefficient table ``c(t)`` of the output becomes a param of ``t1`` -- the
  same hinge sum, ``c0 + Σ dₖ·|t1 - tₖ|`` (split over several params when it
  is long) -- and ``init lam_s = ...`` uses it.  So ``--set t1=60`` moves the
  start with the output instant, on the board and in the problem alike.
* **the board** (:func:`analogsim.scaling.adjoint_board.output_adjoint_board`).
  The λ integrators' ICs are those params over each λ's maximum
  (``ic=lam0_p/2e8``, negated on an integrator that holds ``-λ``): the
  operator's IC pots, set from the output coefficients at ``t1`` for each run.

An output term must be a coefficient times one state; its coefficient may be
numbers, params, tables and the independent variable (a function would have
no value at ``t1`` a param can express).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

from ..errors import ProblemError
from ..problem import Problem, parse_problem
from ..problem.names import call_name, split_name
from .adjoint import AdjointProblem, adjoint_names, adjoint_text, fresh_name, hinge_sums, linear_system, signed_sum
from .linear import LinearTerm
from .maxima import MARGIN
from .terms import expand_terms

__all__ = ["OutputAdjoint", "output_adjoint_problem", "maxima_of"]


@dataclass(frozen=True)
class OutputAdjoint(AdjointProblem):
    """An :class:`AdjointProblem` whose output is ``output`` (a problem output):
    ``start`` lists, per state index, the output terms ``c·Πf`` that set λ(0);
    ``start_params`` the param holding λ(0) of each such state; ``setup`` the
    param lines (text) that define them."""

    output: str = ""
    start: dict = field(default_factory=dict)
    start_params: dict = field(default_factory=dict)
    setup: tuple = ()


def _output_terms(problem: Problem, output: str) -> dict[int, list[LinearTerm]]:
    """``{state index: [LinearTerm]}``: the output's terms, each a coefficient times one state."""
    if output not in problem.outputs:
        known = ", ".join(problem.outputs) or "none"
        raise ProblemError(f"--output {output}: not an output of the problem (outputs: {known})", problem.location)
    o = problem.outputs[output]
    keys = problem.state_keys()
    ind = problem.independent.name
    tables = {call_name(n) for n in problem.tables}
    factors = set(keys) | tables | {call_name(n) for n in problem.functions} | {ind}
    poly = expand_terms(o.expr.tree, dict(problem.params), factors, f"output {output}")
    out: dict[int, list[LinearTerm]] = {}
    for key, c in poly.items():
        states = [f for f in key if f in keys]
        rest = tuple(f for f in key if f not in keys)
        bad = [f for f in rest if f != ind and f not in tables]
        if len(states) != 1 or bad:
            why = ("a function" if bad else "not linear in the state")
            raise ProblemError(
                f"output {output}: the term {c:.6g} {' '.join(key) or '1'} is {why}; the adjoint of an output needs "
                "C(t)·s with coefficients of numbers, params, tables and the independent variable",
                o.location,
            )
        out.setdefault(keys.index(states[0]), []).append(LinearTerm(float(c), rest, keys.index(states[0])))
    if not out:
        raise ProblemError(f"output {output} holds no state", o.location)
    return out


def _start_params(problem: Problem, names, start: dict[int, list[LinearTerm]], keys, taken: set[str]):
    """The param lines holding each table of the output at ``t1`` and λ(0) of each state."""
    t1 = names.t1
    ind = problem.independent.name

    fresh = partial(fresh_name, taken)

    lines: list[str] = []
    at_t1: dict[str, str] = {}
    tables = sorted({f for terms in start.values() for t in terms for f in t.factors if f != ind})
    for f in tables:
        base = split_name(f)[1]
        sums = hinge_sums(*problem.tables[base], t1)
        target = fresh(f"{base}_{t1}")
        if len(sums) == 1:
            lines.append(f"param {target} = {sums[0]}")
        else:
            parts = []
            for n, text in enumerate(sums):
                part = fresh(f"{target}_{n + 1}")
                lines.append(f"param {part} = {text}")
                parts.append(part)
            lines.append(f"param {target} = {' + '.join(parts)}")
        at_t1[f] = target
    params: dict[int, str] = {}
    for j, terms in sorted(start.items()):
        name = fresh(f"lam0_{keys[j].replace('__d', '_d')}")
        words = [(t.coefficient, "*".join(at_t1[f] if f != ind else t1 for f in t.factors)) for t in terms]
        lines.append(f"param {name} = {signed_sum(words)}")
        params[j] = name
    return lines, params


def _text(system, names, intensity: float, output: str, start_lines, start_params, maxima=None) -> str:
    p = system.problem
    ind = p.independent
    starts = ", ".join(f"{names.lam[j]}(0) = {start_params[j]}" for j in sorted(start_params))
    header = [
        f"# The adjoint of {p.path.rsplit('/', 1)[-1]} for white noise {system.input}({ind.name}) of intensity {names.q}, "
        f"output {output} = {p.outputs[output].formula.text};",
        "# written by analogsim.analysis.output_adjoint: edit the forward problem, not this file.",
        f"# {names.T} = {names.t1} - tau runs from 0 at the output instant {names.t1} down to {names.t0}; the forward",
        f"# coefficients appear as functions of {names.T} (a table as a sum of hinges: the same straight segments,",
        "# constant beyond the ends).",
        f"#   {names.lam[0]}... : the adjoint state, d lam/d{names.T} = A({names.t1} - {names.T})^T lam, lam(0) = C({names.t1}):",
        f"#   {starts} (the output's coefficients at {names.t1}, params of {names.t1});",
        f"#   {names.sigma2}' = {names.q}*g^2, g = lam . B: the weighting function g({names.t1}, tau);",
        f"#   {names.sigma2}({names.t1} - {names.t0}) is the variance of {output}({names.t1}).",
        f"title Adjoint of {p.title or output}: weighting function and variance of {output} at {names.t1}",
    ]
    setup = ("", f"# the output's coefficients at {names.t1}, and lam(0) = C({names.t1})", *start_lines)
    return adjoint_text(system, names, intensity, maxima, header=header, starts=start_params, setup=setup)


def output_adjoint_problem(problem: Problem, input: str, output: str, intensity: float = 1.0,
                           path: str = "<adjoint>", margin: float | None = None,
                           maxima: dict | None = None) -> OutputAdjoint:
    """The adjoint problem for the variance of ``output`` (a problem output), maxima estimated.

    As :func:`analogsim.analysis.adjoint.adjoint_problem`, with ``λ(0) = C(t1)``.
    ``maxima`` (by adjoint variable name, and ``"g"``) skips the estimate runs:
    the maxima of an adjoint written before, read back with
    :func:`maxima_of` (the estimate runs solve the adjoint exactly
    :data:`~analogsim.analysis.adjoint.ESTIMATE_RUNS` times, which takes a
    while when the coefficient tables are long).

    Raises
    ------
    ProblemError
        as ``adjoint_problem``; for an output that is not a problem output, or a
        term of it that is not a coefficient (numbers, params, tables, the
        independent variable) times one state.
    """
    if not (isinstance(intensity, (int, float)) and math.isfinite(intensity) and intensity > 0):
        raise ProblemError(f"--intensity {intensity!r}: expected a positive number")
    margin = MARGIN if margin is None else float(margin)
    start = _output_terms(problem, output)
    system = linear_system(problem, input, problem.state_names()[min(start)])
    names = adjoint_names(system)
    taken = {problem.independent.name, *problem.params, *problem.variables, *problem.tables, *problem.functions,
             *problem.outputs, names.T, names.t1, names.t0, names.q, names.tau, names.sigma2, *names.lam,
             *names.reversed.values()}
    start_lines, start_params = _start_params(problem, names, start, problem.state_keys(), taken)
    ind = problem.independent

    def build(text: str, maxima=None, peaks=None) -> OutputAdjoint:
        return OutputAdjoint(system, names, float(intensity), text, parse_problem(text, path), float(ind.start),
                             float(ind.stop), maxima or {}, peaks or {}, output, start, start_params,
                             tuple(start_lines))

    if maxima is not None:
        wanted = {*names.lam, names.sigma2, names.tau, "g"}
        if set(maxima) != wanted:
            raise ProblemError(f"maxima for {', '.join(sorted(set(maxima) ^ wanted))}: expected exactly "
                               f"{', '.join(sorted(wanted))}")
        maxima = {k: float(v) for k, v in maxima.items()}
        return build(_text(system, names, intensity, output, start_lines, start_params, maxima), maxima, {})
    draft = build(_text(system, names, intensity, output, start_lines, start_params))
    maxima, peaks = draft.estimated_maxima(margin)
    text = _text(system, names, intensity, output, start_lines, start_params, maxima)
    return build(text, maxima, peaks)


def maxima_of(adjoint_problem: Problem, g_max: float) -> dict[str, float]:
    """The stated maxima of a written adjoint problem (every variable's ``max=``), and ``g``."""
    out = {name: v.max for name, v in adjoint_problem.variables.items() if v.max is not None}
    out["g"] = float(g_max)
    return out
