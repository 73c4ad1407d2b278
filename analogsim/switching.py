"""Switching instants: the solver stops where a relay changes over or a limiter
reaches a limit, and starts afresh from there.

A comparator or limiter makes the right-hand side jump (or kink) when one of
its *switching functions* -- linear in the nets, declared by the element
family (``ElementRule.switching``) -- changes sign.  An adaptive step that
straddles such an instant is rejected again and again until it is tiny, and
the error made there is no longer controlled.  Instead each switching
function is a terminal solver event: the integration ends at the root
(found to machine precision by the solver's root finder), and a new one
starts from that state, with the right-hand side on the other side of the
switch.  After a switch, that function is watched only for the crossing
back (a function that has just crossed upward can next cross only
downward), so the restart does not find the same root again.

A function that sits exactly at zero counts as negative ("x > 0" is the
comparator's test), so a comparator driven by a net that rests at zero does
not fire until the net leaves zero.  A relay that chatters (switches more
than :data:`MAX_SWITCHES` times in one segment) is left to the adaptive
steps for the rest of that segment, and the run's notes say so.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

from .check import SettingResolver
from .elements import ELEMENTS

__all__ = ["Switches", "solve_switched", "MAX_SWITCHES"]

#: Switchings in one OP segment beyond which a relay is said to chatter.
MAX_SWITCHES = 5000


@dataclass(frozen=True)
class Surface:
    element: str
    index: np.ndarray  # net indices
    coef: np.ndarray
    offset: float
    what: str


class Switches:
    """The switching functions of a compiled board (empty for a smooth board)."""

    def __init__(self, compiled):
        self.compiled = compiled
        board = compiled.board
        drivers = board.drivers()
        resolver = SettingResolver(board, compiled.params, set(drivers))
        frozen = set(compiled.freeze)
        self.surfaces: list[Surface] = []
        for el in board.elements:
            rule = ELEMENTS[el.kind]
            if rule.switching is None or el.output in frozen:
                continue
            for terms, offset, what in rule.switching(el, resolver):
                index = np.array([compiled.net_index(net) for net, _ in terms], dtype=int)
                coef = np.array([c for _, c in terms], dtype=float)
                self.surfaces.append(Surface(el.designator, index, coef, float(offset), what))
        self.notes: list[str] = []
        self._nets = getattr(compiled, "nets_point", None) or compiled.nets
        self._key = None
        self._values = None

    def __bool__(self) -> bool:
        return bool(self.surfaces)

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        key = (t, x.tobytes())
        if key != self._key:
            nets = self._nets(t, x)
            v = np.array([float(np.dot(s.coef, [nets[k] for k in s.index])) + s.offset for s in self.surfaces])
            self._key, self._values = key, np.where(v == 0.0, -1e-300, v)
        return self._values

    def event(self, j: int, direction: float):
        def crossing(t, x):
            return self.values(t, x)[j]

        crossing.terminal = True
        crossing.direction = direction
        return crossing


def solve_switched(switches: Switches, ta: float, tb: float, x0: np.ndarray, t_eval: np.ndarray, events, solver: dict):
    """``solve_ivp`` from ``ta`` to ``tb``, restarted at every switching instant.

    Returns what ``solve_ivp`` does (``t``, ``y``, ``status``, ``message``, and
    ``t_events`` of the given ``events``), the pieces joined."""
    rhs = switches.compiled.rhs
    n_watch = len(events)
    direction = np.zeros(len(switches.surfaces))
    t_events: list[list[float]] = [[] for _ in range(n_watch)]
    ts, ys = [], []
    t, x, remaining = ta, np.asarray(x0, dtype=float), t_eval
    count = 0
    while True:
        switching = [switches.event(j, d) for j, d in enumerate(direction)] if count <= MAX_SWITCHES else []
        sol = solve_ivp(rhs, (t, tb), x, t_eval=remaining, events=[*events, *switching], **solver)
        ts.append(sol.t)
        ys.append(sol.y)
        for j in range(n_watch):
            t_events[j].extend(float(v) for v in sol.t_events[j])
        if sol.status != 1:
            break
        fired = [j for j in range(len(switching)) if len(sol.t_events[n_watch + j])]
        te = min(float(sol.t_events[n_watch + j][0]) for j in fired)
        xe = next(sol.y_events[n_watch + j][0] for j in fired if float(sol.t_events[n_watch + j][0]) == te)
        after = _side_after(switches, te, xe, tb - ta)
        for j in fired:
            if abs(float(sol.t_events[n_watch + j][0]) - te) <= 1e-12 * max(1.0, abs(te)):
                direction[j] = -after[j] if after[j] else 0.0
        count += 1
        if count > MAX_SWITCHES:
            names = ", ".join(sorted({switches.surfaces[j].element for j in fired}))
            switches.notes.append(
                f"{names} switched more than {MAX_SWITCHES} times between t={ta:g} and t={te:g} s (the relay "
                "chatters); from there on the switchings are left to the adaptive steps"
            )
        t, x = te, np.asarray(xe, dtype=float)
        remaining = remaining[remaining > te]
        if remaining.size == 0:  # t_eval ends at tb: the switch fell on the segment's end
            break
    return SimpleNamespace(
        t=np.concatenate(ts),
        y=np.concatenate(ys, axis=1),
        status=sol.status if sol.status < 0 else 0,
        message=sol.message,
        t_events=[np.array(v) for v in t_events],
    )


def _side_after(switches: Switches, te: float, xe: np.ndarray, span: float) -> np.ndarray:
    """The sign of each switching function just after ``te`` (a short Euler step on)."""
    h = 1e-9 * max(span, 1e-9)
    xa = xe + h * np.asarray(switches.compiled.rhs(te, xe), dtype=float)
    return np.sign(switches.values(te + h, xa))
