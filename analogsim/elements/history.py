"""The pasts of the transport delays' inputs: what the runtime records of a run,
and what the generated code of a delay reads.

A delay's output is its input ``tau`` seconds ago.  The runtime hands the
board's :class:`Histories` the dense output of every accepted solver step
(:meth:`Histories.record`); a delay's code asks for its input at ``t - tau``,
which is the input net evaluated on the recorded states there (and so, for a
delay fed by another delay, on that one's past in turn).  Before ``tau`` of
OP have passed, the output is the input's value at the end of IC
(:meth:`Histories.begin`): the line was charged to it in IC.  Outside a run
(IC mode, a net evaluated on its own) the output is the input itself.

The run's solver stops at every multiple of ``tau`` from the start of OP
(:meth:`Histories.corners`): there the delayed input's own start, and every
corner it had, comes out again, so no step straddles one, and a step never
reaches past the stretch whose past is recorded.
"""

from __future__ import annotations

from bisect import bisect_left

import numpy as np

__all__ = ["Histories"]


class Histories:
    """The recorded pasts of a compiled board's delays (one line each)."""

    def __init__(self):
        self.lines: list[tuple[str, float]] = []  # (input net, delay)
        self.start: float | None = None  # None: no run under way (the output is the input)
        self._nets = self._trajectory = None
        self._index: list[int] = []
        self._held: list[float] = []
        self._steps: list = []  # (t_old, t, dense) of every accepted step, in time order
        self._ends: list[float] = []

    def __bool__(self) -> bool:
        return bool(self.lines)

    def line(self, net: str, tau: float) -> int:
        """A new line fed by ``net``, ``tau`` seconds long: its index for the code."""
        self.lines.append((net, float(tau)))
        return len(self.lines) - 1

    # -- what the runtime does ------------------------------------------------------------------
    def attach(self, nets, index, trajectory=None) -> None:
        """``nets(t, x)``: every net for one state; ``index(net)``: a net's place in them;
        ``trajectory(t, x)``: every net at many instants (``x`` of shape (n, instants))."""
        self._nets = nets
        self._trajectory = trajectory or nets
        self._index = [index(net) for net, _ in self.lines]

    def begin(self, t: float, x: np.ndarray) -> None:
        """The end of IC at ``t``: every line holds its input's value there; no past is recorded."""
        self.start = None
        values = self._nets(t, x)
        self._held = [float(values[k]) for k in self._index]
        self._steps, self._ends = [], []
        self.start = float(t)

    def record(self, t_old: float, t: float, dense) -> None:
        """An accepted step from ``t_old`` to ``t`` and its dense output."""
        if self._ends and t_old < self._ends[-1]:  # a stretch solved again (after a failed solve)
            keep = bisect_left(self._ends, t_old)
            del self._steps[keep:], self._ends[keep:]
        self._steps.append((float(t_old), float(t), dense))
        self._ends.append(float(t))

    def corners(self, t0: float, t1: float) -> list[float]:
        """The multiples of each delay from the start of OP inside ``(t0, t1)``."""
        start = self.start or 0.0
        out = []
        for _, tau in self.lines:
            k = np.arange(np.floor((t0 - start) / tau) + 1, np.ceil((t1 - start) / tau) + 1)
            out += [float(t) for t in start + k * tau if t0 < t < t1]
        return out

    # -- what the code reads ------------------------------------------------------------------------
    def value(self, j: int, t, now):
        """Line ``j``'s output at ``t`` (``now``: its input at ``t``, what it gives outside a run)."""
        if self.start is None:
            return now
        if np.ndim(t) == 0:
            return self._at(j, float(t) - self.lines[j][1])
        times = np.asarray(t, dtype=float) - self.lines[j][1]
        return self._many(j, times.ravel()).reshape(times.shape)

    def _at(self, j: int, s: float) -> float:
        """Line ``j``'s input at the past instant ``s``."""
        if s <= self.start or not self._steps:
            return self._held[j]
        i = min(bisect_left(self._ends, s), len(self._steps) - 1)
        t_old, t_new, dense = self._steps[i]
        s = min(max(s, t_old), t_new)  # (beyond the last step: HOLD, the state held)
        return float(self._nets(s, dense(s))[self._index[j]])

    def _many(self, j: int, s: np.ndarray) -> np.ndarray:
        """:meth:`_at` at many past instants ``s`` (1-D): the instants of one step are
        evaluated together, on its dense output (a record's samples, a lamp's nodes: the
        nets once a step, not once an instant)."""
        out = np.full(s.size, self._held[j])
        past = s > self.start
        if not self._steps or not past.any():
            return out
        step = np.minimum(np.searchsorted(self._ends, s, side="left"), len(self._steps) - 1)
        k = self._index[j]
        for i in np.unique(step[past]):
            mine = past & (step == i)
            t_old, t_new, dense = self._steps[int(i)]
            tt = np.clip(s[mine], t_old, t_new)  # (beyond the last step: HOLD, the state held)
            out[mine] = np.broadcast_to(np.asarray(self._trajectory(tt, dense(tt))[k], dtype=float), tt.shape)
        return out
