"""The adjoint board: an :class:`~analogsim.analysis.adjoint.AdjointProblem` patched.

The board is built directly rather than through :func:`scale_problem`: the
adjoint runs forward in machine time while the problem's altitude (time)
runs backwards, so its function generators are driven by a **count-down**
time base, and the weighting function ``g = λ·B`` is an algebraic sum that is
squared by a multiplier -- neither of which the scaler's integrator chains
express.  The steps are the scaler's all the same (docs/scaling.md):

1. **Maxima** from the adjoint problem's estimate runs (margin 1.25, rounded
   up to 1, 2, 2.5, 5 × 10ⁿ); coefficient tables take their largest value;
   the count-down the larger of the forward range's ends.
2. **Time scale** β: real time unless a coefficient would pass 10, then
   slower (or as given).
3. **Elements.**  The count-down ``τ̄ = τ/τm`` is an integrator fed from the
   +1 reference through a pot of ``β/τm``, its IC ``t1/τm`` a formula of the
   board param ``t1`` (``--set h1=7``).  It drives one function generator
   per coefficient.  Each adjoint state ``λ̄_j = λ_j/λm_j`` is an integrator
   whose inputs are the terms ``c·f·λ_i`` of ``dλ_j/dT`` (multipliers for the
   products, a pot for ``β·c·Πfm·λm_i/λm_j``); a summer forms
   ``ḡ = g/gm = Σ c·f·λ_i·Πfm·λm_i/gm``; a multiplier squares it and an
   integrator accumulates ``σ̄² = σ²/Sm`` with the coefficient ``β·Q·gm²/Sm``.
   At the end of the run (``(t1 - t0)/β`` machine seconds) that integrator
   holds ``-σ̄²(t1)`` (every integrator inverts; the recorder channel reads it
   with a negative scale).
4. **Signs.**  Every choice of sign for the λ integrators and the g summer is
   tried; the one needing fewest inverters is kept.

:func:`output_adjoint_board` patches the adjoint of an output
(:mod:`analogsim.analysis.output_adjoint`) on the same board, its λ
integrators started from the output's coefficients; :func:`with_playback` and
:func:`with_transform` add circuits to a generated board.
"""

from __future__ import annotations

import itertools
import math
import textwrap
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..analysis.adjoint import AdjointProblem
from ..analysis.maxima import nice_ceiling, nice_floor
from ..analysis.output_adjoint import OutputAdjoint
from ..elements import ELEMENTS
from ..errors import ProblemError
from ..expr import parse_expr
from ..netlist.ir import Board, Channel, Comment, Element, Input, Param, Table, TimeBase
from ..netlist.writer import format_number
from ..problem.names import split_name
from .scaler import FUNCTION_POINTS, MAX_COEFFICIENT, SMALL_POT, ScaledBoard, setting_text

__all__ = ["AdjointBoard", "adjoint_board", "output_adjoint_board", "with_playback", "with_transform"]


class AdjointBoard(ScaledBoard):
    """The generated board, its time scale and maxima (problem units), and warnings."""


@dataclass(frozen=True)
class _Need:
    """A board input that must carry ``sign · λ̄_state · Π f̄``."""

    sign: int
    state: int
    factors: tuple[str, ...]  # call names / the independent variable, sorted


def _plan(needs_of, n: int) -> tuple[tuple[int, ...], int, dict, set]:
    """Signs of the λ integrators and of the g summer with the fewest inverters.

    ``needs_of(signs, g_sign)`` lists the :class:`_Need` s; returns
    ``(signs, g_sign, choice, inverters)`` where ``choice[need]`` is the
    tuple of factor signs (state first) and ``inverters`` the inverted nets
    (``("state", i)`` or ``("factor", f)``).
    """
    combos = itertools.product((1, -1), repeat=n + 1) if n <= 10 else [(1,) * (n + 1)]
    best = None
    for combo in combos:
        signs, g_sign = combo[:n], combo[n]
        inverters: set = set()
        choice = {}
        for need in needs_of(signs, g_sign):
            state_sign = signs[need.state]
            factor_signs = [1] * len(need.factors)
            if state_sign != need.sign:
                inverted = [j for j, f in enumerate(need.factors) if ("factor", f) in inverters]
                if ("state", need.state) in inverters or not inverted:
                    inverters.add(("state", need.state))
                    state_sign = -state_sign
                else:
                    factor_signs[inverted[0]] = -1
            choice[need] = (state_sign, *factor_signs)
        if best is None or len(inverters) < len(best[3]):
            best = (signs, g_sign, choice, inverters)
    return best


class _Extension:
    """New elements for an existing board, with designators after the board's own."""

    def __init__(self, board: Board, tag: str, warnings: list[str] | None = None):
        self.board, self.tag = board, tag
        self.warnings = warnings if warnings is not None else []
        self.next: dict[str, int] = {}
        for el in board.elements:
            letters = "".join(ch for ch in el.designator if ch.isalpha())
            digits = "".join(ch for ch in el.designator if ch.isdigit())
            if digits:
                self.next[letters] = max(self.next.get(letters, 1), int(digits) + 1)
        self.elements: list[Element] = []
        self.pots = 0

    def add(self, letter: str, kind: str, output: str, inputs=(), params=(), comment: str = "") -> str:
        n = self.next.get(letter, 1)
        self.next[letter] = n + 1
        self.elements.append(Element(f"{letter}{n}", kind, output, tuple(inputs), tuple(params), comment))
        return output

    def coefficient(self, source: str, g: float, what: str) -> Input:
        """An input worth ``g`` times ``source``: direct, or through a pot (on a gain-10 input above 1)."""
        for gain in (1.0, 10.0):
            if math.isclose(g, gain, rel_tol=1e-12):
                return Input(source, gain)
        if not 0 < g <= MAX_COEFFICIENT * (1 + 1e-12):
            raise ProblemError(f"{what}: coefficient {g:.4g} is outside what a pot on a gain-1 or gain-10 input makes")
        gain = 1.0 if g <= 1 else 10.0
        self.pots += 1
        k = g / gain
        out = self.add("P", "pot", f"p{self.tag}{self.pots}", [Input(source)], [("k", setting_text(k))],
                       f"{what}: coefficient {g:.6g}" + (" (gain 10)" if gain == 10 else ""))
        if k < SMALL_POT:
            self.warnings.append(f"pot {self.elements[-1].designator} setting {k:.4g} is below {SMALL_POT:g}: "
                                 f"{what} loses precision (rescale)")
        return Input(out, gain)

    def board_with(self, tables=(), channels=()) -> Board:
        return replace(self.board, elements=self.board.elements + tuple(self.elements),
                       tables=self.board.tables + tuple(tables), channels=self.board.channels + tuple(channels),
                       order=())


@dataclass
class _Scales:
    """The adjoint board's maxima (problem units per machine unit) and its time scale."""

    tau: float
    g: float
    sigma2: float
    lam: list[float]
    factors: dict[str, float]  # by factor: its function generator's maximum (the count-down's for the variable)
    beta: float = 1.0

    def term(self, t) -> float:
        """``c · Π fm``: a term's coefficient times the maxima of its factors."""
        return t.coefficient * math.prod(self.factors[f] for f in t.factors)


class _Patch:
    """The nets of the adjoint board, and the products feeding its inputs."""

    def __init__(self, b: _Extension, names, ind: str, choice: dict):
        self.b, self.names, self.ind, self.choice = b, names, ind, choice
        self.products: dict[tuple, str] = {}

    def lam_net(self, i: int, sign: int) -> str:
        return self.names.lam[i] if sign > 0 else f"-{self.names.lam[i]}"

    def factor_net(self, f: str, sign: int = 1) -> str:
        net = "tau" if f == self.ind else f"{split_name(f)[1]}bar"
        return net if sign > 0 else f"-{net}"

    def source(self, need: _Need) -> str:
        """The net carrying ``need``: λ̄ times its factors, through multipliers (each product patched once)."""
        state_sign, *factor_signs = self.choice[need]
        nets = [self.lam_net(need.state, state_sign), *(self.factor_net(f, s) for f, s in zip(need.factors, factor_signs))]
        product = nets[0]
        for k in range(1, len(nets)):
            key = tuple(nets[: k + 1])
            if key not in self.products:
                out = ".".join(key)
                self.b.add("M", "mul", out, [Input(product), Input(nets[k])], (), f"product {' · '.join(key)}")
                self.products[key] = out
            product = self.products[key]
        return product

    def describe(self, t, lhs: str) -> str:
        words = [_shown(f, self.ind) for f in t.factors] + [self.names.lam[t.state]]
        return f"{t.coefficient:.6g} {' '.join(words)} in {lhs}"


def adjoint_board(adjoint: AdjointProblem, *, time_scale: float | None = None, problem_ref: str = "") -> AdjointBoard:
    """Patch the adjoint problem ``adjoint`` (:class:`AdjointProblem`) as a board (see the module doc).

    Raises
    ------
    ProblemError
        for a time scale that makes a coefficient above 10, or a term of g
        whose coefficient is above 10.
    """
    system, names = adjoint.system, adjoint.names
    n = len(system.keys)
    warnings: list[str] = []
    tables, fmax = _coefficient_tables(adjoint)
    mx = adjoint.maxima
    scales = _Scales(mx[names.tau], mx["g"], mx[names.sigma2], [mx[name] for name in names.lam], fmax)
    scales.beta = _adjoint_time_scale(system, scales, adjoint.intensity, time_scale)
    signs, g_sign, choice, inverters = _plan(partial(_needs, system), n)
    patch = _Patch(_Extension(Board(), "", warnings), names, system.problem.independent.name, choice)
    g_net = _patch_adjoint(patch, adjoint, scales, list(tables), signs, g_sign, inverters)
    board_tables = tuple(
        Table(f"{split_name(f)[1]}_bar", tuple(float(x) / scales.tau for x in xs), tuple(float(y) / fmax[f] for y in ys), (),
              f"{split_name(f)[1]}(x · {_g(scales.tau)}) / {_g(fmax[f])}")
        for f, (xs, ys) in tables.items()
    )
    channels = _adjoint_channels(adjoint, scales, signs, inverters, g_sign, g_net)
    board = _adjoint_board_text(adjoint, scales, list(tables), board_tables,
                                tuple(patch.b.elements), channels, problem_ref)
    maxima = {names.tau: scales.tau, "g": scales.g, names.sigma2: scales.sigma2, **dict(zip(names.lam, scales.lam)),
              **{split_name(f)[1]: fmax[f] for f in tables}}
    return AdjointBoard(board, scales.beta, maxima, warnings)


def _coefficient_tables(adjoint) -> tuple[dict, dict[str, float]]:
    """The tables of the coefficients the terms use (in the order of their names), and every factor's maximum."""
    system = adjoint.system
    p = system.problem
    ind = p.independent
    direct = sorted({f for t in (*_all_adjoint(system, len(system.keys)), *system.weighting_terms()) for f in t.factors})
    fmax, tables = {}, {}
    for f in direct:
        if f == ind.name:
            fmax[f] = adjoint.maxima[adjoint.names.tau]
            continue
        base = split_name(f)[1]
        if base in p.tables:
            xs, ys = (np.asarray(a, dtype=float) for a in p.tables[base])
        else:
            xs = np.linspace(adjoint.t0, adjoint.t_top, FUNCTION_POINTS)
            ys = np.asarray(p.coefficient(base, xs), dtype=float) * np.ones_like(xs)
        peak = float(np.max(np.abs(ys)))
        fmax[f] = nice_ceiling(peak) if peak > 0 else 1.0
        tables[f] = (xs, ys)
    return tables, fmax


def _adjoint_time_scale(system, scales: _Scales, q: float, time_scale: float | None) -> float:
    """β: as given (checked), or real time unless an integrator's coefficient would pass 10; and refuse
    a term of g whose summer coefficient is above 10."""
    n = len(system.keys)
    lam_m = scales.lam
    out = [1.0 / scales.tau, q * scales.g**2 / scales.sigma2]
    for j in range(n):
        out += [abs(scales.term(t) * lam_m[t.state] / lam_m[j]) for t in system.adjoint_terms(j)]
    g1 = max(out)
    if time_scale is None:
        beta = 1.0 if g1 <= MAX_COEFFICIENT else nice_floor(MAX_COEFFICIENT / g1)
    else:
        beta = float(time_scale)
        if not (math.isfinite(beta) and beta > 0):
            raise ProblemError(f"--time-scale {time_scale!r}: expected a positive number of problem units per machine second")
        if beta * g1 > MAX_COEFFICIENT * (1 + 1e-12):
            raise ProblemError(
                f"time scale {beta:g} makes a coefficient of {beta * g1:.4g}, above the {MAX_COEFFICIENT:g} a pot on a "
                f"gain-10 input can make; use at most {MAX_COEFFICIENT / g1:.4g}"
            )
    for t in system.weighting_terms():
        cg = abs(scales.term(t) * lam_m[t.state] / scales.g)
        if cg > MAX_COEFFICIENT * (1 + 1e-12):
            raise ProblemError(
                f"a term of g has the coefficient {cg:.4g} on the board, above {MAX_COEFFICIENT:g}: the terms of g "
                "cancel; state the maxima by hand or rescale the problem"
            )
    return beta


def _needs(system, signs, g_sign) -> list[_Need]:
    """The inputs the λ integrators and the g summer need, for these signs of theirs."""
    out = []
    for j in range(len(system.keys)):
        for t in system.adjoint_terms(j):
            out.append(_Need(-signs[j] * _sgn(t.coefficient), t.state, tuple(sorted(t.factors))))
    for t in system.weighting_terms():
        out.append(_Need(-g_sign * _sgn(t.coefficient), t.state, tuple(sorted(t.factors))))
    return out


def _patch_adjoint(patch: _Patch, adjoint, scales: _Scales, generated: list[str], signs, g_sign: int, inverters) -> str:
    """The elements: count-down, function generators, λ integrators, inverters, g, g² and σ²; returns g's net."""
    system, names, b = adjoint.system, adjoint.names, patch.b
    beta, tau_m, g_m, s_m, lam_m, q = scales.beta, scales.tau, scales.g, scales.sigma2, scales.lam, adjoint.intensity
    b.add("R", "ref", "+ref", (), [("value", "+1")], "+100 V")
    b.add("A", "int", "tau", [b.coefficient("+ref", beta / tau_m, f"count-down {names.tau}/{_g(tau_m)}")],
          [("ic", f"{names.t1}/{setting_text(tau_m)}")], f"count-down time base: {names.tau}/{_g(tau_m)} = ({names.t1} - {names.T})/{_g(tau_m)}")
    for f in generated:
        base = split_name(f)[1]
        b.add("F", "fgen", patch.factor_net(f), [Input("tau")], [("table", f"{base}_bar")], f"{base}({names.tau}) / {_g(scales.factors[f])}")
    for j in range(len(system.keys)):
        inputs = []
        for t in system.adjoint_terms(j):
            need = _Need(-signs[j] * _sgn(t.coefficient), t.state, tuple(sorted(t.factors)))
            g = abs(beta * scales.term(t) * lam_m[t.state] / lam_m[j])
            inputs.append(b.coefficient(patch.source(need), g, patch.describe(t, f"{names.lam[j]}'")))
        ic = signs[j] * (1.0 if j == system.output_state else 0.0) / lam_m[j]
        sign_text = "-" if signs[j] < 0 else ""
        b.add("A", "int", patch.lam_net(j, signs[j]), inputs, [("ic", setting_text(ic))],
              f"{sign_text}{names.lam[j]}/{_g(lam_m[j])}: d{names.lam[j]}/d{names.T} = (A^T lam)_{system.names[j]}")
    g_inputs = []
    for t in system.weighting_terms():
        need = _Need(-g_sign * _sgn(t.coefficient), t.state, tuple(sorted(t.factors)))
        g_inputs.append(b.coefficient(patch.source(need), abs(scales.term(t) * lam_m[t.state] / g_m), patch.describe(t, "g")))
    for group, what in sorted(inverters):
        if group == "state":
            b.add("A", "inv", patch.lam_net(what, -signs[what]), [Input(patch.lam_net(what, signs[what]))], (), "sign change")
        else:
            b.add("A", "inv", patch.factor_net(what, -1), [Input(patch.factor_net(what))], (), "sign change")
    g_net = "g" if g_sign > 0 else "-g"
    b.add("A", "sum", g_net, g_inputs, (), f"{'-' if g_sign < 0 else ''}g/{_g(g_m)}: the weighting function g({names.t1}, {names.tau}) = lam . B")
    b.add("M", "mul", "g2", [Input(g_net), Input(g_net)], (), f"g^2/{_g(g_m)}^2: the squaring multiplier")
    s_in = b.coefficient("g2", beta * q * g_m**2 / s_m, f"{names.q} g^2 in {names.sigma2}'")
    b.add("A", "int", f"-{names.sigma2}", [s_in], [("ic", "0")],
          f"-{names.sigma2}/{_g(s_m)} = -∫ {names.q} g^2 d{names.T}: holds the variance at the end of the run")
    return g_net


def _adjoint_channels(adjoint, scales: _Scales, signs, inverters, g_sign: int, g_net: str) -> list[Channel]:
    names, n = adjoint.names, len(adjoint.system.keys)
    unit = adjoint.system.problem.independent.unit
    channels = [Channel("tau", "tau", scales.tau, unit.replace(" ", ""), names.tau)]
    for j in range(n):
        sign = 1 if ("state", j) in inverters or signs[j] > 0 else -1
        lam_net = names.lam[j] if sign > 0 else f"-{names.lam[j]}"
        channels.append(Channel(names.lam[j], lam_net, sign * scales.lam[j]))
    channels += [
        Channel("g", g_net, g_sign * scales.g, "", names.g),  # the adjoint problem's output
        Channel("g2", "g2", adjoint.intensity * scales.g**2, "", f"{names.sigma2}'"),
        Channel(names.sigma2, f"-{names.sigma2}", -scales.sigma2, "", names.sigma2),
    ]
    return channels


def _file_order(comments: int, params: int, tables: int, elements: int, channels: int) -> tuple:
    """How a generated adjoint board is laid out: header, settings, params, tables, elements, channels."""
    order = [("comment", i) for i in range(comments)]
    order += [(k, 0) for k in ("title", "profile", "operate", "time", "problem")]
    order += [("blank", 0)] + [("param", i) for i in range(params)]
    order += [("blank", 0)] + [("table", i) for i in range(tables)]
    order += [("blank", 0)] + [("element", i) for i in range(elements)]
    order += [("blank", 0)] + [("channel", i) for i in range(channels)]
    return tuple(order)


def _adjoint_board_text(adjoint, scales: _Scales, generated: list[str], board_tables, elements, channels,
                        problem_ref: str) -> Board:
    """The board: its params, header comment and layout around the patched elements."""
    system, names = adjoint.system, adjoint.names
    p = system.problem
    ind = p.independent
    beta, q, n = scales.beta, adjoint.intensity, len(system.keys)
    params = (
        Param(names.t1, parse_expr(setting_text(adjoint.t_top)), f"the output instant, {ind.unit or 'units'} (--set {names.t1}=...)"),
        Param(names.t0, parse_expr(setting_text(adjoint.t0)), "the noise is switched on here, the state at rest"),
    )
    operate = f"{names.t1}-{names.t0}" if beta == 1 else f"({names.t1}-{names.t0})/{setting_text(beta)}"  # one word
    out_name = system.output
    header = textwrap.wrap(
        f"The adjoint of {p.title or p.path}, written by analogsim adjoint (edit the forward problem, not this "
        f"board).  One run gives the weighting function and the variance at one output instant: the count-down "
        f"time base starts at {names.t1} and runs down to {names.t0} while machine time t runs forward "
        f"({names.tau} = {names.t1} - {_g(beta)}·t); at the end of the run the integrator of {names.sigma2} holds the "
        f"variance of {out_name}({names.t1}) for white noise {system.input} of intensity {_g(q)} switched on at "
        f"{names.t0} with the state at rest.  Maxima (problem units per machine unit): {names.tau} {_g(scales.tau)}, "
        + ", ".join(f"{names.lam[j]} {_g(scales.lam[j])}" for j in range(n))
        + f", g {_g(scales.g)}, {names.sigma2} {_g(scales.sigma2)}"
        + "".join(f", {split_name(f)[1]} {_g(scales.factors[f])}" for f in generated) + ".",
        width=94,
    )
    header = [f" {line}" for line in header]
    return Board(
        path=None,
        title=f"Adjoint of {p.title or out_name}: weighting function and variance of {out_name} at {names.t1}",
        profile="ideal",
        operate=parse_expr(operate),
        time=TimeBase(ind.unit or "s", beta, 0.0),
        problem=problem_ref,
        params=params,
        tables=board_tables,
        elements=elements,
        channels=tuple(channels),
        comments=tuple(Comment(text) for text in header),
        order=_file_order(len(header), len(params), len(board_tables), len(elements), len(channels)),
    )


def _all_adjoint(system, n: int):
    return [t for j in range(n) for t in system.adjoint_terms(j)]


def _sgn(x: float) -> int:
    return 1 if x > 0 else -1


def _g(x: float) -> str:
    return f"{x:g}"


def _shown(factor: str, ind: str) -> str:
    kind, base, _ = split_name(factor)
    return f"{base}(tau)" if kind == "call" else ("tau" if factor == ind else factor)


# ---------------------------------------------------------------------------
# The adjoint of an output: lambda(0) = C(t1)
# ---------------------------------------------------------------------------


def output_adjoint_board(adjoint: OutputAdjoint, *, time_scale: float | None = None, problem_ref: str = ""):
    """The board of an :class:`OutputAdjoint`: the state adjoint's board
    (:func:`adjoint_board`) with λ(0) = C(t1)
    as IC formulas of the start params (which become board params, formulas
    of ``t1``), and its title and header naming the output."""
    made = adjoint_board(adjoint, time_scale=time_scale, problem_ref=problem_ref)
    board = made.board
    names = adjoint.names
    lam_m = {j: adjoint.maxima[names.lam[j]] for j in range(len(names.lam))}
    elements = []
    for el in board.elements:
        base = el.output.lstrip("-")
        if ELEMENTS[el.kind].integrates and base in names.lam:
            j = names.lam.index(base)
            sign = "-" if el.output.startswith("-") else ""
            ic = f"{sign}{adjoint.start_params[j]}/{format_number(lam_m[j])}" if j in adjoint.start_params else "0"
            el = replace(el, params=tuple((k, ic if k == "ic" else v) for k, v in el.params))
        elements.append(el)
    start_params = []
    for line in adjoint.setup:
        name, expr = line[len("param "):].split(" = ", 1)
        start_params.append(Param(name, parse_expr(expr), ""))
    params = board.params + tuple(start_params)
    out = adjoint.output
    p = adjoint.system.problem
    formula = p.outputs[out].formula.text
    header = textwrap.wrap(
        f"The adjoint of {p.title or p.path} for the output {out} = {formula}, written by "
        f"analogsim.analysis.output_adjoint (edit the forward problem, not this board).  One run gives the weighting "
        f"function and the variance of {out} at one output instant {names.t1}: the count-down time base starts at "
        f"{names.t1} and runs down to {names.t0} while machine time runs forward; the adjoint integrators start from "
        f"the output's coefficients at {names.t1}, lam(0) = C({names.t1}) (board params of {names.t1}: "
        + ", ".join(f"{names.lam[j]}(0) = {adjoint.start_params[j]}" for j in sorted(adjoint.start_params))
        + f"); at the end of the run the integrator of {names.sigma2} holds the variance of {out}({names.t1}) for "
        f"white noise {adjoint.system.input} of intensity {adjoint.intensity:g} switched on at {names.t0} with the "
        "state at rest.  Maxima (problem units per machine unit): "
        + ", ".join(f"{k} {v:g}" for k, v in made.maxima.items()) + ".",
        width=94,
    )
    comments = tuple(Comment(f" {line}") for line in header)
    order = _file_order(len(comments), len(params), len(board.tables), len(elements), len(board.channels))
    title = f"Adjoint of {p.title or out}: weighting function and variance of {out} at {names.t1}"
    board = replace(board, title=title, elements=tuple(elements), params=params, comments=comments, order=order)
    return AdjointBoard(board, made.time_scale, made.maxima, made.warnings)


# ---------------------------------------------------------------------------
# Circuits added to a generated adjoint board
# ---------------------------------------------------------------------------


def _channel(board: Board, name: str) -> Channel:
    for ch in board.channels:
        if ch.name == name:
            return ch
    raise ProblemError(f"the board has no channel {name!r}: not an adjoint board written by analogsim adjoint")


def with_playback(board: Board, tau, g, name: str = "R") -> Board:
    """The adjoint board plus the covariance circuit of the report's two-run method.

    A first run at ``t1`` recorded the weighting function ``g(t1, τ)``
    (``tau``, ``g`` in problem units); here it is set up on a function
    generator driven by the same count-down time base (a playback), and a
    multiplier and an integrator form ``R = Q ∫ g(t1, τ) g(t1', τ) dτ`` during
    a second run at ``t1' <= t1``.  Channel ``name`` records ``R`` (full scale
    that of the variance, since ``|R| <= max σ²``).
    """
    tau = np.asarray(tau, dtype=float)
    g = np.asarray(g, dtype=float)
    order = np.argsort(tau)
    tau, g = tau[order], g[order]
    keep = np.concatenate([[True], np.diff(tau) > 0])
    tau, g = tau[keep], g[keep]
    ch_tau, ch_g, ch_g2, ch_s = (_channel(board, c) for c in ("tau", "g", "g2", "sigma2"))
    tau_m, g_m, s_m = abs(ch_tau.scale), abs(ch_g.scale), abs(ch_s.scale)
    if np.max(np.abs(g)) > g_m * (1 + 1e-9):
        raise ProblemError(f"the recorded weighting function reaches {np.max(np.abs(g)):.4g}, beyond its full scale {g_m:g}")
    beta = board.time.per_second
    ext = _Extension(board, name)
    table = Table(f"{name}_play", tuple(float(x) for x in tau / tau_m), tuple(float(y) for y in g / g_m), (),
                  f"playback of the recorded g / {_g(g_m)}")
    played = ext.add("F", "fgen", f"{name}.gA", [Input(ch_tau.net)], [("table", table.name)],
                     "playback: g of the first run, by altitude")
    product = ext.add("M", "mul", f"{name}.gAgB", [Input(played), Input(ch_g.net)], (), "g(first run) · g(this run)")
    k = beta * ch_g2.scale / s_m  # β Q gm² / Rm with Rm = Sm
    sign = 1 if ch_g.scale > 0 else -1  # the net carries sign · g / gm
    out = ext.add("A", "int", f"{name}.int", [ext.coefficient(product, k, f"Q gA gB in {name}'")], [("ic", "0")],
                  f"{name}: the covariance, -∫ Q gA gB dT")
    return ext.board_with([table], [Channel(name, out, -sign * s_m, "", name)])


def with_transform(board: Board, omega: float, full_scale: float) -> Board:
    """The adjoint board plus a Fourier transform of its weighting function, (5):

        H(jω, t1) = ∫ g(t1, τ) e^{-jω(t1 - τ)} dτ,

    with ``t1 - τ = T`` running with machine time: a quadrature oscillator
    (two integrators and an inverter, amplitude 0.5 machine units so that
    no peak touches full scale) gives ``cos ωT`` and ``sin ωT``; two
    multipliers and two integrators accumulate ``Hr = ∫ g cos ωT dT`` and
    ``Hi = -∫ g sin ωT dT``.  Channels ``Hr``, ``Hi`` (full scale
    ``full_scale``).
    """
    ch_g = _channel(board, "g")
    g_m = abs(ch_g.scale)
    sign = 1 if ch_g.scale > 0 else -1
    beta = board.time.per_second
    wm = float(omega) * beta
    if not (math.isfinite(wm) and wm > 0):
        raise ProblemError(f"omega {omega!r}: expected a positive frequency")
    ext = _Extension(board, "H")
    c_in = ext.coefficient("osc.s", wm, f"omega beta = {wm:g} rad/s in cos'")
    ext.add("A", "int", "osc.c", [c_in], [("ic", "0.5")], "0.5 cos(omega T): d/dt = -omega beta · 0.5 sin")
    s_in = ext.coefficient("osc.c", wm, f"omega beta = {wm:g} rad/s in sin'")
    ext.add("A", "int", "-osc.s", [s_in], [("ic", "0")], "-0.5 sin(omega T)")
    ext.add("A", "inv", "osc.s", [Input("-osc.s")], (), "0.5 sin(omega T)")
    pr = ext.add("M", "mul", "H.gc", [Input(ch_g.net), Input("osc.c")], (), "g · 0.5 cos")
    pi = ext.add("M", "mul", "H.gs", [Input(ch_g.net), Input("osc.s")], (), "g · 0.5 sin")
    k = 2.0 * beta * g_m / float(full_scale)
    hr = ext.add("A", "int", "H.r", [ext.coefficient(pr, k, "g cos in Hr'")], [("ic", "0")], "Hr = ∫ g cos(omega T) dT")
    hi = ext.add("A", "int", "H.i", [ext.coefficient(pi, k, "g sin in Hi'")], [("ic", "0")], "Hi = -∫ g sin(omega T) dT")
    return ext.board_with((), [Channel("Hr", hr, -sign * full_scale, "", "Hr"), Channel("Hi", hi, sign * full_scale, "", "Hi")])
