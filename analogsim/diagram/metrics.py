"""Sizes of a computer diagram, in diagram units (half an inch, 36 points), and its patch cords."""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

from ..elements import ELEMENTS
from ..netlist.ir import Board

__all__ = ["Conn", "connections", "label_width", "pen_width"]

#: Paper per diagram unit (inches).
UNIT_INCHES = 0.5
#: Text sizes (points).
BIG_PT, SMALL_PT, TITLE_PT = 7.0, 5.5, 9.0
#: Distance between two wires side by side (9 pt: apart enough to follow each).
LANE = 0.25
#: A channel's clearance from the symbols on either side.
PAD = 0.25
#: Room left of a symbol for the wires coming into its inputs.
SYMBOL_X = 0.35
#: Clearance between two symbols of one column (their writing included);
#: between a wire passing through a column and a symbol.
GAP = 0.2
PASS = 0.22
MARGIN = 0.5
#: A recorder pen hangs this far right of its net's output and this far down; its chart
#: box (at the least, and as wide as its channel's name needs), how far left of its hanger
#: the box starts, where the name starts, and the room between two pens of one net.
PEN_DX = 0.3
PEN_DROP = 0.3
PEN_BOX = (0.85, 0.3)
PEN_INSET = 0.1
PEN_TEXT = 0.2
PEN_GAP = 0.15
#: The line height of the title, and the room around it.
TITLE_LINE = 0.3
TITLE_ROOM = 0.35


class Conn(NamedTuple):
    """A patch cord: ``net`` from the output of ``source`` to ``port`` of ``reader``
    (an input's index, or "ic")."""

    net: str
    source: str
    reader: str
    port: object


def connections(board: Board) -> list[Conn]:
    """Every patch cord of ``board``, in the order of its element lines."""
    drivers = board.drivers()
    out = []
    for el in board.elements:
        for i, inp in enumerate(el.inputs):
            if inp.net in drivers:
                out.append(Conn(inp.net, drivers[inp.net].designator, el.designator, i))
        ic = el.param("ic")
        if ELEMENTS[el.kind].integrates and ic in drivers:
            out.append(Conn(ic, drivers[ic].designator, el.designator, "ic"))
    return out


@lru_cache(maxsize=4096)
def label_width(text: str, size: float = SMALL_PT, italic: bool = False) -> float:
    """The width of ``text`` set in DejaVu Sans at ``size`` points, in diagram units."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    font = FontProperties(family="DejaVu Sans", style="italic" if italic else "normal", size=size)
    width = text_to_path.get_text_width_height_descent(text, font, ismath=False)[0] if text.strip() else 0.0
    return width / 72.0 / UNIT_INCHES


def pen_width(name: str) -> float:
    """The width of the chart box of the pen of channel ``name``."""
    return max(PEN_BOX[0], PEN_INSET + PEN_TEXT + label_width(name, SMALL_PT * 0.9) + 0.08)
