"""Maxima from digital peaks: one machine unit stands for a round number.

A variable's maximum is its peak on an exact digital run times a margin,
rounded up to 1, 2, 2.5 or 5 × 10ⁿ, so that a scale factor reads easily on
a scaling table and the run has headroom.  The scaler, the adjoint's
estimate runs and the system-function boards all choose their maxima so.
"""

from __future__ import annotations

import math

__all__ = ["MARGIN", "nice_ceiling", "nice_floor"]

#: Margin on maxima taken from an estimate run (stated in every such warning).
MARGIN = 1.25

_NICE = (1.0, 2.0, 2.5, 5.0, 10.0)


def nice_ceiling(x: float) -> float:
    """The smallest of 1, 2, 2.5, 5 × 10ⁿ that is ≥ x."""
    if x <= 0:
        return 1.0
    e = math.floor(math.log10(x))
    for m in _NICE:
        v = m * 10.0**e
        if v >= x * (1 - 1e-12):
            return float(f"{v:.12g}")
    return 10.0 ** (e + 1)


def nice_floor(x: float) -> float:
    """The largest of 1, 2, 2.5, 5 × 10ⁿ that is ≤ x."""
    e = math.floor(math.log10(x))
    for m in reversed(_NICE):
        v = m * 10.0**e
        if v <= x * (1 + 1e-12):
            return float(f"{v:.12g}")
    return 10.0 ** (e - 1)
