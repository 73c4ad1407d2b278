"""Coefficient models of the second-order filter ``y'' + a1 y' + a0 y = b1 x' + b0 x``.

The digital references of :mod:`analogsim.analysis.sysfun` and
:mod:`analogsim.analysis.variance` take a *model*: anything with
``coefficients(h) -> (a0, a1, b0, b1)``, ``b1_slope(h)``, ``corners`` (the
kinks, where the integrators restart) and ``pieces(h_from, h_to)`` (the
segments between corners, each with ``coefficients`` of its own).
:class:`FunctionModel` gives the coefficients as callables; the report's
interim wind model, piecewise linear through its table altitudes, is
:class:`analogsim.record.wind_model.WindModel`.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..errors import ProblemError

__all__ = ["FunctionModel", "span_points"]


class FunctionModel:
    """Coefficients given as callables of altitude (for smooth test problems).

    Parameters
    ----------
    a0, a1, b0, b1 : callable or float
        Coefficient functions of ``h`` (km); numbers are taken as constants.
    b1_slope : callable or float, optional
        db1/dh; needed only by the state-space realization
        (:func:`analogsim.analysis.variance.state_space`).  Defaults to 0
        when ``b1`` is a number.
    breakpoints : sequence of float, optional
        Altitudes where the coefficients have kinks; integrators restart there.
    """

    def __init__(self, a0, a1, b0, b1, b1_slope=None, breakpoints: Sequence[float] = ()):
        self._funcs = tuple(_as_callable(f) for f in (a0, a1, b0, b1))
        if b1_slope is None and not callable(b1):
            b1_slope = 0.0
        self._b1_slope = None if b1_slope is None else _as_callable(b1_slope)
        self._breaks = np.sort(np.asarray(breakpoints, dtype=float))

    def a0(self, h):
        """a0(h)."""
        return self._funcs[0](h)

    def a1(self, h):
        """a1(h)."""
        return self._funcs[1](h)

    def b0(self, h):
        """b0(h)."""
        return self._funcs[2](h)

    def b1(self, h):
        """b1(h)."""
        return self._funcs[3](h)

    def coefficients(self, h) -> tuple:
        """``(a0, a1, b0, b1)`` at ``h``."""
        return tuple(f(h) for f in self._funcs)

    def b1_slope(self, h):
        """db1/dh, as supplied."""
        if self._b1_slope is None:
            raise ProblemError("this FunctionModel has no b1_slope; pass b1_slope=...")
        return self._b1_slope(h)

    @property
    def corners(self) -> np.ndarray:
        """The declared kink altitudes."""
        return self._breaks.copy()

    def pieces(self, h_from: float, h_to: float) -> list[tuple[float, float, "FunctionModel"]]:
        """``(start, end, self)`` segments covering ``h_from → h_to``, split at breakpoints."""
        points = span_points(self._breaks, h_from, h_to)
        return [(float(a), float(b), self) for a, b in zip(points[:-1], points[1:])]


def span_points(breaks: np.ndarray, h_from: float, h_to: float) -> np.ndarray:
    """``h_from``, the breaks strictly between, ``h_to``: in the direction of travel."""
    lo, hi = min(h_from, h_to), max(h_from, h_to)
    points = np.concatenate([[lo], breaks[(breaks > lo) & (breaks < hi)], [hi]])
    return points if h_to >= h_from else points[::-1]


def _as_callable(f) -> Callable:
    """A callable of h; numbers become constants that broadcast like ``h``."""
    if callable(f):
        return f
    value = float(f)

    def constant(h):
        return np.full(np.shape(h), value) if np.ndim(h) else value

    return constant
