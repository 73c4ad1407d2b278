"""Overload lamps: which output passed full scale, when, and how far.

Every watched output (amplifiers, multipliers, function generators) of every
member of a run (one for a plain run; a sweep's or an ensemble's members)
has a lamp.  The lamps look at the run after the solver has made it, at the
samples and at every solver step end together, and inside every step whose
bound of the output comes beyond the overload level, at the extremes of the
output on the step's dense output (:mod:`analogsim.runtime.peaks`): no peak
between two points looked at goes unseen.  A lamp lights where ``|v|`` first
goes beyond the overload level, at the root of ``|v(t)| = level`` on the
dense output of that step, found to the precision of floating point, as a
solver event would find it -- but with no event function evaluated at every
step for every output.  A lit lamp's peak is the largest ``|v|`` of the run
and its instant (the first, of equal ones); a dark lamp reports none (an
output that never passed the level is not looked at member by member).

A lamp that lit on a value within :data:`OVERLOAD_TOLERANCE` of the level is
no overload: a variable scaled to reach exactly full scale does not light it
through rounding.  Its crossing is found only if a later point confirms the
overload (a sweep whose every member ends at exactly full scale would
otherwise search a root per member for lamps that never show); only batches
defer (``defer=True``), whose right-hand side does not change after the solve.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np
from scipy.optimize import brentq

__all__ = ["Lamps", "LitLamp", "OVERLOAD_TOLERANCE", "Steps", "crossing"]

#: An output must pass the overload level by more than this to count as overloaded.
OVERLOAD_TOLERANCE = 1e-9
#: Root tolerance of a crossing instant (solve_ivp's for its events).
_EPS = np.finfo(float).eps


class Steps(NamedTuple):
    """The solver steps a look's points lie on (step ``i`` from ``t[i-1]`` to ``t[i]``),
    and those whose bound of ``|v|`` comes beyond the level: output ``w[j]`` of member
    ``m[j]`` over step ``i[j]``, ``bound[j]`` (:mod:`analogsim.runtime.peaks`);
    ``peaks(i, w, members)``: for each member, (instants, values) of the extremes of
    output ``w`` over step ``i``."""

    t: np.ndarray
    w: np.ndarray
    i: np.ndarray
    m: np.ndarray
    bound: np.ndarray
    peaks: Callable


class LitLamp(NamedTuple):
    """One lamp that lit: which output (its index among the watched), which member, when, how far."""

    watched: int
    member: int
    time: float
    peak: float
    peak_time: float


def crossing(g, ta: float, tb: float) -> float:
    """The root of ``g`` in ``[ta, tb]`` with ``g(ta) <= 0 < g(tb)`` (``tb`` if there is no sign change)."""
    ga = g(ta)
    if ga >= 0:
        return float(ta)
    if not g(tb) > 0:
        return float(tb)
    return float(brentq(g, ta, tb, xtol=4 * _EPS, rtol=4 * _EPS))


class Lamps:
    """The lamps of ``watched`` outputs in ``members`` members at overload level ``level``."""

    def __init__(self, watched: int, level: float, members: int = 1, defer: bool = False):
        self.level = float(level)
        self.defer = defer  # a batch's lamps: refine closures stay valid after the solve
        shape = (watched, members)
        self.first = np.full(shape, np.inf)
        self.peak = np.zeros(shape)
        self.peak_time = np.zeros(shape)
        self._last_t: float | None = None
        self._last_v: np.ndarray | None = None  # (watched, members) at the last point looked at
        # crossings not yet searched: (watched, member) -> (refine, ta, tb), for lamps
        # that so far passed the level by no more than the tolerance
        self._pending: dict[tuple[int, int], tuple] = {}

    def look(self, t: np.ndarray, values: np.ndarray, refine=None, steps: "Steps | None" = None) -> None:
        """Points in time order: ``t`` (P,), ``values`` (watched, P, members).

        ``refine(w, m, ta, tb)`` gives the instant output ``w`` of member ``m``
        reaches the level between the points ``ta`` and ``tb`` (default ``tb``);
        ``steps``: the solver steps the points lie on, searched between the
        points where their bound comes beyond the level.
        Raises ``FloatingPointError`` naming the output index if one is not finite."""
        t = np.asarray(t, dtype=float)
        if t.size == 0 or self.first.shape[0] == 0:
            return
        top = np.maximum(values.max(axis=(1, 2)), -values.min(axis=(1, 2)))
        bad = ~np.isfinite(top)
        if bad.any():
            raise FloatingPointError(int(np.argmax(bad)))
        near = np.zeros(top.size, dtype=bool)
        if steps is not None:
            near[steps.w] = True
        for w in np.nonzero((top > self.level) | near)[0]:
            # (below the level nothing lights, and nothing beats the peak of a lamp that lit)
            extra = self._search(int(w), t, values[w], steps) if near[w] else {}
            self._look_one(int(w), t, values[w], refine, extra)
        self._last_t, self._last_v = float(t[-1]), values[:, -1, :].copy()

    def _search(self, w: int, t: np.ndarray, v: np.ndarray, steps: "Steps") -> dict:
        """The extremes inside the steps that may hold this lamp's first crossing or a
        peak beyond every value looked at: member -> (instants, values)."""
        mag = np.abs(v)
        best = np.maximum(np.abs(self.peak[w]), mag.max(axis=0))
        over = mag > self.level
        unlit = ~np.isfinite(self.first[w])
        before = np.where(unlit, np.where(over.any(axis=0), t[np.argmax(over, axis=0)], np.inf), -np.inf)
        mine = steps.w == w
        i, m, bound = steps.i[mine], steps.m[mine], steps.bound[mine]
        wanted = (bound > best[m]) | (steps.t[i - 1] < before[m])
        found: dict[int, list] = {}
        for step in np.unique(i[wanted]):
            members = m[wanted & (i == step)]
            for member, (times, vals) in zip(members, steps.peaks(int(step), w, members)):
                if not np.isfinite(vals).all():
                    raise FloatingPointError(w)
                found.setdefault(int(member), []).append((times, vals))
        return {member: (np.concatenate([a for a, _ in parts]), np.concatenate([b for _, b in parts]))
                for member, parts in found.items()}

    def _look_one(self, w: int, t: np.ndarray, v: np.ndarray, refine, extra: dict) -> None:
        mag = np.abs(v)
        j = np.argmax(mag, axis=0)
        cols = np.arange(v.shape[1])
        better = mag[j, cols] > np.abs(self.peak[w])
        self.peak[w] = np.where(better, v[j, cols], self.peak[w])
        self.peak_time[w] = np.where(better, t[j], self.peak_time[w])
        inside = {}  # member -> the first instant inside a step beyond the level
        for m, (times, vals) in extra.items():
            self.at(w, m, float(times[np.argmax(np.abs(vals))]), float(vals[np.argmax(np.abs(vals))]))
            beyond = np.abs(vals) > self.level
            if beyond.any():
                inside[m] = float(times[beyond].min())
        over = mag > self.level
        lit = over.any(axis=0)
        lit[list(inside)] = True
        for m in np.nonzero(~np.isfinite(self.first[w]) & lit)[0]:
            p = int(np.argmax(over[:, m])) if over[:, m].any() else t.size
            if m in inside and (p == t.size or inside[m] < t[p]):
                p = int(np.searchsorted(t, inside[m], side="left"))  # the points before it are within the level
                tb = inside[m]
            else:
                tb = float(t[p])
            if p > 0:
                ta = t[p - 1]
            elif self._last_t is not None and abs(self._last_v[w, m]) <= self.level:
                ta = self._last_t
            else:  # beyond the level at the first point of the run
                self.first[w, m] = t[0]
                continue
            most = max(mag[:, m].max(), np.abs(extra[m][1]).max() if m in extra else 0.0)
            if self.defer and refine is not None and most <= self.level + OVERLOAD_TOLERANCE:
                self._pending[(w, int(m))] = (refine, float(ta), float(tb))
                self.first[w, m] = float(tb)
                continue
            self.first[w, m] = refine(w, int(m), float(ta), float(tb)) if refine is not None else float(tb)

    def passed(self, t: float, last: np.ndarray) -> None:
        """Points up to ``t`` went by with every output within the level; ``last``
        (watched, members): the outputs at ``t``."""
        self._last_t, self._last_v = float(t), np.array(last, dtype=float)

    def at(self, w: int, m: int, t: float, value: float) -> None:
        """A value looked at outside the points (a crossing's root, an extreme inside a
        step) joins the peak; of two equal peaks (a clipped output), the earlier."""
        size, peak = abs(value), abs(self.peak[w, m])
        if size > peak or (size == peak and t < self.peak_time[w, m]):
            self.peak[w, m], self.peak_time[w, m] = value, t

    def merge(self, other: "Lamps") -> None:
        """Fold the lamps of another stretch of the same run (a cycle of repetitive operation)."""
        earlier = other.first < self.first
        self._pending = {key: p for key, p in self._pending.items() if not earlier[key]}
        self._pending.update({key: p for key, p in other._pending.items() if earlier[key]})
        better = np.abs(other.peak) > np.abs(self.peak)
        self.peak = np.where(better, other.peak, self.peak)
        self.peak_time = np.where(better, other.peak_time, self.peak_time)
        self.first = np.minimum(self.first, other.first)

    def lit(self) -> list[LitLamp]:
        """The overloads, in order of their first instants (then member, then output)."""
        over = np.isfinite(self.first) & (np.abs(self.peak) > self.level + OVERLOAD_TOLERANCE)
        for w, m in zip(*np.nonzero(over)):
            pending = self._pending.pop((int(w), int(m)), None)
            if pending is not None:  # confirmed since: its crossing is searched now
                refine, ta, tb = pending
                self.first[w, m] = refine(int(w), int(m), ta, tb)
        out = [
            LitLamp(int(w), int(m), float(self.first[w, m]), float(self.peak[w, m]), float(self.peak_time[w, m]))
            for w, m in zip(*np.nonzero(over))
        ]
        return sorted(out, key=lambda lamp: (lamp.time, lamp.member, lamp.watched))
