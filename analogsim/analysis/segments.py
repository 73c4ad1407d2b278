"""Segment-by-segment integration of linear ODEs with kinked coefficients.

The wind-model coefficients are piecewise linear, so every right-hand side
has a kink (and ``b1'`` a jump) at each table corner.  A high-order solver
stepping across a kink loses its order there; restarting at each corner keeps
every step inside one smooth piece.  The solvers of :mod:`sysfun` and
:mod:`variance` call it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ProblemError, RunError

__all__ = ["DEFAULT_ATOL", "SegmentedSolution", "integrate_pieces", "grid_with_corners"]

#: Default absolute tolerance: the wind problems' states are O(1e-4 .. 1).
DEFAULT_ATOL = 1e-15


@dataclass(frozen=True)
class SegmentedSolution:
    """Dense output over a chain of segments.

    ``segments`` holds ``(start, end, OdeSolution)`` in the order integrated.
    """

    segments: tuple
    y_end: np.ndarray

    def __call__(self, h) -> np.ndarray:
        """The state at ``h`` (scalar → shape (n,), array → shape (len(h), n))."""
        h_arr = np.atleast_1d(np.asarray(h, dtype=float))
        out = np.empty((h_arr.size, self.y_end.size), dtype=self.y_end.dtype)
        filled = np.zeros(h_arr.size, dtype=bool)
        for start, end, sol in self.segments:
            lo, hi = min(start, end), max(start, end)
            mask = ~filled & (h_arr >= lo) & (h_arr <= hi)
            if np.any(mask):
                out[mask] = sol(h_arr[mask]).T
                filled |= mask
        if not np.all(filled):
            bad = h_arr[~filled]
            raise ProblemError(f"altitude(s) {bad.tolist()} outside the integrated span")
        return out[0] if np.ndim(h) == 0 else out


def integrate_pieces(
    pieces: Sequence[tuple[float, float, object]],
    rhs_for: Callable[[object], Callable],
    y0,
    *,
    rtol: float = 1e-11,
    atol: float = DEFAULT_ATOL,
) -> SegmentedSolution:
    """Integrate ``y' = f_piece(h, y)`` through ``pieces``, restarting at each boundary.

    Parameters
    ----------
    pieces : sequence of (start, end, piece)
        Consecutive segments (``end`` of one is ``start`` of the next), in
        the direction of integration (backwards when ``end < start``).
    rhs_for : callable
        ``rhs_for(piece)`` returns the right-hand side ``f(h, y)`` valid on
        that segment.
    y0 : array_like
        State at the first segment's start.
    rtol, atol : float
        Tolerances for :func:`scipy.integrate.solve_ivp` (DOP853).

    Returns
    -------
    SegmentedSolution

    Raises
    ------
    RunError
        If the solver fails on a segment.
    """
    y = np.asarray(y0, dtype=float).copy()
    segments = []
    for start, end, piece in pieces:
        if end == start:
            continue
        sol = solve_ivp(
            rhs_for(piece), (start, end), y, method="DOP853",
            rtol=rtol, atol=atol, dense_output=True,
        )
        if not sol.success:
            raise RunError(f"integration failed on [{start:g}, {end:g}] km: {sol.message}")
        y = sol.y[:, -1].copy()
        segments.append((start, end, sol.sol))
    if not segments:
        # A zero-length span: the state is the initial state everywhere on it.
        h = pieces[0][0] if pieces else 0.0
        segments.append((h, h, lambda t, y=y: np.repeat(y[:, None], np.size(t), axis=1)))
    return SegmentedSolution(tuple(segments), y)


def grid_with_corners(model, lo: float, hi: float, points: int) -> np.ndarray:
    """``points`` even samples of ``[lo, hi]`` plus the model's corners inside (so kinks show)."""
    corners = np.asarray(getattr(model, "corners", ()), dtype=float)
    inside = corners[(corners > lo) & (corners < hi)]
    return np.unique(np.concatenate([np.linspace(lo, hi, points), inside]))
