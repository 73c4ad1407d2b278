"""The lamps' search of a solver step: the largest |output| between the points looked at.

A lamp looks at the samples and at every step end (:mod:`analogsim.runtime.lamps`);
an output can peak between two of them.  Every step is screened with a bound
of each watched output over it from what the step ends give at no solver
cost: the values ``v_a``, ``v_b`` at its two ends and the output's rates
``d_a``, ``d_b`` there (one-sided differences along the state's own rate, the
solver's last derivative, into the step from each end).  The cubic Hermite
interpolant of these four numbers departs from the chord by at most
``(4/27)·h·(|d_a - s| + |d_b - s|)`` (``s`` the chord's slope, ``h`` the step);
the dense output of an accepted step differs from that interpolant by the
step's terms of fourth and higher order, so the bound takes twice the
departure (:data:`MARGIN`): ``max(|v_a|, |v_b|) + (8/27)·h·(|d_a - s| + |d_b - s|)``.
A straight line (a time base) has no departure, and a run whose output ends
exactly at full scale searches nothing.  Only a step whose bound comes beyond
the overload level is searched.

The search interpolates the output on the step's dense output at
:data:`NODES` Chebyshev points (exact for a polynomial of degree
``NODES - 1``: an output linear in the state is one on a step, and so is a
product of two) and takes the extremes of the interpolant, polished by
Newton's method on its derivative; the peak is the output itself at those
instants, so that a lamp reports a value the machine showed.  On a clipping machine an output that
reaches the clip level stays there a while: the output itself is looked at
where the interpolant reaches the level, and its peak is the first instant
it gets there.

A function generator driven by a state is piecewise linear in it: its output
can spike where its input passes a breakpoint inside a step, which no
interpolant of the ends sees.  Its bound comes from the kind's ``extremes``
hook instead (the least and greatest output over the range its input swept,
the input's own bound), and a step on which that range goes beyond the
output's own bound makes every watched output downstream of it (on the
algebraic paths, not through an integrator) searched; the search cuts the
step at the instants the input passes a breakpoint and interpolates each
piece on its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.polynomial import chebyshev as cheb
from scipy.optimize import brentq

from ..elements import ELEMENTS
from .lamps import OVERLOAD_TOLERANCE, Steps

__all__ = ["MARGIN", "NODES", "PeakSearch", "Screen", "clear", "excursion", "probes"]

#: Twice the largest excursion of a cubic Hermite interpolant beyond its ends, per unit of h·|rate|.
MARGIN = 8.0 / 27.0
#: Chebyshev-Lobatto points a step's output is interpolated at.
NODES = 25
#: Where the interpolant's extremes are first looked for, before Newton's method polishes them.
GRID = 129
#: The one-sided differences' offset, a fraction of the step.
PROBE = 2.0**-20

_EPS = np.finfo(float).eps
_X = np.cos(np.pi * np.arange(NODES)[::-1] / (NODES - 1))  # increasing, -1 and 1 included
_G = np.cos(np.pi * np.arange(GRID)[::-1] / (GRID - 1))
_FIT = np.linalg.inv(cheb.chebvander(_X, NODES - 1))  # values at the nodes -> Chebyshev coefficients
_ON_GRID = cheb.chebvander(_G, NODES - 1)  # coefficients -> values on the grid


def probes(step_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The offsets (back, ahead) of the one-sided differences at every step end,
    each a small fraction of the step it lies in (0 where there is none), as
    floating point represents ``t - back`` and ``t + ahead``."""
    h = np.diff(step_t)
    back = np.concatenate([[0.0], h]) * PROBE
    ahead = np.concatenate([h, [0.0]]) * PROBE
    return step_t - (step_t - back), (step_t + ahead) - step_t


def excursion(v, v_back, v_ahead, ra, rb, moved):
    """How far beyond its ends a net may go over each step: :data:`MARGIN`·h·(|d_a - s| + |d_b - s|),
    ``s`` the slope of the chord, the rates ``d`` the one-sided differences at the offsets of
    :func:`probes`; ``v``, ``v_back``, ``v_ahead``: (step ends, columns); ``ra``, ``rb``: the
    step over the offset at its start and at its end, ``moved``: the step has a length
    (columns of one: (steps, 1)); gives (steps, columns)."""
    a, b = v[..., :-1, :], v[..., 1:, :]
    with np.errstate(invalid="ignore", over="ignore"):
        chord = b - a
        if not moved.all():
            chord *= moved
        out = v_ahead[..., :-1, :] - a
        out *= ra
        out -= chord
        np.abs(out, out=out)
        other = b - v_back[..., 1:, :]
        other *= rb
        other -= chord
        np.abs(other, out=other)
        out += other
        out *= MARGIN
    return out


def clear(v, v_back, v_ahead, ra: float, rb: float, level: float, scratch: np.ndarray, size: float) -> bool:
    """Whether no member of a net can come beyond ``level`` over a stretch of steps: the
    Hermite bound with its doubled excursion, ``max(|v_a|, |v_b|) + MARGIN·h·(|d_a| + |d_b|)``,
    each term taken at its largest over the stretch and the members (``v``... as
    :func:`excursion` takes them; ``ra``, ``rb``: the largest ratios of step to offset;
    ``scratch``: an array of their shape to work in; ``size``: the largest ``|v|``).  A cheap
    look that spares the exact bound of every member where it holds."""
    if not size <= level:
        return False
    with np.errstate(invalid="ignore", over="ignore"):
        np.subtract(v_ahead, v, out=scratch)
        rate_a = max(scratch[:-1].max(), -scratch[:-1].min()) if scratch.shape[0] > 1 else 0.0
        np.subtract(v, v_back, out=scratch)
        rate_b = max(scratch[1:].max(), -scratch[1:].min()) if scratch.shape[0] > 1 else 0.0
        bound = size + MARGIN * (ra * rate_a + rb * rate_b)
    return bool(bound <= level)


@dataclass(frozen=True)
class _Source:
    """An element whose output has corners where an input driven by a state passes a breakpoint."""

    el: object
    ports: tuple  # ((input net index, breakpoints), ...) in the order of the kind's ``corners``
    output: int  # its net index
    below: tuple  # the watched outputs (indices among the watched) on the algebraic paths from it


class PeakSearch:
    """What the search of a step needs to know of a board: the watched nets
    (``index``), and its function generators driven by a state."""

    def __init__(self, compiled, index):
        board = compiled.board
        names = compiled.net_names
        pos = {name: k for k, name in enumerate(names)}
        self.index = np.asarray(index, dtype=int)
        self.board = board
        self.clip = compiled.profile.clip
        watched = {int(k): w for w, k in enumerate(self.index)}
        feeds: dict[int, set[int]] = {}
        for el in board.elements:
            if not ELEMENTS[el.kind].integrates and el.output in pos:
                for inp in el.inputs:
                    feeds.setdefault(pos[inp.net], set()).add(pos[el.output])
        affine = compiled.timing.affine_nets
        sources = []
        for el in board.elements:
            rule = ELEMENTS[el.kind]
            if rule.corners is None or el.output in compiled.freeze or el.output not in pos:
                continue
            ports = tuple((pos[el.inputs[p].net], tuple(float(x) for x in xs)) for p, xs in rule.corners(el, board))
            if all(k in affine for k, _ in ports):  # (a time base passes its breakpoints at step ends)
                continue
            below = _reachable(pos[el.output], feeds)
            sources.append(_Source(el, ports, pos[el.output], tuple(sorted(watched[k] for k in below if k in watched))))
        self.sources = sources
        # the breakpoint inputs each watched output is cut at
        self.cuts: list[list[tuple[int, tuple]]] = [[] for _ in self.index]
        for s in sources:
            for w in s.below:
                self.cuts[w].extend(s.ports)

    # -- the screen ------------------------------------------------------------------------
    def ratios(self, h: np.ndarray, back: np.ndarray, ahead: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each step over the offset at its start and at its end (0 for a step of no length)."""
        return (np.divide(h, ahead[:-1], out=np.zeros_like(h), where=ahead[:-1] > 0),
                np.divide(h, back[1:], out=np.zeros_like(h), where=back[1:] > 0))

    def bound(self, h: np.ndarray, groups, row: Callable, back: np.ndarray, ahead: np.ndarray) -> list:
        """A bound of |output| over every step from the outputs at the step ends and at their
        offsets ``back`` and ``ahead`` of :func:`probes`: ``groups``, ``[(watched, (v, v_back,
        v_ahead)), ...]``, each array (outputs, step ends, columns) (one column: the same for
        every member); ``row(k)``: any net ``k`` so, each array (step ends, columns).  Gives
        ``[(watched, bound), ...]``, each bound (outputs, steps, columns)."""
        ra, rb = (r[:, None] for r in self.ratios(h, back, ahead))
        moved = (h > 0)[:, None]  # (no excursion over the two sides of a switching instant)
        out = []
        for ws, (v, v_back, v_ahead) in groups:
            bound = excursion(v, v_back, v_ahead, ra, rb, moved)
            with np.errstate(invalid="ignore"):
                size = np.abs(v)
                bound += np.maximum(size[:, :-1], size[:, 1:])
            out.append((np.asarray(ws), bound))
        if not self.sources:
            return out
        spans: dict[int, tuple] = {}

        def span(k):
            if k not in spans:
                v, v_back, v_ahead = row(k)
                e = excursion(v, v_back, v_ahead, ra, rb, moved)
                with np.errstate(invalid="ignore"):
                    spans[k] = (np.maximum(np.abs(v[:-1]), np.abs(v[1:])) + e,
                                np.minimum(v[:-1], v[1:]) - e, np.maximum(v[:-1], v[1:]) + e)
            return spans[k]

        # the outputs a source reaches, on their own (their groups' bounds put out of the way)
        special = {}
        for s in self.sources:
            for w in s.below:
                special.setdefault(w, span(int(self.index[w]))[0])
            self._source(s, span, special)
        for ws, bound in out:
            bound[np.isin(ws, list(special))] = 0.0
        return out + [(np.array([w]), b[None]) for w, b in special.items()]

    def _source(self, s: _Source, span: Callable, out: list) -> None:
        """The bound of a source's output, and of the watched outputs downstream of it, where
        its input may pass a breakpoint inside a step (``out``: watched -> bound, changed)."""
        ranges = [span(k)[1:] for k, _ in s.ports]
        lo, hi = span(s.output)[1:]
        extremes = ELEMENTS[s.el.kind].extremes
        with np.errstate(invalid="ignore"):
            if extremes is None:  # a kind that does not say: unbounded wherever a breakpoint is in range
                inside = np.zeros(np.broadcast(lo, *(a for a, _ in ranges)).shape, dtype=bool)
                for (a, b), (_, xs) in zip(ranges, s.ports):
                    for x in xs:
                        inside |= (a < x) & (x < b)
                low, high = np.where(inside, -np.inf, lo), np.where(inside, np.inf, hi)
            else:
                low, high = extremes(s.el, self.board, ranges)
            slack = 1e-12 * (1.0 + np.abs(lo) + np.abs(hi))
            beyond = (low < lo - slack) | (high > hi + slack)
            for w in s.below:
                if self.index[w] == s.output:
                    out[w] = np.maximum(out[w], np.maximum(np.abs(low), np.abs(high)))
                else:  # what a spike of the source does further on is not bounded: searched
                    out[w] = np.where(beyond, np.inf, out[w])

    def screen(self, step_t: np.ndarray, level: float, members: int = 1) -> "Screen":
        """The screen of the steps between the step ends ``step_t`` at overload level ``level``."""
        return Screen(self, step_t, level, members)

    # -- the search ------------------------------------------------------------------------
    def _clipped(self, at: Callable, k: int, nodes, values, m: int, found):
        """``found`` (instants, values) of one member on a clipping machine: where the
        interpolant reaches the clip level (near the corner of a clipped output it
        overshoots), the output itself, and the first instant it reaches the clip level
        first among them (a clipped output stays there a while: its peak is when it
        first gets there)."""
        times, vals = found
        top = self.clip * (1.0 - 1e-12)
        there = np.abs(vals) >= top
        if not there.any():
            return found
        vals = vals.copy()
        vals[there] = at(times[there])(k)[:, m]
        t = np.concatenate([nodes, times[there]])
        order = np.argsort(t, kind="stable")
        size = np.abs(np.concatenate([values, vals[there]]))[order] - top
        if not (size >= 0).any():
            return times, vals

        def g(tt):
            return abs(float(at(np.array([tt]))(k)[0, m])) - top

        first = _first_at(g, t[order], size)
        at_first = math.copysign(self.clip, float(at(np.array([first]))(k)[0, m]))  # (reached, to the root's precision)
        return np.concatenate([[first], times]), np.concatenate([[at_first], vals])

    def peaks(self, at: Callable, ta: float, tb: float, w: int, members) -> list[tuple[np.ndarray, np.ndarray]]:
        """The extremes of watched output ``w`` over the step from ``ta`` to ``tb``, for
        each of ``members``: (instants, values).  ``at(tt)`` gives ``row(k)``: net ``k``
        at the instants ``tt`` of the step's dense output, (instants, every member)."""
        members = np.asarray(members, dtype=int)
        k = int(self.index[w])
        if not tb > ta:
            row = at(np.array([ta, tb]))(k)[:, members]
            return [(np.array([ta, tb]), row[:, j]) for j in range(members.size)]
        mid, half = 0.5 * (ta + tb), 0.5 * (tb - ta)
        nodes = mid + half * _X
        row = at(nodes)
        if not self.cuts[w]:
            values = row(k)[:, members]
            found = [(mid + half * s, v) for s, v in _maxima(_FIT @ values, self.clip)]
            if self.clip is not None:
                return [self._clipped(at, k, nodes, values[:, j], m, f) for j, (m, f) in enumerate(zip(members, found))]
            return [_actual(at, k, m, tt) for m, (tt, _) in zip(members, found)]
        inputs = {ku: _FIT @ row(ku)[:, members] for ku in {ku for ku, _ in self.cuts[w]}}
        out = []
        for j, m in enumerate(members):
            cuts = sorted({s for ku, xs in self.cuts[w] for s in _passes(inputs[ku][:, j], xs)})
            ends = np.array([-1.0, *[s for s in cuts if -1.0 < s < 1.0], 1.0])
            pieces = [(a, b) for a, b in zip(ends, ends[1:]) if b > a]
            tt = np.concatenate([mid + half * (0.5 * (a + b) + 0.5 * (b - a) * _X) for a, b in pieces])
            values = at(tt)(k)[:, m].reshape(len(pieces), NODES)
            found = [(0.5 * (a + b) + 0.5 * (b - a) * s, v)
                     for (a, b), piece in zip(pieces, values)
                     for s, v in _maxima(_FIT @ piece[:, None], self.clip)]
            out.append(_actual(at, k, m, mid + half * np.concatenate([s for s, _ in found])))
        return out


class Screen:
    """The steps of a look whose bound comes beyond the level, found a stretch of
    step ends at a time (:meth:`add`)."""

    def __init__(self, search: PeakSearch, step_t: np.ndarray, level: float, members: int = 1):
        self.search, self.t, self.members = search, step_t, members
        self.h = np.diff(step_t)
        self.back, self.ahead = probes(step_t)
        self.level = level + OVERLOAD_TOLERANCE
        self._parts: list[tuple] = []

    def add(self, a: int, k: int, groups, row: Callable) -> None:
        """The steps between the step ends ``a`` to ``a + k - 1`` screened; ``groups`` and
        ``row`` as :meth:`PeakSearch.bound` takes them, for these step ends."""
        bounds = self.search.bound(self.h[a : a + k - 1], groups, row, self.back[a : a + k], self.ahead[a : a + k])
        for ws, bound in bounds:
            near = ~(bound <= self.level)  # (a bound that is not a number is no bound)
            if not near.any():
                continue
            if bound.shape[2] < self.members:  # the same for every member
                near = np.broadcast_to(near, near.shape[:2] + (self.members,))
                bound = np.broadcast_to(bound, near.shape)
            r, i, m = np.nonzero(near)
            self._parts.append((ws[r], i + a + 1, m, bound[r, i, m]))

    @property
    def clear(self) -> bool:
        """No step's bound came beyond the level."""
        return not self._parts

    def steps(self, on_step: Callable) -> Steps:
        """The :class:`~analogsim.runtime.lamps.Steps` screened; ``on_step(i)``: ``at`` of
        :meth:`PeakSearch.peaks` for step ``i``, asked for at most once a step."""
        parts = self._parts or [(np.zeros(0, int),) * 3 + (np.zeros(0),)]
        w, i, m, bound = (np.concatenate(col) for col in zip(*parts))
        cache: dict[int, Callable] = {}
        step_t, search = self.t, self.search

        def peaks(i, w, members):
            if i not in cache:
                cache[i] = _remembered(on_step(i))
            return search.peaks(cache[i], float(step_t[i - 1]), float(step_t[i]), w, members)

        return Steps(step_t, w, i, m, bound, peaks)

    def ratios(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`PeakSearch.ratios` of the steps between the step ends ``a`` to ``b - 1``."""
        return self.search.ratios(self.h[a : b - 1], self.back[a:b], self.ahead[a:b])

    def probed(self, a: int, b: int):
        """The instants of the step ends ``a`` to ``b - 1`` and of their offsets: (t, t - back, t + ahead)."""
        t = self.t[a:b]
        return t, t - self.back[a:b], t + self.ahead[a:b]


def _remembered(at: Callable) -> Callable:
    """``at`` of a step, the nets at its nodes evaluated once: every watched output searched
    on the step asks for them (the instants of the later looks differ)."""
    last: dict[bytes, Callable] = {}

    def remembered(tt: np.ndarray):
        if tt.size != NODES:
            return at(tt)
        key = tt.tobytes()
        if key not in last:
            last.clear()
            last[key] = at(tt)
        return last[key]

    return remembered


def _first_at(g, t: np.ndarray, g_nodes: np.ndarray) -> float:
    """The first instant of ``t`` (increasing) on or after which ``g`` is no longer negative,
    found between the nodes ``t`` where ``g_nodes`` changes sign first."""
    j = int(np.argmax(g_nodes >= 0))
    if j == 0:
        return float(t[0])
    return float(brentq(g, t[j - 1], t[j], xtol=4 * _EPS, rtol=4 * _EPS)) if g(t[j]) >= 0 > g(t[j - 1]) else float(t[j])


def _actual(at: Callable, k: int, m: int, tt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The output itself at the extremes ``tt`` of its interpolant: near a corner (an output
    that stops on a rail, a high-gain amplifier's quotient running into its limit) the
    interpolant overshoots what the output ever reaches, and a lamp reports values the
    machine showed."""
    return tt, at(tt)(k)[:, m]


def _reachable(start: int, feeds: dict[int, set[int]]) -> set[int]:
    seen, stack = {start}, [start]
    while stack:
        for k in feeds.get(stack.pop(), ()):
            if k not in seen:
                seen.add(k)
                stack.append(k)
    return seen


def _maxima(c: np.ndarray, clip: float | None) -> list[tuple[np.ndarray, np.ndarray]]:
    """The local maxima of |p| over [-1, 1] (the ends included) of each column's
    Chebyshev series ``c`` (coefficients, columns): (points, values) per column."""
    p = (_ON_GRID @ c).T  # (columns, GRID)
    a = np.abs(p)
    peak = np.zeros(a.shape, dtype=bool)
    peak[:, 1:-1] = (a[:, 1:-1] >= a[:, :-2]) & (a[:, 1:-1] >= a[:, 2:])
    peak[:, [0, -1]] = True
    col, j = np.nonzero(peak)
    s = _G[j]
    inner = (j > 0) & (j < GRID - 1)
    if inner.any():
        dc = cheb.chebder(c)
        d2c = cheb.chebder(dc)
        lo, hi = _G[np.maximum(j - 1, 0)], _G[np.minimum(j + 1, GRID - 1)]
        x = s.copy()
        for _ in range(4):  # Newton's method on p' = 0, kept within the grid's bracket
            d1 = cheb.chebval(x, dc[:, col], tensor=False)
            d2 = cheb.chebval(x, d2c[:, col], tensor=False)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.where(d2 != 0, d1 / np.where(d2 != 0, d2, 1.0), 0.0)
            x = np.where(inner, np.clip(x - step, lo, hi), x)
        better = np.abs(cheb.chebval(x, c[:, col], tensor=False)) >= np.abs(p[col, j])
        s = np.where(better & inner, x, s)
    v = cheb.chebval(s, c[:, col], tensor=False)
    if clip is not None:  # an amplifier's output goes no further than the clip level
        v = np.clip(v, -clip, clip)
    counts = np.bincount(col, minlength=c.shape[1])
    return list(zip(np.split(s, np.cumsum(counts)[:-1]), np.split(v, np.cumsum(counts)[:-1])))


def _passes(c: np.ndarray, breakpoints) -> list[float]:
    """The points of [-1, 1] where the Chebyshev series ``c`` passes a breakpoint."""
    p = _ON_GRID @ c
    lo, hi = p.min(), p.max()
    out = []
    for x in breakpoints:
        if not lo <= x <= hi:
            continue
        g = p - x
        for j in np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) <= 0)[0]:
            a, b = _G[j], _G[j + 1]
            ga = g[j]
            for _ in range(60):  # bisection on the series: a breakpoint passed is found to rounding
                m = 0.5 * (a + b)
                gm = cheb.chebval(m, c) - x
                if gm == 0 or not a < m < b:
                    break
                if (gm > 0) == (ga > 0):
                    a, ga = m, gm
                else:
                    b = m
            out.append(0.5 * (a + b))
    return out
