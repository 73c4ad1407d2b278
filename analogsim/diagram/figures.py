"""Figures of a drawing, computed from its geometry (``analogsim draw --stats``).

The geometry is what :func:`analogsim.diagram.geometry.geometry` writes: the
sheet, the element boxes, the wires (one orthogonal polyline of one net
each) and the junctions, in points of the output sheet.  The figures say how
well a reader can follow the wires:

* **crossings**: points where a segment of one net properly crosses a segment
  of another (each point counted once per pair of nets);
* **near-parallel runs**: two segments of different nets, both horizontal or
  both vertical, closer than :data:`NEAR` and overlapping by more than
  :data:`OVERLAP` (a net's collinear pieces are first joined into one);
* **touches**: points where the end of a segment of one net lies on a wire
  of another, which reads as a junction;
* **through boxes**: a net's wire through the inside of an element's box
  (or a recorder pen's) that it does not connect to, each pair counted once;
* **bends**: corners of the wires;
* **length**: the total length of the wires over the sheet's diagonal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Figures", "figures", "segments", "NEAR", "OVERLAP"]

#: Segments of two nets closer than this (points) run together for a reader...
NEAR = 6.0
#: ... where they overlap by more than this (points).
OVERLAP = 10.0
_EPS = 1e-6
#: How far a wire must reach into a box to pass through it (points).
_INSIDE = 0.5


@dataclass(frozen=True)
class Figures:
    crossings: int
    near_parallel: int
    touches: int
    through_boxes: int
    bends: int
    length: float  # total wire length over the sheet's diagonal

    def rows(self) -> list[tuple[str, str]]:
        """(name, value) in the order ``draw --stats`` prints them."""
        return [
            ("crossings", str(self.crossings)),
            ("near-parallel runs", str(self.near_parallel)),
            ("touches", str(self.touches)),
            ("wires through boxes", str(self.through_boxes)),
            ("bends", str(self.bends)),
            ("wire length / diagonal", f"{self.length:.2f}"),
        ]

    def to_text(self) -> str:
        width = max(len(name) for name, _ in self.rows())
        return "\n".join(f"{name:<{width}}  {value}" for name, value in self.rows())


def segments(geometry: dict) -> list[tuple[str, float, float, float, float]]:
    """Every wire segment of the geometry: (net, x0, y0, x1, y1), zero-length ones left out."""
    out = []
    for wire in geometry["wires"]:
        pts = wire["points"]
        for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
            if abs(x1 - x0) > _EPS or abs(y1 - y0) > _EPS:
                out.append((wire["net"], float(x0), float(y0), float(x1), float(y1)))
    return out


def _split(segs) -> tuple[dict, dict]:
    """Horizontal and vertical segments as arrays: net index, the fixed coordinate, lo, hi."""
    nets = sorted({s[0] for s in segs})
    index = {n: i for i, n in enumerate(nets)}
    h, v = [], []
    for net, x0, y0, x1, y1 in segs:
        if abs(y1 - y0) <= _EPS:
            h.append((index[net], y0, min(x0, x1), max(x0, x1)))
        elif abs(x1 - x0) <= _EPS:
            v.append((index[net], x0, min(y0, y1), max(y0, y1)))
        else:
            raise ValueError(f"wire of {net}: ({x0}, {y0})-({x1}, {y1}) is not horizontal or vertical")

    def arrays(rows):
        a = np.array(rows, dtype=float).reshape(-1, 4)
        return {"net": a[:, 0].astype(int), "at": a[:, 1], "lo": a[:, 2], "hi": a[:, 3]}

    return arrays(h), arrays(v)


def _merged(side: dict) -> dict:
    """A net's collinear pieces that touch or overlap, joined into one."""
    rows = sorted(zip(side["net"], np.round(side["at"], 6), side["lo"], side["hi"]))
    out: list[list] = []
    for net, at, lo, hi in rows:
        if out and out[-1][0] == net and out[-1][1] == at and lo <= out[-1][3] + _EPS:
            out[-1][3] = max(out[-1][3], hi)
        else:
            out.append([net, at, lo, hi])
    a = np.array(out, dtype=float).reshape(-1, 4)
    return {"net": a[:, 0].astype(int), "at": a[:, 1], "lo": a[:, 2], "hi": a[:, 3]}


def _crossings(h: dict, v: dict) -> int:
    if not len(h["net"]) or not len(v["net"]):
        return 0
    hy, hx0, hx1 = h["at"][:, None], h["lo"][:, None], h["hi"][:, None]
    vx, vy0, vy1 = v["at"][None, :], v["lo"][None, :], v["hi"][None, :]
    hit = (hx0 + _EPS < vx) & (vx < hx1 - _EPS) & (vy0 + _EPS < hy) & (hy < vy1 - _EPS)
    hit &= h["net"][:, None] != v["net"][None, :]
    i, j = np.nonzero(hit)
    points = {
        (min(h["net"][a], v["net"][b]), max(h["net"][a], v["net"][b]), round(float(v["at"][b]), 4), round(float(h["at"][a]), 4))
        for a, b in zip(i, j)
    }
    return len(points)


def _near_parallel(side: dict) -> int:
    if len(side["net"]) < 2:
        return 0
    at, lo, hi, net = side["at"], side["lo"], side["hi"], side["net"]
    close = np.abs(at[:, None] - at[None, :]) < NEAR - _EPS
    overlap = np.minimum(hi[:, None], hi[None, :]) - np.maximum(lo[:, None], lo[None, :]) > OVERLAP + _EPS
    pair = close & overlap & (net[:, None] != net[None, :])
    return int(np.count_nonzero(np.triu(pair, 1)))


def _touches(h: dict, v: dict) -> int:
    """Ends of one net's (joined) segments lying on another net's wire."""
    ends = {(int(n), round(float(lo), 4), round(float(at), 4)) for n, at, lo in zip(h["net"], h["at"], h["lo"])}
    ends |= {(int(n), round(float(hi), 4), round(float(at), 4)) for n, at, hi in zip(h["net"], h["at"], h["hi"])}
    ends |= {(int(n), round(float(at), 4), round(float(lo), 4)) for n, at, lo in zip(v["net"], v["at"], v["lo"])}
    ends |= {(int(n), round(float(at), 4), round(float(hi), 4)) for n, at, hi in zip(v["net"], v["at"], v["hi"])}
    if not ends:
        return 0
    keys = sorted(ends)
    en = np.array([k[0] for k in keys])
    ex = np.array([k[1] for k in keys], dtype=float)[:, None]
    ey = np.array([k[2] for k in keys], dtype=float)[:, None]
    found = np.zeros(len(keys), dtype=bool)
    for side, along, across in ((h, ex, ey), (v, ey, ex)):
        if not len(side["net"]):
            continue
        on = np.abs(across - side["at"][None, :]) <= 1e-3
        on &= (side["lo"][None, :] - 1e-3 <= along) & (along <= side["hi"][None, :] + 1e-3)
        on &= en[:, None] != side["net"][None, :]
        found |= on.any(axis=1)
    return len({k[1:] for k, hit in zip(keys, found) if hit})


def _through_boxes(geometry: dict, segs) -> int:
    boxes = [(e["box"], set(e.get("nets", ()))) for e in geometry["elements"]]
    boxes += [(p["box"], {p["net"]}) for p in geometry.get("pens", ())]
    if not boxes or not segs:
        return 0
    b = np.array([bx for bx, _ in boxes], dtype=float)
    bx0, by0 = np.minimum(b[:, 0], b[:, 2]) + _INSIDE, np.minimum(b[:, 1], b[:, 3]) + _INSIDE
    bx1, by1 = np.maximum(b[:, 0], b[:, 2]) - _INSIDE, np.maximum(b[:, 1], b[:, 3]) - _INSIDE
    s = np.array([seg[1:] for seg in segs], dtype=float)
    sx0, sx1 = np.minimum(s[:, 0], s[:, 2])[:, None], np.maximum(s[:, 0], s[:, 2])[:, None]
    sy0, sy1 = np.minimum(s[:, 1], s[:, 3])[:, None], np.maximum(s[:, 1], s[:, 3])[:, None]
    hit = (sx0 < bx1[None, :]) & (sx1 > bx0[None, :]) & (sy0 < by1[None, :]) & (sy1 > by0[None, :])
    pairs = {(segs[i][0], j) for i, j in zip(*np.nonzero(hit)) if segs[i][0] not in boxes[j][1]}
    return len(pairs)


def _bends(h: dict, v: dict) -> int:
    """Corners: an end of a net's (joined) horizontal segment on an end of its vertical one."""
    def ends(side, flip):
        out = set()
        for n, at, lo, hi in zip(side["net"], side["at"], side["lo"], side["hi"]):
            for t in (lo, hi):
                p = (round(float(t), 4), round(float(at), 4))
                out.add((int(n), *(p[::-1] if flip else p)))
        return out

    return len(ends(h, False) & ends(v, True))


def figures(geometry: dict) -> Figures:
    """The figures of a drawing (see the module's doc) from its geometry."""
    segs = segments(geometry)
    h, v = _split(segs)
    mh, mv = _merged(h), _merged(v)
    width, height = geometry["sheet"]
    length = sum(abs(x1 - x0) + abs(y1 - y0) for _, x0, y0, x1, y1 in segs)
    return Figures(
        crossings=_crossings(mh, mv),
        near_parallel=_near_parallel(mh) + _near_parallel(mv),
        touches=_touches(mh, mv),
        through_boxes=_through_boxes(geometry, segs),
        bends=_bends(mh, mv),
        length=length / math.hypot(width, height),
    )
