"""Sizes of a computer diagram, in diagram units (half an inch, 36 points), and its patch cords."""

from __future__ import annotations

from typing import NamedTuple

from ..elements import ELEMENTS
from ..netlist.ir import Board

__all__ = ["Conn", "connections", "label_width"]

#: Paper per diagram unit (inches).
UNIT_INCHES = 0.5
#: Text sizes (points), and the width of a character of DejaVu Sans in ems.
BIG_PT, SMALL_PT, TITLE_PT = 7.0, 5.5, 9.0
EM = 0.6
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
TITLE = 0.8
#: A recorder pen hangs this far right of its net's output and this far down;
#: pens of one net stand this far apart; its chart box, and how far left of its hanger it starts.
PEN_DX = 0.3
PEN_DROP = 0.3
PEN_W = 1.0
PEN_BOX = (0.85, 0.3)
PEN_INSET = 0.1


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


def label_width(text: str, size: float = SMALL_PT) -> float:
    """The width of ``text`` at ``size`` points, in diagram units."""
    return len(text) * EM * size / 72.0 / UNIT_INCHES
