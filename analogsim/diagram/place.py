"""The heights of the items of a computer diagram, their order within each column given.

One linear programme: every item keeps its order and its room (its symbol and
writing, a clearance, a lane between two passing wires); the vertical wire of
each net in each channel is as short as it can be, and a wire from an output to
an input of the next column straight, the more so along a chain of elements
(each the only input of the next), the longest chain most; so chains come out
on one straight line, and a wire that passes columns runs straight through
them.  A hint's row pins its element; the drawing is as low as it can be.  The
programme's matrix is that of a network, so its answer is exact: wires meant to
be straight are.
"""

from __future__ import annotations

from .items import Column, Item, channel_sides
from .metrics import GAP, LANE, PASS
from .programme import Programme

__all__ = ["depths", "gap", "row_pitch", "PART"]

#: Weights: a channel's vertical wire of a net; one that carries a wire passing a column
#: on a side; the drawing's height; a hint's row; a wire from an output to the input of
#: the next column not straight, and to the only input (a chain).
_WIRE, _THROUGH, _HEIGHT, _PIN = 1.0, 2.0, 0.02, 50.0
_ALIGN, _CHAIN = 0.5, 4.0
#: How far apart two ends are set that would else run together (more than 6 pt).
PART = 0.22


def row_pitch(layers: list[Column]) -> float:
    """The height of a row of the grid hints name: the tallest element and its clearance."""
    return max((it.up + it.down + GAP for col in layers for it in col if it.element is not None), default=1.0)


def gap(a: Item, b: Item) -> float:
    if a.element is None and b.element is None:
        return LANE
    return a.down + b.up + (GAP if a.element is not None and b.element is not None else PASS)


def _chains(layers: list[Column]) -> dict[Item, int]:
    """How many elements follow each element in a chain (each the only input of the next,
    in the next column): the longer chain is the one drawn straight."""
    chain: dict[Item, int] = {}
    for c in range(len(layers) - 1, -1, -1):
        _, right = channel_sides(layers, c)
        for it in layers[c]:
            nxt = [b for net, _ in it.right for b, _ in right.get(net, ()) if b.element is not None and len(b.left) == 1]
            chain[it] = max((1 + chain.get(b, 0) for b in nxt), default=0)
    return chain


def depths(layers: list[Column], apart=()) -> dict[Item, float]:
    """Item -> the depth of its axis below the top of the drawing.  ``apart``: pairs of
    ends ((item, depth below its axis), (item, ...)) the first of which must stand at
    least :data:`PART` above the second (wires the lanes cannot keep apart)."""
    items = [it for col in layers for it in col]
    index = {it: i for i, it in enumerate(items)}
    lp = Programme([(0.0, None)] * len(items))
    height = lp.variable(_HEIGHT, 0.0)
    pitch = row_pitch(layers)
    chain = _chains(layers)
    for col in layers:
        for a, b in zip(col, col[1:]):
            lp.at_least([(index[b], 1.0), (index[a], -1.0)], gap(a, b))
        for it in col:
            lp.at_least([(index[it], 1.0)], it.up)
            lp.at_least([(height, 1.0), (index[it], -1.0)], it.down)
            if it.row is not None:
                target = (it.row + 0.5) * pitch
                e = lp.variable(_PIN, 0.0)
                lp.at_least([(e, 1.0), (index[it], -1.0)], -target)
                lp.at_least([(e, 1.0), (index[it], 1.0)], target)
    for k in range(-1, len(layers)):
        left, right = channel_sides(layers, k)
        for net in sorted(set(left) | set(right)):
            ends = left.get(net, []) + right.get(net, [])
            if len(ends) < 2:
                continue
            through = any(it.element is None for it, _ in ends)
            top, bottom = lp.variable(-(_THROUGH if through else _WIRE)), lp.variable(_THROUGH if through else _WIRE)
            for it, dy in ends:
                lp.at_least([(index[it], 1.0), (top, -1.0)], -dy)
                lp.at_least([(bottom, 1.0), (index[it], -1.0)], dy)
            for a, ady in left.get(net, ()):  # a straight wire from an output to an input
                for b, bdy in right.get(net, ()):
                    if a.element is None or b.element is None:
                        continue
                    e = lp.variable(_CHAIN * (1 + chain[b]) if len(b.left) == 1 else _ALIGN, 0.0)
                    lp.at_least([(e, 1.0), (index[a], 1.0), (index[b], -1.0)], bdy - ady)
                    lp.at_least([(e, 1.0), (index[a], -1.0), (index[b], 1.0)], ady - bdy)
    for (a, ady), (b, bdy) in apart:
        lp.at_least([(index[b], 1.0), (index[a], -1.0)], PART + ady - bdy)
    x = lp.solve()
    return {it: round(float(x[index[it]]), 6) for it in items}
