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

Batched runs (sweeps, ensembles: many states in one right-hand side) have no
single switching instant; there the switches stay free and the adaptive steps
find their way through them.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

from ..check import SettingResolver
from ..elements import ELEMENTS
from ..errors import RunError

__all__ = ["Switches", "solve_switched", "MAX_STALLED"]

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
            slot = self.lock.index[el.designator]
            for terms, offset, what in rule.switching(el, resolver):
                index = np.array([compiled.net_index(net) for net, _ in terms], dtype=int)
                coef = np.array([c for _, c in terms], dtype=float)
                self.surfaces.append(Surface(el.designator, slot, index, coef, float(offset), what))
        self._nets = compiled.nets_point
        self._key = None
        self._values = None

    def __bool__(self) -> bool:
        return bool(self.surfaces)

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        """Every switching function at (t, x), under the present lock; exact zeros count as negative."""
        key = (t, x.tobytes())
        if key != self._key:
            nets = self._nets(t, x)
            v = np.array([float(np.dot(s.coef, [nets[k] for k in s.index])) + s.offset for s in self.surfaces])
            self._key, self._values = key, np.where(v == 0.0, -1e-300, v)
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

    def event(self, j: int, direction: float, offset: float = 0.0):
        def crossing(t, x):
            return self.values(t, x)[j] - offset

        crossing.terminal = True
        crossing.direction = direction
        return crossing


def solve_switched(switches: Switches, ta: float, tb: float, x0: np.ndarray, t_eval: np.ndarray, events, solver: dict):
    """``solve_ivp`` from ``ta`` to ``tb``, restarted at every switching instant.

    Returns what ``solve_ivp`` does (``t``, ``y``, ``status``, ``message``, and
    ``t_events`` of the given ``events``), the pieces joined, and ``pieces``:
    the dense output of each piece (:class:`scipy.integrate.OdeSolution`,
    ending at its switching instant, with the switch positions it was solved
    with), for the overload lamps to look at its steps."""
    rhs = switches.compiled.rhs
    n_watch = len(events)
    t_events: list[list[float]] = [[] for _ in range(n_watch)]
    ts, ys, pieces = [], [], []
    t, x, remaining = ta, np.asarray(x0, dtype=float), t_eval
    stalled = 0
    try:
        side = switches.sides(t, x, span=tb - ta)
        while True:
            switches.set_modes(side)
            # a function that starts within round-off on the side it is about to leave is measured
            # from its start, so that a crossing in the first step is still seen
            start = switches.values(t, x)
            offset = np.where(np.sign(start) != side, start, 0.0)
            switching = [switches.event(j, -s, offset[j]) for j, s in enumerate(side)]
            sol = solve_ivp(rhs, (t, tb), x, t_eval=remaining, events=[*events, *switching], dense_output=True, **solver)
            if sol.sol is not None:
                pieces.append((sol.sol, side.copy()))
            ts.append(np.asarray(sol.t, dtype=float))  # (solve_ivp gives lists when it stops before t_eval)
            ys.append(np.asarray(sol.y, dtype=float).reshape(x.size, -1))
            for j in range(n_watch):
                t_events[j].extend(float(v) for v in sol.t_events[j])
            if sol.status != 1:
                break
            roots = {j: float(sol.t_events[n_watch + j][0]) for j in range(len(switching)) if len(sol.t_events[n_watch + j])}
            te = min(roots.values())
            first = min(roots, key=roots.get)
            xe = np.asarray(sol.y_events[n_watch + first][0], dtype=float)
            fired = [j for j, r in roots.items() if r - te <= 1e-12 * max(1.0, abs(te))]
            stalled = stalled + 1 if te - t <= STALL * (tb - ta) else 0
            if stalled > MAX_STALLED:
                _chatter(switches, fired, te)
            side = side.copy()
            side[fired] = -side[fired]
            side = switches.sides(te, xe, side, keep=set(fired), span=tb - ta)
            t, x = te, xe
            remaining = remaining[remaining > te]
            if remaining.size == 0:  # t_eval ends at tb: the switch fell on the segment's end
                break
    finally:
        switches.set_modes(None)
    return SimpleNamespace(
        t=np.concatenate(ts),
        y=np.concatenate(ys, axis=1),
        status=sol.status if sol.status < 0 else 0,
        message=sol.message,
        t_events=[np.array(v) for v in t_events],
        pieces=pieces,
    )


def _chatter(switches: Switches, fired, te: float):
    surface = switches.surfaces[fired[0]]
    el = switches.compiled.board.element(surface.element)
    raise RunError(
        f"{el.designator} chatters at t={te:.9g} s of machine time: it switched {MAX_STALLED} times "
        f"without time moving on ({surface.what}), as an ideal relay held at its switching point by "
        "its own loop does; the run stops there (re-patch the loop, e.g. drive the relay from a "
        "variable that crosses zero)",
        el.location,
    )
