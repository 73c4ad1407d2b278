"""Switching instants: the solver stops where a relay changes over or a limiter
reaches a limit, and starts afresh from there.

A comparator or limiter makes the right-hand side jump (or kink) where one of
its *switching functions* -- linear in the nets, declared by the element
family (``ElementRule.switching``) -- changes sign.  A step that straddles
such an instant mixes the two sides in its stages, and its error is no
longer the one the solver controls.  So the run treats the board as a
hybrid system:

* between two switchings, every switch position is *locked*
  (:class:`~analogsim.elements.modes.ModeLock`): the right-hand side is
  smooth, and each switching function is a terminal solver event, watched
  only for the crossing that leaves its present side;
* at the root (found to machine precision by the solver's root finder) the
  integration ends, the switches that fired change over, any switch whose
  function that change made jump across zero follows, and a new integration
  starts from that state.

A function exactly at zero counts as negative (a comparator connects ``a``
only while ``x > 0``), so a comparator whose input rests at zero does not fire
until the input leaves zero.  A relay that its own loop holds at its switching
point would switch without end at one instant (an ideal relay has neither
delay nor hysteresis to set a chatter frequency): after :data:`MAX_STALLED`
switchings in a row without time moving on, the run stops with a
:class:`~analogsim.errors.RunError` naming the element.

The switching functions are watched by the one solver loop
(:mod:`analogsim.runtime.integrate`), which asks this module for them after
every accepted step, ends the step at the first crossing and starts afresh.
Elements with memory (a relay with hysteresis: ``ElementRule.memory``) join
the same watch with the functions of their present states
(:mod:`analogsim.runtime.memory`).

Batched runs (sweeps, ensembles: many states in one right-hand side) have no
single switching instant; there comparators and limiters stay free and the
adaptive steps find their way through them, while elements with memory keep
a state per member (:class:`~analogsim.runtime.memory.MemberSwitching`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..check import SettingResolver
from ..elements import ELEMENTS
from ..errors import RunError
from .lamps import crossing
from .memory import SAME_INSTANT, Memories

__all__ = ["Switches", "MAX_STALLED"]

#: Switchings in a row, each less than STALL of the segment after the one before,
#: that make a relay chatter (switch without end at one instant).
MAX_STALLED = 200
STALL = 1e-10
#: A switching function further than this (machine units) across zero has jumped there
#: (another switch changed over); closer, it is round-off of a crossing at the same instant.
JUMP = 1e-9
#: The short step (machine seconds, per second of segment) that shows where a function at zero is going.
NUDGE = 1e-7


@dataclass(frozen=True)
class Surface:
    element: str
    slot: int  # the element's index in the mode lock
    index: np.ndarray  # net indices
    coef: np.ndarray
    offset: float
    what: str


class Switches:
    """The switching functions of a compiled board (empty for a smooth board)."""

    def __init__(self, compiled):
        self.compiled = compiled
        self.lock = compiled.modes
        board = compiled.board
        drivers = board.drivers()
        resolver = SettingResolver(board, compiled.params, set(drivers))
        self.surfaces: list[Surface] = []
        for el in board.elements:
            rule = ELEMENTS[el.kind]
            if rule.switching is None or el.output in compiled.freeze or self.lock is None:
                continue
            slot = self.lock.index.get(el.designator)
            if slot is None:  # it locks no position (an element with memory switches through that instead)
                continue
            for terms, offset, what in rule.switching(el, resolver):
                index = np.array([compiled.net_index(net) for net, _ in terms], dtype=int)
                coef = np.array([c for _, c in terms], dtype=float)
                self.surfaces.append(Surface(el.designator, slot, index, coef, float(offset), what))
        self.memories = Memories(compiled)  # the elements with memory: their states, their functions
        self._nets = compiled.nets_point
        self._key = None
        self._values = None
        self._stalled = 0

    def __bool__(self) -> bool:
        return bool(self.surfaces) or bool(self.memories)

    def nets(self, t: float, x: np.ndarray):
        """Every net at (t, x), under the present lock (kept for the next call at the same point)."""
        key = (t, x.tobytes())
        if key != self._key:
            self._key, self._at = key, self._nets(t, x)
            self._values = None
        return self._at

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        """Every switching function at (t, x), under the present lock; exact zeros count as negative."""
        nets = self.nets(t, x)
        if self._values is None:
            v = np.array([float(np.dot(s.coef, [nets[k] for k in s.index])) + s.offset for s in self.surfaces])
            self._values = np.where(v == 0.0, -1e-300, v)
        return self._values

    def set_modes(self, side: np.ndarray | None) -> None:
        """Lock the switches in the positions the sides of their functions give (None: free)."""
        self._key = None
        if side is None:
            self.lock.modes = None
            return
        modes = np.zeros(len(self.lock.index))
        for s, sign in zip(self.surfaces, side):
            modes[s.slot] += sign
        self.lock.modes = modes

    def sides(self, t: float, x: np.ndarray, side: np.ndarray | None = None, keep=(), span: float = 1.0) -> np.ndarray:
        """The side of every function at (t, x), switches following one another
        until they agree (``keep``: indices whose side is given, having just fired).

        A function further than :data:`JUMP` across zero has jumped there (a
        switch upstream changed over) and changes side; one within round-off
        of zero is crossing at this very instant or has just touched it: it
        takes the side it is moving to (a short step along the locked
        right-hand side shows which)."""
        if side is None:
            self.set_modes(None)
            side = np.sign(self.values(t, x))
            keep = ()
        h = NUDGE * max(span, 1.0)
        for _ in range(len(self.surfaces) + 1):
            self.set_modes(side)
            values = self.values(t, x)
            ahead = np.sign(self.values(t + h, x + h * np.asarray(self.compiled.rhs(t, x), dtype=float)))
            flip = [
                j for j, v in enumerate(values)
                if j not in keep and (np.sign(v) != side[j] if abs(v) > JUMP else ahead[j] != side[j])
            ]
            if not flip:
                break
            side = side.copy()
            side[flip] = -side[flip]
        return side

    # -- what the solver loop asks (analogsim.runtime.integrate) ------------------------------
    def begin(self, t: float, x: np.ndarray, span: float) -> None:
        """A run from ``t`` for ``span`` seconds: the positions settled from the signs at (t, x)."""
        self._span = span
        self._stalled = 0
        self.memories.lock_present()
        self._side = self.sides(t, x, span=span)
        self._settle(t, x)
        self._restart(t, x)

    def _settle(self, t: float, x: np.ndarray) -> None:
        """States with memory that a change upstream carried beyond a threshold change
        at once; the switches follow any change that makes."""
        if self.memories:
            before = len(self.memories.times)
            self.memories.settle(t, lambda: self._changed(t, x))
            if len(self.memories.times) != before:
                self._side = self.sides(t, x, self._side, span=self._span)

    def _changed(self, t: float, x: np.ndarray):
        self._key = None  # (a state changed: the nets are new)
        return self.nets(t, x)

    def _restart(self, t: float, x: np.ndarray) -> None:
        self.set_modes(self._side)
        if self.memories:
            self.memories.restart(self.nets(t, x))
        # a function that starts within round-off on the side it is about to leave is measured
        # from its start, so that a crossing in the first step is still seen
        start = self.values(t, x)
        self._offset = np.where(np.sign(start) != self._side, start, 0.0)
        self._leaving = -self._side  # each function is watched for the crossing that leaves its side
        self._since = t
        self._fired = None

    def positions(self) -> np.ndarray:
        return self._side.copy()

    def events(self, t: float, x: np.ndarray) -> np.ndarray:
        """The switching functions as watched: each rises through zero where it fires
        (the switches' first, then those of the elements with memory)."""
        g = self._leaving * (self.values(t, x) - self._offset)
        return np.concatenate([g, self.memories.events(self.nets(t, x))]) if self.memories else g

    def first_crossing(self, g: np.ndarray, g_new: np.ndarray, dense, t_old: float, t: float) -> float | None:
        """The first switching instant of a step from ``t_old`` to ``t`` (its
        dense output ``dense``), or None; ``g``/``g_new``: :meth:`events` at its ends."""
        active = np.nonzero((g <= 0) & (g_new >= 0))[0]
        if not active.size:
            return None
        roots = [(crossing(lambda tt, j=j: float(self.events(tt, dense(tt))[j]), t_old, t), int(j)) for j in active]
        te, first = min(roots)
        n = len(self.surfaces)
        same = [j - n for r, j in roots if j >= n and r - te <= SAME_INSTANT * max(1.0, abs(te))]
        self._fired = (first, te, same if first >= n else [])
        return te

    def change(self, t: float, x: np.ndarray) -> None:
        """The switch that fired at (t, x) changes over, and any that this makes jump follows."""
        first, te, remembered = self._fired
        self._stalled = self._stalled + 1 if te - self._since <= STALL * self._span else 0
        if self._stalled > MAX_STALLED:
            _chatter(self, first, te)
        if remembered:  # elements with memory change state; the switches follow
            self.memories.fire(te, remembered, self.nets(t, x))
            self._key = None
            self._side = self.sides(t, x, self._side, span=self._span)
        else:
            side = self._side.copy()
            side[first] = -side[first]
            self._side = self.sides(t, x, side, keep={first}, span=self._span)
        self._settle(t, x)
        self._restart(t, x)

    def free(self) -> None:
        """The run is over: every switch decides from its input again."""
        self.set_modes(None)


def _chatter(switches: Switches, first: int, te: float):
    n = len(switches.surfaces)
    if first < n:
        designator, what = switches.surfaces[first].element, switches.surfaces[first].what
    else:
        designator, what = switches.memories.owner(first - n), switches.memories.what(first - n)
    el = switches.compiled.board.element(designator)
    raise RunError(
        f"{el.designator} chatters at t={te:.9g} s of machine time: it switched {MAX_STALLED} times "
        f"without time moving on ({what}), as an ideal relay held at its switching point by "
        "its own loop does; the run stops there (re-patch the loop, e.g. drive the relay from a "
        "variable that crosses zero)",
        el.location,
    )
