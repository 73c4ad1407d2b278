"""Discrete states with memory: elements whose switch position is not a
function of their present inputs (a relay with hysteresis).

Each such element declares a :class:`~analogsim.elements.modes.Memory`
(``ElementRule.memory``); the runtime owns the states, one per element and
member, and sets them on the board's :class:`~analogsim.elements.modes.ModeLock`
for the generated code to read:

* at the end of IC every state takes its initial value from the nets there;
* while the machine is in OP, the switching functions of each element in its
  present state are watched after every accepted solver step; where one
  rose through zero the instant is found on the step's dense output, the
  step ends there, the state changes, and the solver starts afresh
  (:mod:`analogsim.runtime.integrate`);
* in HOLD the states stay as they are.

A single run has one state per element, and its switching instants are
exact to the root finder's precision.  A sweep or an ensemble keeps a
state per member: a batch has no single switching instant, so after every
accepted step each member's functions are looked at, the step is cut back
to the first instant any member switched, that member (and any other
switching within 1e-12 relative of that instant) changes state, and the
batch starts afresh from there.  Every member so switches at its own root,
as exactly as in a single run, at the price of one restart of the whole
batch per switching instant of any member.

The states are piecewise constant in time; :meth:`Memories.at` gives them at
any instant of the run (the value before a change at that instant), so that
the samples, the overload lamps and the record see each member's output as
the solver did.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ..check import SettingResolver
from ..elements import ELEMENTS
from .lamps import crossing

__all__ = ["Memories", "MemberSwitching", "holding"]

#: Members that switch within this (relative) of the first one switch at the same instant.
SAME_INSTANT = 1e-12
#: A switching function this close beyond zero (machine units) after a change is round-off
#: of the crossing that made it, not beyond its threshold: it does not fire at once.
ROUND_OFF = 1e-9


@contextmanager
def holding(lock, states):
    """The generated code with the elements with memory in ``states`` (None: nothing to hold)."""
    if lock is None or states is None:
        yield
        return
    before, lock.states = lock.states, states
    try:
        yield
    finally:
        lock.states = before


class Memories:
    """The states of the elements with memory of a compiled board, ``members`` of each."""

    def __init__(self, compiled, members: int = 1, batch: bool = False):
        self.compiled = compiled
        self.batch = batch  # a sweep's or an ensemble's: the code reads a state per member
        self.lock = compiled.modes
        slots = self.lock.memory if self.lock is not None else {}
        self.specs = [None] * len(slots)
        if slots:
            board = compiled.board
            resolver = SettingResolver(board, compiled.params, set(board.drivers()))
            for el in board.elements:
                if el.designator in slots:
                    self.specs[slots[el.designator]] = (el, ELEMENTS[el.kind].memory(el, resolver))
        self.m = members
        self.states = np.zeros((len(self.specs), members))
        self._lines: dict = {}
        self._offset = 0.0  # what each watched function is measured from (restart)
        self.times: list[float] = []  # the instants the states changed
        self.history: list[np.ndarray] = [self.states.copy()]  # the states from each instant on

    def __bool__(self) -> bool:
        return bool(self.specs)

    # -- the states ---------------------------------------------------------------------------
    def begin(self, nets) -> None:
        """The end of IC: every state from the nets there (``nets[k]``: one value, or one per member)."""
        for r, (el, memory) in enumerate(self.specs):
            for j in range(self.m):
                self.states[r, j] = float(memory.initial(self._named(nets, j)))
        self.times, self.history = [], [self.states.copy()]
        self.lock_present()

    def lock_present(self) -> None:
        """The generated code reads the present states (one number each in a single run)."""
        if self:
            self.lock.states = self.states.copy() if self.batch else self.states[:, 0].copy()

    def at(self, t) -> np.ndarray:
        """The states at the times ``t`` (the ones before a change at that very instant):
        (elements, times) for a single run, (elements, times, members) for a batch."""
        idx = np.searchsorted(np.array(self.times), np.asarray(t, dtype=float), side="left")
        states = np.stack(self.history)[idx].transpose(1, 0, 2)  # (elements, times, members)
        return states if self.batch else states[:, :, 0]

    # -- the switching functions ----------------------------------------------------------------
    def _surfaces(self, r: int, state: float):
        """The functions of element ``r`` in ``state`` as (net indices, coefficients, offset, what),
        one list for every state that watches the same functions (a track-and-hold's values held)."""
        surfaces = self.specs[r][1].surfaces(state)
        key = (r, surfaces)
        if key not in self._lines:
            index = self.compiled.net_index
            self._lines[key] = [
                ([index(net) for net, _ in s.terms], [float(c) for _, c in s.terms], float(s.offset), s.what)
                for s in surfaces
            ]
        return self._lines[key]

    def _values(self, nets) -> np.ndarray:
        """Every member's switching functions in its present state, as they are, raveled
        (element, function, member)."""
        R, m = self.states.shape
        groups = []  # per element: (its functions, the members in states that watch them)
        for r in range(R):
            row = self.states[r]
            watching: dict[int, tuple] = {}
            for u in np.unique(row):
                lines = self._surfaces(r, float(u))
                watching.setdefault(id(lines), (lines, []))[1].append(u)
            groups.append([(lines, np.isin(row, states)) for lines, states in watching.values()])
        width = max((len(lines) for row in groups for lines, _ in row), default=0)
        self._width = width  # (the layout of what fire() is given)
        out = np.full((R, width, m), -1.0)
        for r, row in enumerate(groups):
            for lines, cols in row:
                for s, (index, coef, offset, _) in enumerate(lines):
                    v = offset
                    for k, c in zip(index, coef):
                        v = v + c * nets[k]
                    out[r, s, cols] = np.broadcast_to(v, (m,))[cols]
        return out.reshape(-1)

    def restart(self, nets) -> None:
        """The solver starts afresh with the present states (``nets``: the nets there): a
        function that starts within round-off beyond zero (that of a state just entered
        where its own threshold lies, as a track-and-hold's) is watched from where it starts."""
        g = self._values(nets)
        self._offset = np.where((g > 0) & (g <= ROUND_OFF), g, 0.0)

    def events(self, nets) -> np.ndarray:
        """Every member's switching functions in its present state as watched, raveled
        (element, function, member); each fires as it rises through zero."""
        g = self._values(nets)
        offset = self._offset
        return g - offset if np.shape(offset) == g.shape else g

    def _named(self, nets, j: int) -> dict[str, float]:
        """Member ``j``'s nets by name (``nets[k]``: one value, or one per member)."""
        return {n: _member(nets[k], j) for k, n in enumerate(self.compiled.net_names)}

    def fire(self, t: float, which, nets=None) -> None:
        """The functions ``which`` (indices into :meth:`events`) rose through zero at ``t``
        (``nets``: the nets there, for the states that take a value off them)."""
        R, m = self.states.shape
        for flat in which:
            r, s, j = np.unravel_index(int(flat), (R, self._width, m))
            memory = self.specs[r][1]
            self.states[r, j] = float(memory.next(float(self.states[r, j]), int(s), lambda j=j: self._named(nets, j)))
        self.times.append(float(t))
        self.history.append(self.states.copy())
        self.lock_present()

    def settle(self, t: float, nets_of) -> None:
        """Functions already beyond zero after a change (another state or switch
        changed over upstream) fire at once, until none is (``nets_of()``: the nets now)."""
        for _ in range(self.states.size + 1):
            nets = nets_of()
            g = self._values(nets)
            beyond = np.nonzero(g > ROUND_OFF)[0]
            if not beyond.size:
                return
            self.fire(t, beyond, nets)

    def what(self, flat: int) -> str:
        """What function ``flat`` of :meth:`events` does where it crosses."""
        R, m = self.states.shape
        r, s, j = np.unravel_index(int(flat), (R, self._width, m))
        return self._surfaces(r, float(self.states[r, j]))[s][3]

    def owner(self, flat: int) -> str:
        """The designator of the element function ``flat`` of :meth:`events` belongs to."""
        R, m = self.states.shape
        return self.specs[int(np.unravel_index(int(flat), (R, self._width, m))[0])][0].designator


def _member(value, j: int) -> float:
    return float(value) if np.ndim(value) == 0 else float(np.ravel(value)[j] if np.size(value) > 1 else np.ravel(value)[0])


class MemberSwitching:
    """The solver loop's switching object for a sweep or an ensemble: every
    member's elements with memory (comparators and limiters stay free in a batch)."""

    def __init__(self, compiled, members: int):
        self.memories = Memories(compiled, members, batch=True)
        self.n = compiled.n_states
        self._nets = compiled.batch.nets

    def __bool__(self) -> bool:
        return bool(self.memories)

    def nets(self, t: float, y: np.ndarray):
        return self._nets(t, np.asarray(y, dtype=float).reshape(self.n, -1))

    def start(self, t: float, y: np.ndarray) -> None:
        """The end of IC: every member's states from its nets."""
        self.memories.begin(self.nets(t, y))

    # -- what the solver loop asks (analogsim.runtime.integrate) ------------------------------
    def begin(self, t: float, y: np.ndarray, span: float) -> None:
        self.memories.lock_present()
        self.memories.settle(t, lambda: self.nets(t, y))
        self.memories.restart(self.nets(t, y))

    def positions(self):
        return self.memories.states.copy()

    def events(self, t: float, y: np.ndarray) -> np.ndarray:
        return self.memories.events(self.nets(t, y))

    def first_crossing(self, g, g_new, dense, t_old: float, t: float) -> float | None:
        active = np.nonzero((g <= 0) & (g_new >= 0))[0]
        if not active.size:
            return None
        roots = np.array([crossing(lambda tt, j=j: float(self.events(tt, dense(tt))[j]), t_old, t) for j in active])
        te = float(roots.min())
        self._fired = (te, active[roots - te <= SAME_INSTANT * max(1.0, abs(te))])
        return te

    def change(self, t: float, y: np.ndarray) -> None:
        te, which = self._fired
        self.memories.fire(te, which, self.nets(te, y))
        self.memories.settle(te, lambda: self.nets(te, y))
        self.memories.restart(self.nets(te, y))

    def free(self) -> None:
        pass
