"""Crossings drawn as the period drew them: the horizontal wire hops over the vertical one,
so that a crossing is never taken for a junction (which has its dot)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["HOP", "crossings", "hopped"]

#: The radius of a hop (diagram units: 2.5 pt).
HOP = 0.07
_EPS = 1e-6
_STEPS = 8


def crossings(wires) -> dict[tuple[int, int], list[float]]:
    """(wire, segment) -> the x of each vertical wire of another net that the
    horizontal segment crosses (inside both)."""
    hs, vs = [], []
    for i, w in enumerate(wires):
        for j, ((x0, y0), (x1, y1)) in enumerate(zip(w.points, w.points[1:])):
            if abs(y1 - y0) < _EPS and abs(x1 - x0) > _EPS:
                hs.append((i, j, w.net, y0, min(x0, x1), max(x0, x1)))
            elif abs(x1 - x0) < _EPS and abs(y1 - y0) > _EPS:
                vs.append((w.net, x0, min(y0, y1), max(y0, y1)))
    out: dict[tuple[int, int], list[float]] = {}
    if not hs or not vs:
        return out
    vx = np.array([v[1] for v in vs])
    vlo, vhi = np.array([v[2] for v in vs]), np.array([v[3] for v in vs])
    vnet = [v[0] for v in vs]
    for i, j, net, y, lo, hi in hs:
        hit = (lo + _EPS < vx) & (vx < hi - _EPS) & (vlo + _EPS < y) & (y < vhi - _EPS)
        xs = sorted({round(float(vx[k]), 9) for k in np.nonzero(hit)[0] if vnet[k] != net})
        if xs:
            out[(i, j)] = xs
    return out


def hopped(points, hops: dict[int, list[float]]) -> tuple[list[float], list[float]]:
    """The polyline ``points`` with a hop over each x of ``hops[segment]``."""
    xs, ys = [points[0][0]], [points[0][1]]
    for j, ((x0, y0), (x1, y1)) in enumerate(zip(points, points[1:])):
        way = 1.0 if x1 >= x0 else -1.0
        for cx in sorted(hops.get(j, ()), key=lambda x: way * x):
            for s in range(_STEPS + 1):  # a half circle over the crossing, from the near side
                a = math.pi * s / _STEPS
                xs.append(cx - way * HOP * math.cos(a))
                ys.append(y0 + HOP * math.sin(a))
        xs.append(x1)
        ys.append(y1)
    return xs, ys
