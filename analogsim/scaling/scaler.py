"""The automatic scaler: a problem in problem units -> a runnable patchboard.

The steps are those a programmer of the period followed by hand:

1. **Maxima.** Each variable and derivative gets a maximum (one machine unit
   stands for it): the problem's estimate where it gives one, otherwise a
   digital estimate run times a margin, rounded up to 1, 2, 2.5 or 5 × 10ⁿ.
   Coefficient functions take the largest value of their table.
2. **Time scale** β (problem units per machine second): as given, or the
   largest of 1 (real time) and slower that keeps every coefficient ≤ 10,
   i.e. within one pot on a gain-10 input.  The REAC ran in real time or
   slower, so the scaler never speeds a problem up unasked.
3. **Chains.** A variable of order n is a chain of n integrators; the
   integrator from derivative k+1 to k has the coefficient β·M[k+1]/M[k].
   The top integrator sums the terms of the equation, each
   ``c·f1·f2…`` becoming ``β·c·M(f1)·M(f2)…/M[n-1]`` on a pot (products
   through multipliers).
4. **Signs.** Every amplifier inverts, so each chain alternates sign; the
   sign of each chain's top is chosen (all 2^V choices are tried) so the
   board needs as few inverters as possible.
5. **Settings.** A coefficient ≤ 1 is a pot; 1 < G ≤ 10 a pot of G/10 on a
   gain-10 input; exactly 1 or 10 a direct input.  Pots below 0.05 draw a
   warning: the dial's resolution costs them precision.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.maxima import MARGIN, nice_ceiling, nice_floor
from ..analysis.terms import expand_terms
from ..errors import ProblemError
from ..expr import parse_expr
from ..netlist.ir import Board, Channel, Element, Input, Table, TimeBase
from ..netlist.writer import format_number
from ..problem import solve_exact
from ..problem.names import call_name, derivative_name, display_name, prime_name
from .outputs import output_terms, patch_outputs

__all__ = ["ScaledBoard", "scale_problem", "setting_text", "term_source", "SMALL_POT", "MAX_COEFFICIENT", "FUNCTION_POINTS", "ESTIMATE_EVALUATIONS"]

#: Pot settings below this lose precision on a 4-digit dial.
SMALL_POT = 0.05
#: The largest coefficient one pot and a gain-10 input make.
MAX_COEFFICIENT = 10.0
#: Right-hand-side evaluations the estimate run of the maxima may take (a third more than the
#: largest shipped problem takes): a problem the solver cannot get through is given up.
ESTIMATE_EVALUATIONS = 100_000
#: Points of a table sampled from a function expression.
FUNCTION_POINTS = 401


@dataclass
class ScaledBoard:
    board: Board
    time_scale: float
    maxima: dict[str, float]
    warnings: list[str] = field(default_factory=list)

    @property
    def text(self) -> str:
        return self.board.write()


@dataclass(frozen=True)
class _Factor:
    key: str  # name inside equations: x, x__d1, a0__call, t
    net: str  # net name of its positive machine variable
    maximum: float
    sign: int = 1  # sign of the net that exists without an inverter


class _Builder:
    """Collects elements with designators in the period's lettering."""

    def __init__(self, warnings: list[str]):
        self.elements: list[Element] = []
        self.counts = {"A": 0, "P": 0, "M": 0, "F": 0, "R": 0}
        self.pot_nets = 0
        self.warnings = warnings

    def add(self, letter: str, kind: str, output: str, inputs=(), params=(), comment: str = "") -> str:
        self.counts[letter] += 1
        des = f"{letter}{self.counts[letter]}"
        self.elements.append(Element(des, kind, output, tuple(inputs), tuple(params), comment))
        return des

    def coefficient_input(self, source: str, g: float, what: str) -> Input:
        """An input worth ``g`` times ``source``: direct, or through a pot."""
        if not g > 0:
            raise ProblemError(f"coefficient {g:.4g} of {what}: too small to patch (the time scale or the maxima lie too far out)")
        for gain in (1.0, 10.0):
            if math.isclose(g, gain, rel_tol=1e-12):
                return Input(source, gain)
        gain = 1.0 if g <= 1 else 10.0
        k = g / gain
        if g > MAX_COEFFICIENT * (1 + 1e-12):
            raise ProblemError(f"coefficient {g:.4g} of {what} is above {MAX_COEFFICIENT:g}")
        self.pot_nets += 1
        out = f"p{self.pot_nets}"
        des = self.add("P", "pot", out, [Input(source)], [("k", setting_text(k))], f"{what}: coefficient {g:.6g}" + (" (gain 10)" if gain == 10 else ""))
        if k < SMALL_POT * (1 - 1e-9):
            self.warnings.append(f"pot {des} setting {k:.4g} is below {SMALL_POT:g}: {what} loses precision (rescale)")
        return Input(out, gain)


def scale_problem(problem, *, time_scale: float | None = None, problem_ref: str = "", margin: float = MARGIN) -> ScaledBoard:
    """Scale ``problem`` (a :class:`analogsim.problem.Problem`) into a board.

    ``problem_ref`` is how the board names its problem file (relative to the
    board).  Raises :class:`ProblemError` for equations the scaler cannot patch.
    """
    warnings: list[str] = []
    ind = problem.independent
    variables = list(problem.variables.values())
    if not variables:
        raise ProblemError("the problem has no variables to scale", problem.location)

    observed = _estimate_peaks(problem, variables)
    maxima = _state_maxima(variables, observed, margin, warnings)
    factors, t_max = _factors(problem, variables, maxima)
    terms = _equation_terms(problem, variables, factors)
    # outputs (output NAME = EXPR): their coefficient tables need function generators too (scaling/outputs.py)
    out_terms = output_terms(problem, set(factors)) if problem.outputs else {}
    states = _state_keys(variables)
    used_calls = {f for poly in (*terms.values(), *out_terms.values()) for key in poly for f in key if f not in states}

    beta = _time_scale(variables, terms, factors, maxima, t_max if used_calls else None, time_scale)
    plan = _best_signs(variables, terms, factors, beta, maxima)

    b = _Builder(warnings)
    refs_needed = {"+ref": False, "-ref": False}
    tables = _time_base_and_generators(problem, b, factors, used_calls, beta, t_max, refs_needed)
    for v in variables:
        _integrator_chain(v, terms[v.name], factors, maxima, plan, beta, b, refs_needed)
    output_channels: list[Channel] = []
    if problem.outputs:  # one summer per output, before the inverters are placed (scaling/outputs.py)
        output_channels = patch_outputs(problem, out_terms, factors, plan, b, refs_needed, observed, margin, warnings,
                                        b.coefficient_input, maxima)
    for (key, sign) in sorted(plan.inverters):
        b.add("A", "inv", plan.net_of[(key, sign)], [Input(plan.net_of[(key, -sign)])], (), "sign change")
    if refs_needed["+ref"]:
        b.add("R", "ref", "+ref", (), [("value", "+1")], "+100 V")
    if refs_needed["-ref"]:
        b.add("R", "ref", "-ref", (), [("value", "-1")], "-100 V")

    channels = [*_state_channels(problem, variables, plan, maxima), *output_channels]
    if used_calls:
        channels.append(Channel(ind.name, factors[ind.name].net, t_max, ind.unit))
    operate = (ind.stop - ind.start) / beta
    board = Board(
        path=None,
        title=f"{problem.title or Path(problem.path).stem} (scaled by analogsim scale)",
        profile="ideal",
        operate=parse_expr(format_number(float(f"{operate:.12g}"))),
        time=TimeBase(ind.unit or "s", beta, ind.start),
        problem=problem_ref,
        tables=tuple(tables),
        elements=tuple(b.elements),
        channels=tuple(channels),
    )
    return ScaledBoard(board, beta, maxima, warnings)


def _estimate_peaks(problem, variables) -> dict[str, float]:
    """The largest ``|x|`` of every trace of an exact digital run ({} if it fails and no maximum is missing)."""
    ind = problem.independent
    needs_estimate = any(v.maxima.get(k) is None for v in variables for k in range(v.order))
    needs_estimate = needs_estimate or any(o.max is None for o in problem.outputs.values())
    try:
        grid = np.linspace(ind.start, ind.stop, 2001)
        estimate = solve_exact(problem, t_eval=grid, max_evaluations=ESTIMATE_EVALUATIONS)
        observed = {name: float(np.max(np.abs(tr))) for name, tr in estimate.traces.items()}
        for name, value in observed.items():
            if not math.isfinite(value):
                raise ProblemError(f"the estimate run gives |{name}| = {value}: not finite", problem.location)
        return observed
    except ProblemError as err:
        if needs_estimate:
            raise ProblemError(f"a maximum is missing and the estimate run failed: {err.message}", problem.location) from None
    return {}


def _state_maxima(variables, observed: dict[str, float], margin: float, warnings: list[str]) -> dict[str, float]:
    """Each variable's and derivative's maximum: as stated, or the estimate's peak times the margin."""
    maxima: dict[str, float] = {}
    for v in variables:
        for k in range(v.order):
            name = prime_name(v.name, k)
            given = v.maxima.get(k)
            seen = observed.get(name)
            if given is None:
                maxima[name] = nice_ceiling(seen * margin) if seen else 1.0
                warnings.append(
                    f"maximum of {name} estimated from a digital run: |{name}| reaches {seen:.4g}, "
                    f"times the margin {margin:g} gives {maxima[name]:g}"
                )
            else:
                maxima[name] = float(given)
                if seen is not None and seen > given * (1 + 1e-9):
                    warnings.append(
                        f"the estimate run reaches |{name}| = {seen:.4g}, above its stated maximum {given:g}: "
                        "the board will overload"
                    )
    return maxima


def _coefficient_table(problem, name: str):
    """``(xs, ys)`` of a coefficient: a table's rows, a function sampled over the range."""
    if name in problem.tables:
        return problem.tables[name]
    ind = problem.independent
    xs = np.linspace(ind.start, ind.stop, FUNCTION_POINTS)
    # (a constant function gives one number: repeated)
    return xs, np.broadcast_to(np.asarray(problem.coefficient(name, xs), dtype=float), xs.shape)


def _factors(problem, variables, maxima: dict[str, float]) -> tuple[dict[str, _Factor], float]:
    """Every factor a term may hold (states, coefficients, the independent variable), and the time base's maximum."""
    ind = problem.independent
    factors: dict[str, _Factor] = {}
    for v in variables:
        for k in range(v.order):
            factors[derivative_name(v.name, k)] = _Factor(derivative_name(v.name, k), prime_name(v.name, k), maxima[prime_name(v.name, k)])
    t_max = nice_ceiling(max(abs(ind.start), abs(ind.stop)))
    factors[ind.name] = _Factor(ind.name, ind.name, t_max)
    for name in [*problem.tables, *problem.functions]:
        _, ys = _coefficient_table(problem, name)
        peak = float(np.max(np.abs(ys)))
        if not math.isfinite(peak):
            raise ProblemError(f"{name} is not finite over {ind.name} from {ind.start:g} to {ind.stop:g}: it cannot be patched",
                               problem.location)
        factors[call_name(name)] = _Factor(call_name(name), name, nice_ceiling(peak) if peak > 0 else 1.0)
    return factors, t_max


def _equation_terms(problem, variables, factors: dict[str, _Factor]) -> dict[str, dict]:
    """Each variable's equation as ``{(factor, ...): coefficient}``."""
    terms: dict[str, dict] = {}
    for v in variables:
        where = f"{problem.path}: eq {prime_name(v.name, v.order)}"
        loc = problem.formulas[v.name].location if v.name in problem.formulas else problem.location
        try:
            terms[v.name] = expand_terms(problem.equations[v.name].tree, dict(problem.params), set(factors), where)
        except ProblemError as err:
            raise ProblemError(err.message.split(": ", 1)[-1] if err.message.startswith(where) else err.message, loc) from None
    return terms


def _time_scale(variables, terms, factors, maxima, t_max: float | None, time_scale: float | None) -> float:
    """β: as given (checked), or real time unless a coefficient would pass :data:`MAX_COEFFICIENT`.

    ``t_max`` is the time base's maximum when the board has one, else None.
    """

    def coefficients(beta: float) -> list[float]:
        out = []
        for v in variables:
            top = maxima[prime_name(v.name, v.order - 1)]
            for k in range(v.order - 1):
                out.append(beta * maxima[prime_name(v.name, k + 1)] / maxima[prime_name(v.name, k)])
            for key, c in terms[v.name].items():
                out.append(beta * abs(c) * math.prod(factors[f].maximum for f in key) / top)
        if t_max is not None:
            out.append(beta / t_max)
        return out

    g1 = max(coefficients(1.0), default=1.0)
    if not math.isfinite(g1):
        raise ProblemError(
            f"a coefficient of the scaled equations comes to {g1} (beyond floating point): the problem's constants "
            "or maxima are too large or too small to patch"
        )
    if time_scale is None:
        return 1.0 if g1 <= MAX_COEFFICIENT else nice_floor(MAX_COEFFICIENT / g1)
    beta = float(time_scale)
    if not (math.isfinite(beta) and beta > 0):
        raise ProblemError(f"time scale {time_scale!r}: expected a positive number of problem units per machine second")
    if beta * g1 > MAX_COEFFICIENT * (1 + 1e-12):
        raise ProblemError(
            f"time scale {beta:g} makes a coefficient of {beta * g1:.4g}, above the {MAX_COEFFICIENT:g} a pot on a "
            f"gain-10 input can make; use at most {MAX_COEFFICIENT / g1:.4g}"
        )
    return beta


def _time_base_and_generators(problem, b: _Builder, factors, used_calls: set[str], beta: float, t_max: float,
                              refs_needed: dict) -> list[Table]:
    """The time base and one function generator per coefficient the terms use; returns their tables."""
    tables: list[Table] = []
    if not used_calls:
        return tables
    ind = problem.independent
    refs_needed["-ref"] = True
    tb_net = factors[ind.name].net
    rate = beta / t_max
    b.add("A", "int", tb_net, [b.coefficient_input("-ref", rate, f"time base {ind.name}/{t_max:g}")],
          [("ic", setting_text(ind.start / t_max))], f"time base: {ind.name}/{t_max:g} {ind.unit}")
    for key in sorted(used_calls):
        f = factors[key]
        if key == ind.name:
            continue
        name = f.net
        xs, ys = _coefficient_table(problem, name)
        tables.append(Table(f"{name}_bar", tuple(float(x) / t_max for x in xs), tuple(float(y) / f.maximum for y in ys),
                            (), f"{name}({ind.name}) / {f.maximum:g}"))
        b.add("F", "fgen", f.net, [Input(tb_net)], [("table", f"{name}_bar")], f"{name}({ind.name}) / {f.maximum:g}")
    return tables


def _integrator_chain(v, terms: dict, factors, maxima, plan: _Plan, beta: float, b: _Builder, refs_needed: dict) -> None:
    """The chain of ``v.order`` integrators, the top one summing the terms of the equation."""
    n = v.order
    top = prime_name(v.name, n - 1)
    for k in range(n - 1, -1, -1):
        key = derivative_name(v.name, k)
        out = plan.net_of[(key, plan.state_sign[key])]
        ic = plan.state_sign[key] * v.initial[k] / maxima[prime_name(v.name, k)]
        if k == n - 1:
            inputs = []
            for term_key, c in terms.items():
                g = beta * c * math.prod(factors[f].maximum for f in term_key) / maxima[top]
                sigma = -int(np.sign(plan.state_sign[key] * g))
                source = term_source(term_key, sigma, plan, b, factors, refs_needed)
                inputs.append(b.coefficient_input(source, abs(g), _describe(term_key, c, v, n)))
            comment = f"{prime_name(v.name, k)} = ∫ {prime_name(v.name, n)} (the eq), over {maxima[top]:g}"
        else:
            above = derivative_name(v.name, k + 1)
            g = beta * maxima[prime_name(v.name, k + 1)] / maxima[prime_name(v.name, k)]
            inputs = [b.coefficient_input(plan.net_of[(above, plan.state_sign[above])], g, f"{prime_name(v.name, k + 1)} -> {prime_name(v.name, k)}")]
            comment = f"{prime_name(v.name, k)} = ∫ {prime_name(v.name, k + 1)}, over {maxima[prime_name(v.name, k)]:g}"
        sign_text = "-" if plan.state_sign[key] < 0 else ""
        b.add("A", "int", out, inputs, [("ic", setting_text(ic))], f"{sign_text}{comment}")
        if abs(ic) > 1:
            b.warnings.append(f"initial {prime_name(v.name, k)} is {abs(ic):.4g} machine units: beyond full scale")


def _state_channels(problem, variables, plan: _Plan, maxima) -> list[Channel]:
    """One recorder channel per variable and derivative."""
    channels = []
    for v in variables:
        for k in range(v.order):
            key = derivative_name(v.name, k)
            name = v.name if k == 0 else f"{v.name}_d{k}"
            unit = problem.units().get(prime_name(v.name, k), "")
            sign = plan.state_sign[key]
            if sign < 0 and (key, 1) in plan.inverters:
                sign = 1  # record the positive net where an inverter makes one anyway
            channels.append(Channel(name, plan.net_of[(key, sign)], sign * maxima[prime_name(v.name, k)], unit.replace(" ", ""),
                                    "" if k == 0 else prime_name(v.name, k)))
    return channels


def setting_text(x: float) -> str:
    """A setting as a board writes it: twelve significant digits, the shortest text."""
    return format_number(float(f"{x:.12g}"))


def _state_keys(variables) -> set[str]:
    return {derivative_name(v.name, k) for v in variables for k in range(v.order)}


def _describe(key, c, v, n) -> str:
    if not key:  # a constant term: the reference bus through a pot
        return f"the constant {c:.6g} in {prime_name(v.name, n)}"
    names = " ".join(display_name(f) for f in key)
    return f"{c:.6g} {names} in {prime_name(v.name, n)}"


@dataclass
class _Plan:
    state_sign: dict[str, int]
    inverters: set[tuple[str, int]]
    choices: dict  # (var, term key) -> tuple of factor signs
    net_of: dict[tuple[str, int], str]
    products: dict = field(default_factory=dict)


def _available(key: str, state_sign: dict[str, int]) -> int:
    return state_sign.get(key, 1)


def _best_signs(variables, terms, factors, beta, maxima) -> _Plan:
    """Try every choice of sign for each chain's top; keep the one needing fewest inverters."""
    best = None
    for tops in itertools.product((1, -1), repeat=len(variables)) if len(variables) <= 10 else [(1,) * len(variables)]:
        state_sign: dict[str, int] = {}
        for v, s in zip(variables, tops):
            for k in range(v.order):
                state_sign[derivative_name(v.name, k)] = s * (-1) ** (v.order - 1 - k)
        inverters: set[tuple[str, int]] = set()
        choices = {}
        for v in variables:
            top_sign = state_sign[derivative_name(v.name, v.order - 1)]
            for key, c in terms[v.name].items():
                g = beta * c * math.prod(factors[f].maximum for f in key) / maxima[prime_name(v.name, v.order - 1)]
                sigma = -int(np.sign(top_sign * g))
                if not key:
                    choices[(v.name, key)] = ()
                    continue
                signs = [_available(f, state_sign) for f in key]
                if math.prod(signs) != sigma:
                    # flip one factor, preferring one whose inverted net already exists
                    j = next((i for i, f in enumerate(key) if (f, -signs[i]) in inverters), 0)
                    signs[j] = -signs[j]
                    inverters.add((key[j], signs[j]))
                choices[(v.name, key)] = tuple(signs)
        cost = len(inverters)
        if best is None or cost < best[0]:
            best = (cost, state_sign, inverters, choices)
    _, state_sign, inverters, choices = best
    net_of: dict[tuple[str, int], str] = {}
    for key, f in factors.items():
        for sign in (1, -1):
            net_of[(key, sign)] = f.net if sign > 0 else f"-{f.net}"
    return _Plan(state_sign, inverters, choices, net_of)


def term_source(key, sigma, plan: _Plan, b: _Builder, factors, refs_needed) -> str:
    """The net carrying ``sigma`` times the term's product of factors."""
    if not key:
        ref = "+ref" if sigma > 0 else "-ref"
        refs_needed[ref] = True
        return ref
    signs = _signs_for(key, sigma, plan)
    nets = [plan.net_of[(f, s)] for f, s in zip(key, signs)]
    if len(nets) == 1:
        return nets[0]
    product = nets[0]
    for i, net in enumerate(nets[1:], start=1):
        name = ".".join(nets[: i + 1]).replace("-", "m")
        if name in plan.products:
            product = plan.products[name]
            continue
        out = f"x.{name}" if not name[0].isalpha() else name
        b.add("M", "mul", out, [Input(product), Input(net)], (), f"product {' · '.join(nets[: i + 1])}")
        plan.products[name] = out
        product = out
    return product


def _signs_for(key, sigma, plan: _Plan):
    signs = [plan.state_sign.get(f, 1) for f in key]
    if math.prod(signs) != sigma:
        j = next((i for i, f in enumerate(key) if (f, -signs[i]) in plan.inverters), 0)
        signs[j] = -signs[j]
    return signs

