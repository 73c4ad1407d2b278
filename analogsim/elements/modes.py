"""Switch positions of the switching elements (relay comparators, feedback limiters).

Both make the right-hand side non-smooth.  The generated code stays
straight-line: each element is one call of a helper that works on one
state (Python comparisons, fast in the scalar right-hand side) and on a
batch of states (``numpy.where`` / ``numpy.clip``, element-wise).  The run
stops the solver at every switching instant (a solver event on the
element's switching function) and integrates between them with the switch
positions locked, so no step straddles a relay change-over or a limiter
corner (see :mod:`analogsim.runtime.switching`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ModeLock"]


class ModeLock:
    """The switch positions of a board's comparators and limiters.

    Free (``modes is None``) each element decides from its input, as the
    hardware does.  While the solver integrates between two switching
    instants, :mod:`analogsim.runtime.switching` locks every position (``modes[k]``
    for the element registered as ``k``: a comparator's sign of x, a
    limiter's -2 held at lo, 0 linear, +2 held at hi), so that no stage of a
    step evaluates the right-hand side of the other side of a switch.
    Arrays (a batch of states, a recorded trajectory) are always free.
    """

    def __init__(self):
        self.index: dict[str, int] = {}
        self.modes = None

    def register(self, designator: str) -> int:
        return self.index.setdefault(designator, len(self.index))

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

