"""The items of a computer diagram's columns: elements, and the wires that pass a column."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from ..netlist.ir import Element

__all__ = ["Item", "Column", "channel_sides"]


@dataclass(eq=False)
class Item:
    """An element, or a net's wire passing through a column.  ``left`` and ``right``
    are its wires to the channels on either side: (net, depth below its axis)."""

    name: str
    col: int
    left: list[tuple[str, float]] = field(default_factory=list)
    right: list[tuple[str, float]] = field(default_factory=list)
    up: float = 0.0  # room above its axis, and below
    down: float = 0.0
    element: Element | None = None
    net: str | None = None  # the net of a passing wire
    row: int | None = None  # the row a hint pins it to


Column = list[Item]


def channel_sides(layers: list[Column], k: int):
    """The wires of channel ``k`` (right of column ``k``): net -> [(item, depth)] on its
    left side (column ``k``) and on its right side (column ``k + 1``)."""
    left, right = defaultdict(list), defaultdict(list)
    if 0 <= k < len(layers):
        for item in layers[k]:
            for net, dy in item.right:
                left[net].append((item, dy))
    if 0 <= k + 1 < len(layers):
        for item in layers[k + 1]:
            for net, dy in item.left:
                right[net].append((item, dy))
    return left, right
