"""The real machine: a board rewritten with its imperfections built in.

:func:`realize` turns a board and a profile's :class:`~analogsim.machine.effects.NonIdeal`
into an equivalent *ideal* board whose extra elements and changed settings
are the imperfections (the equations are in ``docs/machine-profiles.md``).
Each kind's model is the ``realize`` hook of its rule, in its module of
:mod:`analogsim.elements`, given a :class:`RealizeContext`; a kind without one
is ideal only and passes through unchanged.  Here are what is shared: the loads
on the pots' wipers, the drift reference, the function tables, the bookkeeping.

- pot loading and the dial: each pot's setting becomes what the loaded pot
  delivers, ``k_d/(1 + k_d(1 - k_d)·Rp/Rl)``, with ``k_d`` the dial (rounded
  to the dial's resolution, and re-solved so the loaded output reads ``k``
  when pots are set under load);
- finite gain ``A``: a summer's gains are divided by ``1 + (1 + Σg)/A`` (an
  inverter becomes such a summer); an integrator's by ``1 + 1/A``, and it
  gains a leak, a feedback input from its own output of gain ``Σg/(A + 1)``;
- capacitor leakage: another self-feedback, of gain ``1/τ_leak``;
- dielectric absorption: the classic branch ``R_a C_a`` across the
  integrating capacitor, one extra state per integrator;
- drift: an input from a synthetic ``-1`` reference of gain equal to the rate;
- amplifier bandwidth: a first-order lag after each summer and inverter,
  ``τ = (1 + Σg)/(2π f_u)``; servo-multiplier lag: a lag on the multiplier's
  ``x`` input (the servo), ``τ = 1/(2π f_s)``, with the static gain error on
  the same path (a lag is an integrator with unity feedback: one extra state);
  the same servo turns a resolver's shaft (its angle input);
- function-generator segments: a longer table is re-fitted to the profile's
  segment count;
- clipping: the profile's clip level, kept in the compiled code.

The realized board compiles with the ordinary compiler (on a profile that
keeps only the clip level), so the inner loop stays straight-line code.  The
same rewriting, with the integrators' inputs disconnected, gives the HOLD
mode (integrators still drift and leak), and with the integrators held at
their ICs, the IC mode (lags and absorption branches settle).  Synthetic
elements are named after what they model (``A2L``: the lag of amplifier A2;
``M1S``: the servo of multiplier M1; ``A3D``: the absorption branch of
integrator A3; numbered from 900 where that name is taken), and overloads
are reported under the real element's designator.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from typing import Callable

import networkx as nx
import numpy as np
from scipy.integrate import BDF, LSODA, OdeSolver

from ..check import (
    SettingResolver,
    algebraic_graph,
    check_board,
    errors_of,
    resolve_params,
)
from . import CompiledBoard, MachineModes, compile_board
from ..elements import ELEMENTS
from ..elements.pots import dial_under_load, loaded_pot
from ..elements.sources import REFERENCE
from ..errors import BoardError, DiagnosticsError, Location, did_you_mean
from ..netlist.grammar import DESIGNATOR_RE
from ..netlist.ir import Board, Channel, Element, Input
from ..machine.effects import NonIdeal
from ..machine.profiles import Profile

__all__ = [
    "STIFF_TAU",
    "Namer",
    "PotSetting",
    "RealizeContext",
    "Realization",
    "RealizedBoard",
    "StiffLags",
    "compile_real",
    "dial_under_load",
    "loaded_pot",
    "realize",
    "refit_table",
    "split_breakpoints",
    "stiff_method",
]

#: A lag faster than this (seconds) makes the set-up stiff: an implicit solver is used.
STIFF_TAU = 1e-3

#: The step budget of a run with stiff lags (analogsim.runtime.guard's default is 100,000).
STIFF_MAX_STEPS = 1_000_000

#: Passes at most that settle the states at rest and the lags in their loops (RealizedBoard.settled).
_REST_PASSES = 200

#: Modes the realization can be made for.
MODES = ("op", "hold", "ic")


# -- function tables ----------------------------------------------------------------------------


def refit_table(xs, ys, segments: int) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """A table of more than ``segments`` straight segments re-fitted to that many,
    with breakpoints chosen among its points (ends kept) to make the largest
    deviation at its points smallest; returns the new table and that deviation.

    Up to 160 points the choice is exact (dynamic programming over all the
    points); beyond, the same search runs over 160 candidates: evenly spaced
    points, and the points where splitting the worst segment again and again
    would put them -- so the fit is never worse than either.
    """
    return _refit(tuple(float(v) for v in xs), tuple(float(v) for v in ys), int(segments))


@lru_cache(maxsize=64)  # a board is realized once per mode: fit each table once
def _refit(xs: tuple, ys: tuple, segments: int):
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    n = len(x)
    if n - 1 <= segments:
        return tuple(x), tuple(y), 0.0
    if n <= _EXACT_POINTS:
        chosen = _minimax_breakpoints(x, y, segments, np.arange(n))
    else:
        even = np.round(np.linspace(0, n - 1, segments + 1)).astype(int)
        spread = np.round(np.linspace(0, n - 1, _EXACT_POINTS - 2 * segments)).astype(int)
        candidates = np.unique(np.concatenate([even, spread, split_breakpoints(x, y, segments)]))
        chosen = _minimax_breakpoints(x, y, segments, candidates)
    nx_, ny_ = x[chosen], y[chosen]
    dev = float(np.max(np.abs(np.interp(x, nx_, ny_) - y)))
    return tuple(float(v) for v in nx_), tuple(float(v) for v in ny_), dev


#: Tables up to this many points are re-fitted by an exhaustive search.
_EXACT_POINTS = 160


def _chord_error(x, y, i, j) -> float:
    if j <= i + 1:
        return 0.0
    xs, ys = x[i + 1 : j], y[i + 1 : j]
    chord = y[i] + (y[j] - y[i]) * (xs - x[i]) / (x[j] - x[i])
    return float(np.max(np.abs(ys - chord)))


def _minimax_breakpoints(x, y, segments: int, candidates) -> list[int]:
    """Breakpoints among ``candidates`` (indices, first and last included) for at most
    ``segments`` chords, minimizing the largest deviation at every point of the table."""
    c = [int(i) for i in candidates]
    m = len(c)
    cost = np.zeros((m, m))
    for a in range(m):
        for b in range(a + 1, m):
            cost[a, b] = _chord_error(x, y, c[a], c[b])
    best = np.full((segments + 1, m), np.inf)
    back = np.zeros((segments + 1, m), dtype=int)
    best[0, 0] = 0.0
    for s in range(1, segments + 1):
        for b in range(1, m):
            cand = np.maximum(best[s - 1, :b], cost[:b, b])
            a = int(np.argmin(cand))
            best[s, b], back[s, b] = cand[a], a
    s = int(np.argmin(best[:, m - 1]))
    path, b = [m - 1], m - 1
    while s > 0:
        b = int(back[s, b])
        path.append(b)
        s -= 1
    return sorted({c[k] for k in path})


def split_breakpoints(x, y, segments: int) -> list[int]:
    chosen = [0, len(x) - 1]
    while len(chosen) - 1 < segments:
        worst, at = -1.0, None
        for a, b in zip(chosen, chosen[1:]):
            if b - a < 2:
                continue
            xs, ys = x[a + 1 : b], y[a + 1 : b]
            chord = y[a] + (y[b] - y[a]) * (xs - x[a]) / (x[b] - x[a])
            err = np.abs(ys - chord)
            k = int(np.argmax(err))
            if err[k] > worst:
                worst, at = float(err[k]), a + 1 + k
        if at is None:
            break
        chosen = sorted(chosen + [at])
    return chosen


# -- the realization --------------------------------------------------------------------------


@dataclass(frozen=True)
class PotSetting:
    """One pot on the real machine: the setting asked for, the dial, the load, what it delivers."""

    designator: str
    k: float  # the coefficient the board asks for
    dial: float  # where the dial is set
    load_ratio: float  # Rp/Rl of everything its output feeds (0: unloaded)
    delivers: float  # output per unit input, as loaded

    @property
    def error(self) -> float:
        return self.delivers - self.k


@dataclass
class Realization:
    """An ideal board with the imperfections built in, and how it maps back."""

    board: Board
    original: Board
    nonideal: NonIdeal
    mode: str
    origin: dict[str, tuple[str, str]]  # synthetic designator -> (real designator, what it models)
    settle: list[tuple[str, float]]  # synthetic states and their time constants (they settle in IC)
    pots: list[PotSetting]
    notes: list[str]
    fastest_lag: float | None = None  # seconds
    rests: list[tuple[str, Callable]] = field(default_factory=list)  # states that start OP at rest (RealizeContext.at_rest)


class Namer:
    """Names for synthetic elements and nets that collide with nothing on the board."""

    def __init__(self, board: Board):
        self.designators = {el.designator.upper() for el in board.elements}
        self.nets = set(board.nets())
        self.number = 900

    def designator(self, base: str, letter: str, prefix: str) -> str:
        """``base`` + ``letter`` (``A2`` + ``L``), or ``prefix`` numbered from 900 where that is taken."""
        want = f"{base}{letter}"
        if base[-1].isdigit() and DESIGNATOR_RE.match(want) and want.upper() not in self.designators:
            self.designators.add(want.upper())
            return want
        while f"{prefix}{self.number}".upper() in self.designators:
            self.number += 1
        name = f"{prefix}{self.number}"
        self.designators.add(name.upper())
        return name

    def net(self, base: str, tag: str) -> str:
        """``base.tag``, primed until it is free."""
        name = f"{base}.{tag}"
        while name in self.nets:
            name += "'"
        self.nets.add(name)
        return name


@dataclass
class RealizeContext:
    """What an element's ``realize`` hook (:attr:`analogsim.elements.base.ElementRule.realize`)
    is given: the imperfections, the mode, the board's settings and constant nets, names
    for new elements and nets, and the bookkeeping of the elements it adds."""

    nonideal: NonIdeal
    profile: Profile
    mode: str  # "op", "hold" (integrator inputs disconnected) or "ic" (integrators held)
    resolver: SettingResolver
    namer: Namer
    const: set[str]  # nets that do not change in OP: a lag on one would be idle
    loads: dict[str, float]  # designator of an element with a dial -> Rp/Rl on its output
    drift_net: str | None = None  # the -1 bus every integrator drifts from (None: no drift)
    origin: dict[str, tuple[str, str]] = field(default_factory=dict)
    settle: list[tuple[str, float]] = field(default_factory=list)
    lags: list[float] = field(default_factory=list)
    pots: list[PotSetting] = field(default_factory=list)
    rests: list[tuple[str, Callable | None]] = field(default_factory=list)

    @classmethod
    def of(cls, board: Board, profile: Profile, params=None, freeze=None, mode: str = "op") -> RealizeContext:
        """The context for realizing ``board`` on ``profile`` in ``mode`` (no drift reference yet)."""
        if mode not in MODES:
            raise ValueError(f"mode {mode!r}: expected one of {MODES}")
        ni = profile.nonideal or NonIdeal()
        resolver = SettingResolver(board, resolve_params(board, params), set(board.drivers()))
        loads = _loads(board, ni.pot_loading) if ni.pot_loading else {}
        return cls(ni, profile, mode, resolver, Namer(board), _constant_nets(board, freeze), loads)

    def load(self, el: Element) -> float:
        """Rp/Rl of everything the output of ``el`` (a dial's wiper) feeds; 0: unloaded."""
        return self.loads.get(el.designator, 0.0)

    def synthetic(self, designator: str, real: str, what: str, tau: float | None = None) -> None:
        """A new element ``designator`` models ``what`` of the element ``real``; with
        ``tau`` it is a state that settles with that time constant in IC."""
        self.origin[designator] = (real, what)
        if tau is not None:
            self.settle.append((designator, tau))

    def at_rest(self, designator: str, solve: Callable | None) -> None:
        """The state of the new element ``designator`` starts OP at rest, where its rate is
        zero (as a high-gain amplifier's output settles in IC): ``solve(f, ())`` is the root
        of ``f`` (minus its rate, a function of the state) it comes to from zero; None: it
        is one of a linear network's states, which come to rest together."""
        self.rests.append((designator, solve))

    def lagging(self, tau: float) -> None:
        """A lag of ``tau`` seconds: the fastest one decides whether the set-up is stiff."""
        self.lags.append(tau)

    def dial_setting(self, designator: str, k: float, dial: float, load_ratio: float, delivers: float) -> None:
        """Where a dial is set and what it delivers (read by POT-SET)."""
        self.pots.append(PotSetting(designator, k, dial, load_ratio, delivers))

    @staticmethod
    def element(designator: str, kind: str, output: str, inputs=(), params=(), location: Location | None = None) -> Element:
        """A new element."""
        extra = {} if location is None else {"location": location}
        return Element(designator, kind, output, tuple(inputs), tuple(params), **extra)

    @staticmethod
    def input(net: str, gain: float = 1.0, location: Location | None = None) -> Input:
        """A new input of gain ``gain`` from ``net``."""
        return Input(net, gain) if location is None else Input(net, gain, location)


def _constant_nets(board: Board, freeze) -> set[str]:
    """Nets that do not change in OP: frozen nets, what a linear element makes of no
    input at all (a reference), and what non-integrating elements make of constants only."""
    drivers = board.drivers()
    const: set[str] = set(freeze or ())
    for net in nx.topological_sort(algebraic_graph(board)):
        el = drivers.get(net)
        if el is None or net in const:
            continue
        rule = ELEMENTS[el.kind]
        if not rule.integrates and (el.inputs or rule.linear is not None) and all(i.net in const for i in el.inputs):
            const.add(net)
    return const


def _loads(board: Board, ratio: float) -> dict[str, float]:
    """Rp/Rl seen by the wiper of each element with a dial (a pot): every amplifier
    input it feeds counts its gain (a gain-g input resistor is 1/g of the gain-1 one),
    an input without gains (multiplier, function generator) or an IC counts as a gain-1
    input, another dial as a load equal to its own resistance; recorder channels do not load."""
    wipers = {el.output: el.designator for el in board.elements if ELEMENTS[el.kind].dial_param}
    load = {d: 0.0 for d in wipers.values()}
    for el in board.elements:
        rule = ELEMENTS[el.kind]
        for inp in el.inputs:
            if inp.net not in wipers:
                continue
            if rule.dial_param:
                load[wipers[inp.net]] += 1.0
            elif rule.gains:
                load[wipers[inp.net]] += ratio * inp.gain
            else:
                load[wipers[inp.net]] += ratio
        if rule.integrates and el.param("ic") in wipers:
            load[wipers[el.param("ic")]] += ratio
    return load


def _fitted_tables(board: Board, profile: Profile, ni: NonIdeal):
    """The board's tables, those longer than the profile's function generators re-fitted; and notes."""
    tables, notes = list(board.tables), []
    if ni.fgen_segments and profile.fgen_max_segments:
        for i, tb in enumerate(tables):
            if len(tb.x) - 1 > profile.fgen_max_segments:
                x, y, dev = refit_table(tb.x, tb.y, profile.fgen_max_segments)
                tables[i] = replace(tb, x=x, y=y, source=())
                notes.append(
                    f"table {tb.name!r}: {len(tb.x) - 1} segments re-fitted to the {len(x) - 1} of a "
                    f"{profile.name} function generator (largest deviation {dev:.3g} machine units)"
                )
    return tables, notes


def realize(board: Board, profile: Profile, params=None, freeze=None, mode: str = "op") -> Realization:
    """``board`` as the real machine of ``profile`` computes it, in mode ``op``,
    ``hold`` (integrator inputs disconnected) or ``ic`` (integrators held): each
    element as its kind's ``realize`` hook makes it (unchanged without one)."""
    ctx = RealizeContext.of(board, profile, params, freeze, mode)
    ni = ctx.nonideal
    tables, notes = _fitted_tables(board, profile, ni)
    out: list[Element] = []

    # the drift reference: a -1 bus feeding every integrator through its drift rate
    if ni.drift and any(ELEMENTS[el.kind].integrates for el in board.elements):
        ref = ctx.namer.designator(REFERENCE.prefix, "", REFERENCE.prefix)
        ctx.drift_net = ctx.namer.net("drift", "ref")
        ctx.synthetic(ref, "", "drift")
        out.append(Element(ref, REFERENCE.kind, ctx.drift_net, params=(("value", "-1"),), location=board.header_location("profile")))

    for el in board.elements:
        hook = ELEMENTS[el.kind].realize
        out.extend(hook(el, ctx) if hook is not None else (el,))

    channels = board.channels
    if not channels:  # keep the record to the machine's own nets, in the compiler's order
        graph = algebraic_graph(board)
        order = [n for level in nx.topological_generations(graph) for n in sorted(level)]
        channels = tuple(Channel(n, n, location=board.header_location("profile")) for n in order)
    realized = replace(board, elements=tuple(out), tables=tuple(tables), channels=tuple(channels))
    return Realization(
        board=realized,
        original=board,
        nonideal=ni,
        mode=mode,
        origin=ctx.origin,
        settle=ctx.settle,
        pots=ctx.pots,
        notes=notes,
        fastest_lag=min(ctx.lags) if ctx.lags else None,
        rests=ctx.rests,
    )


# -- a solver for stiff lags ------------------------------------------------------------------


class StiffLags(OdeSolver):
    """LSODA (Adams, switching to BDF where the set-up is stiff), falling back
    to BDF for the rest of a solve if LSODA's steps stay at the size of the
    fastest lag -- it is then stuck in its non-stiff mode, which happens now
    and then near a steady state.

    Use :func:`stiff_method` to make one for a given fastest lag.
    """

    fast_tau = STIFF_TAU  # the fastest lag of the board, seconds
    window = 5000  # steps over which the pace is judged (LSODA leaves its start in far fewer)

    def __init__(self, fun, t0, y0, t_bound, vectorized=False, **options):
        super().__init__(fun, t0, y0, t_bound, vectorized)
        self._options = options
        self._inner = LSODA(fun, t0, y0, t_bound, vectorized=vectorized, **options)
        self._times = [t0]
        self._counts = (0, 0, 0)
        self.switched = False

    def _step_impl(self):
        inner = self._inner
        inner.step()
        self.t, self.y = inner.t, inner.y
        if inner.status == "failed":
            return False, "LSODA failed"
        if not self.switched:
            self._times.append(inner.t)
            if len(self._times) > self.window:
                span = self._times[-1] - self._times[-1 - self.window]
                if span < self.window * 20.0 * self.fast_tau:  # stuck at the stability limit
                    self._switch()
                del self._times[: -self.window - 1]
        return True, None

    def _switch(self):
        inner = self._inner
        self._counts = tuple(a + b for a, b in zip(self._counts, (inner.nfev, inner.njev, inner.nlu)))
        options = {k: v for k, v in self._options.items() if k in ("rtol", "atol", "max_step", "jac", "jac_sparsity")}
        self._inner = BDF(self._fun, inner.t, inner.y, self.t_bound, **options)
        self._inner.step()
        self.t, self.y = self._inner.t, self._inner.y
        self.switched = True

    def _dense_output_impl(self):
        return self._inner._dense_output_impl()

    @property
    def step_size(self):
        return self._inner.step_size

    @property
    def nfev(self):
        return self._counts[0] + self._inner.nfev

    @nfev.setter
    def nfev(self, value):  # OdeSolver.__init__ sets it
        pass

    @property
    def njev(self):
        return self._counts[1] + self._inner.njev

    @njev.setter
    def njev(self, value):
        pass

    @property
    def nlu(self):
        return self._counts[2] + self._inner.nlu

    @nlu.setter
    def nlu(self, value):
        pass


def stiff_method(fast_tau: float) -> type:
    """A :class:`StiffLags` solver for a board whose fastest lag is ``fast_tau`` seconds."""
    return type("StiffLags", (StiffLags,), {"fast_tau": float(fast_tau)})


# -- compiling the real machine ----------------------------------------------------------------


@dataclass
class RealizedBoard(CompiledBoard):
    """A compiled realized board: the OP right-hand side of the real machine,
    with its HOLD and IC variants and the map back to the real elements."""

    original: Board | None = None
    realization: Realization | None = None
    settle: list[tuple[int, float]] = field(default_factory=list)  # (state index, time constant)
    synthetic_states: list[int] = field(default_factory=list)
    rests: list[tuple[int, Callable]] = field(default_factory=list)  # (state index, its solver: RealizeContext.at_rest)
    looped: bool = False  # lags may sit in loops closed by implicit elements: settled until they agree

    def initial_state(self) -> np.ndarray:
        """IC mode held long: integrators at their ICs, lags and absorption branches settled."""
        return self.settled(super().initial_state())

    def settled(self, x: np.ndarray) -> np.ndarray:
        x = np.array(x, dtype=float)
        if (self.settle or self.rests) and self.mode_rhs.reset is not None:
            # each lag and branch obeys s' = (target - s)/tau, so s + tau*s' is its target;
            # one pass per element settles chains of lags in order
            for _ in range(len(self.settle) + len(self.rests) + 1):
                self._settle_pass(x, 1.0)
            # a state at rest (a high-gain amplifier's) is solved for where its rate vanishes in
            # every pass; a lag in the loop of an implicit element (a servo in a high-gain
            # amplifier's feedback) follows it: half-way passes, until both agree
            for _ in range(_REST_PASSES if self.looped else 0):
                before = x.copy()
                self._settle_pass(x, 0.5)
                if np.all(np.abs(x - before) <= 1e-14 * (1.0 + np.abs(x))):
                    break
        return x

    def _settle_pass(self, x: np.ndarray, step: float) -> None:
        d = self.mode_rhs.reset(0.0, x)
        for i, tau in self.settle:
            x[i] = x[i] + step * tau * d[i]
        for i, solve in self.rests:
            if solve is not None:
                x[i] = solve(self._minus_rate(x, i), ())
        self._linear_rest(x)

    def _linear_rest(self, x: np.ndarray) -> None:
        """The states at rest without a solver of their own (a linear network's, a Padé
        delay's) together: one Newton step on their rates (exact for a linear network)."""
        linear = [i for i, solve in self.rests if solve is None]
        if not linear:
            return
        rate = self.mode_rhs.reset
        d = np.asarray(rate(0.0, x), dtype=float)[linear]
        jac = np.empty((len(linear), len(linear)))
        for c, i in enumerate(linear):
            y = x.copy()
            h = 1e-6 * max(1.0, abs(x[i]))
            y[i] += h
            jac[:, c] = (np.asarray(rate(0.0, y), dtype=float)[linear] - d) / h
        x[linear] = x[linear] - np.linalg.solve(jac, d)

    def _minus_rate(self, x: np.ndarray, i: int) -> Callable:
        """``-dx_i/dt`` in IC as a function of ``x_i``, the rest of ``x`` as it is."""

        def f(value: float) -> float:
            y = x.copy()
            y[i] = value
            return -float(self.mode_rhs.reset(0.0, y)[i])

        return f

    def reset_state(self, x: np.ndarray) -> np.ndarray:
        """The IC relays close: integrators jump to their ICs; lags and branches keep their charge."""
        y = CompiledBoard.initial_state(self)
        for i in self.synthetic_states:
            y[i] = x[i]
        return y


def _flat_profile(profile: Profile, ni: NonIdeal) -> Profile:
    """What the realized board is compiled on: no limits, the clip level if
    clipping is on, and the dial if pots are rounded but not loaded (loaded
    pots come out of :func:`realize` with their delivered value)."""
    return Profile(
        name=profile.name,
        description=profile.description,
        clip=profile.clip if ni.clipping else None,
        pot_resolution=profile.pot_resolution if ni.dial and not ni.pot_loading else None,
        overload=profile.overload,
    )


def _swept_pots(board: Board, sweep) -> list[str]:
    """The elements whose dial depends on a swept param (params computed from one count)."""
    from . import swept_and_derived
    from ..expr import parse_expr

    depends = swept_and_derived(board, sweep)
    dialled = [(el, ELEMENTS[el.kind].dial_param) for el in board.elements]
    return [
        el.designator
        for el, dial in dialled
        if dial is not None and parse_expr(el.param(dial), el.location).names & depends
    ]


def compile_real(board: Board, profile: Profile, params=None, freeze=None, sweep=None, ensemble=None) -> RealizedBoard:
    """Check ``board`` against ``profile``, realize its imperfections and compile
    the result (see :func:`analogsim.compile.compile_board`)."""
    ni = profile.nonideal or NonIdeal()
    params = dict(params or {})
    freeze = dict(freeze or {})
    diags = check_board(board, profile=profile, params=params)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    drivers = board.drivers()
    for name in freeze:
        if name not in drivers:
            raise BoardError(f"--freeze {name}: no such net{did_you_mean(name, drivers)} (nets: {', '.join(sorted(drivers))})",
                             Location(board.path))
    if sweep and ni.pot_loading and _swept_pots(board, sweep):
        raise BoardError(
            f"pots {', '.join(_swept_pots(board, sweep))} depend on the swept param: a loaded pot's setting is "
            "worked out one value at a time, so it cannot be swept in one batch; sweep with pot loading off "
            "(--nonideal pot_loading=off) or run the values one by one",
            Location(board.path),
        )
    flat = _flat_profile(profile, ni)
    real = realize(board, profile, params, freeze, "op")
    op = compile_board(real.board, flat, params, freeze, sweep=sweep, ensemble=ensemble)
    state_of = {el.designator: i for i, el in enumerate(op.state_elements)}
    synthetic = [state_of[d] for d in real.origin if d in state_of]
    dynamic = bool(synthetic) or bool(ni.drift) or bool(ni.leakage)
    variants = {}
    for mode in ("hold", "ic") if dynamic else ():
        variant = compile_board(realize(board, profile, params, freeze, mode).board, flat, params, freeze)
        if variant.net_names != op.net_names or [e.designator for e in variant.state_elements] != list(state_of):
            raise BoardError(f"the {mode.upper()} variant of the realized board does not match its OP layout", Location(board.path))
        variants[mode] = variant.rhs

    compiled = RealizedBoard(**{f.name: getattr(op, f.name) for f in fields(CompiledBoard)})
    compiled.original = board
    compiled.realization = real
    compiled.profile = profile.with_(clip=flat.clip)
    compiled.mode_rhs = MachineModes(hold=variants.get("hold"), reset=variants.get("ic"))
    compiled.settle = [(state_of[d], tau) for d, tau in real.settle]
    compiled.rests = [(state_of[d], solve) for d, solve in real.rests]
    compiled.looped = any(ELEMENTS[el.kind].implicit for el in board.elements)
    compiled.synthetic_states = synthetic
    if real.fastest_lag is not None and real.fastest_lag < STIFF_TAU:
        # the lags make the set-up stiff: LSODA with a BDF fallback; its many short steps
        # at the start of every solve are not a run that will not finish (analogsim.runtime.guard)
        compiled.solver_hint = {"method": stiff_method(real.fastest_lag), "max_steps": STIFF_MAX_STEPS}
    # overloads under the real element's name; the internal nets of a model have no lamp
    real_drivers = {el.output: el for el in board.elements if ELEMENTS[el.kind].watched}
    compiled.watched = [(real_drivers[op.net_names[k]].designator, k) for _, k in op.watched if op.net_names[k] in real_drivers]
    compiled.notes = [f"{profile.name} machine: {ni.describe()}", *real.notes]
    return compiled
