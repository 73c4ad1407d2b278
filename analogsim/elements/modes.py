"""Switch positions and discrete states of the switching elements.

Relay comparators and feedback limiters make the right-hand side
non-smooth; an element with *memory* (a relay with hysteresis) has a
discrete state besides: which way it last switched, not a function of its
present inputs.  The generated code stays straight-line: each element is
one call of a helper that works on one state (Python comparisons, fast in
the scalar right-hand side) and on a batch of states (``numpy.where`` /
``numpy.clip``, element-wise).  The run stops the solver at every
switching instant (a crossing of one of the element's switching functions,
found by root finding on the step's dense output) and integrates between
them with the switch positions locked, so no step straddles a relay
change-over or a limiter corner (see :mod:`analogsim.runtime.switching`).

An element with memory declares, in its own module, a :class:`Memory`
(``ElementRule.memory``): its state at the end of IC, its switching
functions given its present state, and its state after one of them rose
through zero.  The runtime owns the states (one per member of a batch) and
sets them on the :class:`ModeLock` for the generated code to read
(:meth:`ModeLock.state`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

__all__ = ["ModeLock", "Surface", "Memory"]


@dataclass(frozen=True)
class Surface:
    """A switching function ``Σ coef·net + offset``: ``terms`` are (net, coef)."""

    terms: tuple[tuple[str, float], ...]
    offset: float
    what: str  # what happens where it crosses zero, for messages


@dataclass(frozen=True)
class Memory:
    """The discrete state of an element with memory (a number: e.g. +1 and -1 for
    a relay's two contacts, the value a track-and-hold holds).

    ``initial(nets)``: the state at the end of IC, from the nets there (net
    name -> value); ``surfaces(state)``: the switching functions watched in
    ``state``, each negative while the state holds; ``after(state, j)``: the
    state once ``surfaces(state)[j]`` rose through zero.  A state that takes
    a value off the nets where it changes (the input a track-and-hold
    catches) gives ``latch(state, j, nets)`` instead, the nets those at the
    switching instant."""

    initial: Callable[[Mapping[str, float]], float]
    surfaces: Callable[[float], tuple[Surface, ...]]
    after: Callable[[float, int], float] | None = None
    latch: Callable[[float, int, Mapping[str, float]], float] | None = None

    def next(self, state: float, j: int, nets: Callable[[], Mapping[str, float]]) -> float:
        """The state after ``surfaces(state)[j]`` rose through zero (``nets()``: the nets there)."""
        if self.latch is not None:
            return self.latch(state, j, nets())
        return self.after(state, j)


class ModeLock:
    """The switch positions and discrete states of a board's switching elements.

    Free (``modes is None``) each comparator and limiter decides from its
    input, as the hardware does.  While the solver integrates between two
    switching instants, :mod:`analogsim.runtime.switching` locks every
    position (``modes[k]`` for the element registered as ``k``: a
    comparator's sign of x, a limiter's -2 held at lo, 0 linear, +2 held at
    hi), so that no stage of a step evaluates the right-hand side of the other
    side of a switch.  Arrays (a batch of states, a recorded trajectory) are
    always free.

    ``states`` holds what the runtime sets for the elements with memory
    (``remember``): row ``k`` one number (one state), or an array (a state per
    sample or per member) that broadcasts with the element's inputs.
    """

    def __init__(self):
        self.index: dict[str, int] = {}
        self.modes = None
        self.memory: dict[str, int] = {}
        self.states = None

    def register(self, designator: str) -> int:
        return self.index.setdefault(designator, len(self.index))

    def remember(self, designator: str) -> int:
        """The slot of an element with memory in ``states``."""
        return self.memory.setdefault(designator, len(self.memory))

    def state(self, k: int):
        """The discrete state of the element with memory ``k`` (None outside a run)."""
        return None if self.states is None else self.states[k]

    def switch(self, x, a, b, k):
        """The relay's change-over contact: ``a`` while ``x > 0``, else ``b``."""
        if isinstance(x, float):
            if self.modes is not None:
                return a if self.modes[k] > 0 else b
            return a if x > 0 else b
        return np.where(np.asarray(x) > 0, a, b)

    def limit(self, v, lo, hi, k):
        """``v`` held between ``lo`` and ``hi`` (biased diodes in the feedback path)."""
        if isinstance(v, float):
            if self.modes is not None:
                m = self.modes[k]
                return lo if m < 0 else (hi if m > 0 else v)
            return lo if v < lo else (hi if v > hi else v)
        return np.clip(v, lo, hi)
