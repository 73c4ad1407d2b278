"""The layout of a computer diagram, computed from the board's graph: a layered
drawing in the manner of Sugiyama, Tagawa and Toda, with the period's conventions.

1. **Columns** follow the signal (:mod:`.layers`): the loops are opened where
   they enter the terms of a summing point, and the rest flows left to right,
   each pot in the column just before what it feeds, or, turned round, in the
   column of what it feeds when it reads a feedback wire.
2. **Order** within the columns (:mod:`.order`): elements and the wires that
   pass a column, ordered for few crossings.
3. **Heights** (:mod:`.place`): chains of elements on straight lines, wires
   passing columns straight through them, feedback returning above or below
   the chain it closes, every symbol with room for its writing.
4. **Wires** (:mod:`.route`): orthogonal, each net with its own lane in every
   channel between two columns, lanes 9 pt apart, no wire through a symbol;
   where no order of the lanes keeps two nets' wires apart, the placement is
   asked to part them.  A net that only drops into the next column (a turned
   pot into its amplifier) runs down beside the inputs instead (:func:`_gutters`).
5. **The tallest column** sets the drawing's height: an element may move out of
   it to the column beside it, if that makes a shorter drawing (:func:`_lighter`).

``# @place col=N row=M`` on an element line pins it (:mod:`.hints`): column N,
and row M of a grid of rows as high as the tallest symbol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..elements import ELEMENTS
from ..netlist.ir import Board, Element
from .hints import placement_hints
from .crossings import Wiring
from .hops import crossings as hop_points
from .items import Column, Item, channel_sides
from .labels import element_settings
from .layers import columns, shifts
from .metrics import BIG_PT, LANE, MARGIN, PAD, PEN_BOX, PEN_DROP, PEN_DX, PEN_GAP, PEN_INSET, SMALL_PT  # noqa: F401
from .metrics import SYMBOL_X, TITLE_LINE, TITLE_PT, TITLE_ROOM, UNIT_INCHES, connections, label_width, pen_width
from .order import columns_of, order
from .place import depths, gap, row_pitch
from .programme import Infeasible
from .route import lane_orders, lane_width, polylines
from .symbols import IC_HOOK, Shape, shape_of

__all__ = [
    "Placed", "Segment", "Wire", "Layout", "layout_board", "connections",
    "BIG_PT", "SMALL_PT", "TITLE_PT", "UNIT_INCHES", "MARGIN",
]

#: The narrowest column.
CELL_W = 1.4
_EPS = 1e-6
#: How many times the placement may be asked to part wires the lanes cannot keep apart.
_PARTINGS = 3
#: What a unit of vertical wire costs, in crossings, when the order is found, in the layouts
#: tried (0: crossings alone).
_RUNS = (0.0, 0.1, 0.3, 1.0, 3.0)
#: What a crossing weighs against wire, in diagonals of the sheet, when the layout kept is chosen
#: (a tenth: on the boards of 20-50 elements, about an inch of wire).
_CROSSING = 0.1
#: What a unit of vertical wire costs in the order of the layouts tried last, with an element
#: moved out of the tallest column (:func:`_lighter`).
_LIGHTER_RUN = 0.1


@dataclass
class Placed:
    element: Element
    col: int
    row: int
    shape: Shape
    x: float = 0.0  # the symbol's origin: the middle of its left edge
    y: float = 0.0
    right: float = 0.0  # the right edge of its column
    turned: bool = False  # drawn turned round: its inputs on the right, its output on the left

    @property
    def designator(self) -> str:
        return self.element.designator

    def box(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the symbol."""
        s = self.shape
        return (self.x, self.y - s.height / 2, self.x + s.width, self.y + s.height / 2)

    def out(self) -> tuple[float, float]:
        return (self._across(self.shape.output[0]), self.y + self.shape.output[1])

    def port(self, port) -> tuple[float, float]:
        dx, dy = self.shape.ic if port == "ic" else self.shape.inputs[port]
        return (self._across(dx), self.y + dy)

    def _across(self, dx: float) -> float:
        return self.x + (self.shape.width - dx if self.turned else dx)


@dataclass(frozen=True)
class Segment:
    net: str
    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True)
class Wire:
    """One orthogonal polyline of one net."""

    net: str
    points: tuple[tuple[float, float], ...]


@dataclass
class Layout:
    board: Board
    placed: dict[str, Placed]
    wires: list[Wire]
    dots: list[tuple[float, float]]
    width: float
    height: float
    columns: int
    rows: int
    pens: dict[str, tuple[float, float]] = field(default_factory=dict)  # channel -> the top of its pen
    title: list[str] = field(default_factory=list)  # the title's lines

    @property
    def segments(self) -> list[Segment]:
        """Every straight piece of every wire."""
        return [Segment(w.net, *p, *q) for w in self.wires for p, q in zip(w.points, w.points[1:])]

    def pen_box(self, name: str) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the chart box of the pen of channel ``name``."""
        x, y = self.pens[name]
        w, h = pen_width(name), PEN_BOX[1]
        return (x - PEN_INSET, y - h, x - PEN_INSET + w, y)


class _Sheet:
    """Where the columns, channels and lanes of a layout lie across the sheet."""

    def __init__(self, layers: list[Column], lanes: dict[int, dict[str, int]], pens: dict[str, list[str]]):
        ncols = len(layers)
        self.lane = lanes
        width = {k: lane_width(lanes[k]) + 2 * PAD if lanes.get(k) else 0.0 for k in range(-1, ncols)}
        width.update({k: max(width[k], 2 * PAD) for k in range(ncols - 1)})
        self.col_x, self.col_w, self.chan_x = {}, {}, {-1: MARGIN}
        x = MARGIN + width[-1]
        for c, column in enumerate(layers):
            self.col_x[c] = x
            need = [_cell_width(it, pens) for it in column if it.element is not None]
            self.col_w[c] = max([CELL_W, *need])
            x += self.col_w[c]
            self.chan_x[c] = x
            x += width[c]
        self.width = x + MARGIN

    def lane_x(self, k: int, net: str) -> float:
        return self.chan_x[k] + PAD + self.lane[k][net] * LANE


def _cell_width(item: Item, pens: dict[str, list[str]]) -> float:
    shape = shape_of(item.element)
    label = label_width(item.element.output, italic=True) + 0.15
    names = pens.get(item.name, [])
    room = PEN_DX + sum(pen_width(n) + PEN_GAP for n in names) - PEN_INSET if names else 0.0
    return SYMBOL_X + shape.width + max(label, room) + 0.1


def _title_lines(title: str, width: float) -> list[str]:
    """The title in lines that fit the sheet."""
    room, lines = width - 2 * MARGIN, []
    for word in title.split():
        if lines and label_width(f"{lines[-1]} {word}", TITLE_PT) <= room:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return lines


def layout_board(board: Board, title: str | None = None) -> Layout:
    """Place every element of ``board`` and route its wires (see the module's doc);
    ``title`` (default: the board's) is written over it, on as many lines as it needs.

    A few layouts are made: with the pots that read a feedback wire turned round or not,
    the order sifted for crossings alone or for shorter wires too (:data:`_RUNS`).  The
    columns and orders found differ enough that none is always the better.  Of those with
    no more crossings and no longer wires than the first (every element one way round,
    crossings alone), the one kept has the least wire over the sheet's diagonal, each
    crossing counted as :data:`_CROSSING` of it.  The tallest column sets the drawing's
    height; a few more layouts, their columns those of the one kept with an element moved
    out of the tallest column to the column beside it (:func:`_lighter`), replace it if
    one has no more crossings and less wire over the diagonal (the best of them, weighed
    in the same way)."""
    hints = placement_hints(board)
    conns = connections(board)
    # the columns of each way round, solved once for every layout drawn that way
    ways = {False: columns(board, conns, hints, False)}
    if any(ELEMENTS[el.kind].symbol.shape == "potentiometer" for el in board.elements):
        turned = columns(board, conns, hints, True)
        if turned[1]:  # (no pot turns: the same columns as the other way)
            ways[True] = turned
    first = _layout(board, title, hints, conns, ways[False], 0.0)
    cross, length = _figures(first)
    best, figures, kept = first, (cross, length), False
    least = length + _CROSSING * cross
    for turn, way in ways.items():
        for run in _RUNS:
            if not (turn or run):  # (the first)
                continue
            other = _layout(board, title, hints, conns, way, run)
            c, n = _figures(other)
            if c <= cross and n <= length and n + _CROSSING * c < least:
                best, figures, kept, least = other, (c, n), turn, n + _CROSSING * c
    # the tallest column sets the drawing's height: an element moved out of it may lower it
    cross, length = figures
    for lighter in _lighter(board, conns, hints, ways[kept]):
        other = _layout(board, title, hints, conns, lighter, _LIGHTER_RUN)
        c, n = _figures(other)
        if c <= cross and n < length and n + _CROSSING * c < least:
            best, least = other, n + _CROSSING * c
    return best


def _stack(column: Column) -> float:
    """The least height of a column: its items one above the other, as close as they may stand."""
    return column[0].up + sum(gap(a, b) for a, b in zip(column, column[1:])) + column[-1].down if column else 0.0


def _lighter(board: Board, conns, hints, way: tuple[dict[str, int], set[str]]) -> list[tuple[dict[str, int], set[str]]]:
    """The columns of ``way`` with one element of the tallest column moved to the column
    beside it (:func:`.layers.shifts`): every move that leaves the tallest column lowest,
    if that is lower than it was (the drawings they give differ, and none is always the
    better)."""
    col, turned = way
    texts = element_settings(board)
    stacks = [_stack(c) for c in columns_of(board, conns, col, texts, hints, turned)]
    tall = max(stacks, default=0.0)
    found: list[tuple[float, dict[str, int]]] = []
    for name, to in shifts(board, conns, hints, col, turned):
        if stacks[col[name]] < tall - _EPS:
            continue
        moved = {**col, name: to}
        found.append((max(_stack(c) for c in columns_of(board, conns, moved, texts, hints, turned)), moved))
    low = min((h for h, _ in found), default=tall)
    return [(moved, turned) for h, moved in found if h < tall - _EPS and h < low + _EPS]


def _figures(layout: Layout) -> tuple[int, float]:
    """The crossings of a layout's wires, and their length over the sheet's diagonal."""
    length = sum(abs(q[0] - p[0]) + abs(q[1] - p[1]) for w in layout.wires for p, q in zip(w.points, w.points[1:]))
    over = sum(len(xs) for xs in hop_points(layout.wires).values())
    return over, length / math.hypot(layout.width, layout.height)


def _layout(board: Board, title: str | None, hints, conns, way: tuple[dict[str, int], set[str]], run: float) -> Layout:
    """One layout of ``board`` in the columns ``way`` (:func:`.layers.columns`: each element's
    column and the pots turned round); ``run``, what a unit of vertical wire costs in the
    order (:func:`.order.order`)."""
    col, turned = way
    layers = columns_of(board, conns, col, element_settings(board), hints, turned)
    wiring = Wiring(layers)
    depth = order(layers, wiring, run)
    drivers = board.drivers()
    recorded: dict[str, list[str]] = {}
    for ch in board.channels:
        if ch.net in drivers:
            recorded.setdefault(drivers[ch.net].designator, []).append(ch.name)
    apart: list = []
    for attempt in range(_PARTINGS + 1):
        drops = _drops(layers, depth)
        gutter = _gutters(drops)
        lanes, clash = lane_orders(wiring, depth, gutter)
        if not clash or attempt == _PARTINGS:
            break
        more = [
            wiring.parting(k, (a, ya, 0), (b, yb, 1), depth) if ya <= yb else wiring.parting(k, (b, yb, 1), (a, ya, 0), depth)
            for k, a, ya, b, yb in clash
        ]
        try:
            depth = depths(layers, apart + more)
        except Infeasible:  # these ends cannot part as well as those parted before: keep the last lanes
            break
        apart += more
    drawn = _drawn(board, title, layers, depth, lanes, gutter, conns, recorded, turned)
    extra = _crossing_gutters(drops, gutter, drawn[2], drawn[0])
    if extra:  # drop these too, and draw the channels again without their lanes
        for k, nets in extra.items():
            gutter.setdefault(k, set()).update(nets)
        lanes, _ = lane_orders(wiring, depth, gutter)
        drawn = _drawn(board, title, layers, depth, lanes, gutter, conns, recorded, turned)
    sheet, placed, segments, pens, lines, top = drawn
    wires, dots = polylines(segments)
    bottom = max((depth[it] + it.down for column in layers for it in column), default=0.0)
    rows = max((p.row for p in placed.values()), default=0) + 1
    return Layout(
        board, placed, [Wire(n, tuple(pts)) for n, pts in wires], dots, sheet.width, top + bottom + MARGIN, len(layers), rows, pens, lines
    )


def _drawn(board, title, layers, depth, lanes, gutter, conns, recorded, turned):
    """The sheet, the placed elements, the wires' segments and the pens, the title's lines
    and the top of the drawing, for lanes and gutters found."""
    sheet = _Sheet(layers, lanes, recorded)
    lines = _title_lines(board.title if title is None else title, sheet.width)
    top = MARGIN + (TITLE_ROOM + TITLE_LINE * len(lines) if lines else 0.0)
    pitch = row_pitch(layers)
    placed: dict[str, Placed] = {}
    for c, column in enumerate(layers):
        for it in column:
            if it.element is not None:
                p = Placed(it.element, c, int(depth[it] // pitch), shape_of(it.element), turned=it.name in turned)
                # a turned pot keeps the room for its inputs' wires on its right, its writing on its left
                x = sheet.chan_x[c] - SYMBOL_X - p.shape.width if p.turned else sheet.col_x[c] + SYMBOL_X
                p.x, p.y, p.right = x, -(top + depth[it]), sheet.chan_x[c]
                placed[it.name] = p
    placed = {el.designator: placed[el.designator] for el in board.elements}
    segments, pens = _wires(layers, depth, sheet, placed, conns, recorded, top, gutter)
    return sheet, placed, segments, pens, lines, top


def _drops(layers: list[Column], depth: dict) -> dict[int, dict[str, list[tuple[str, float]]]]:
    """Channel -> the nets whose every end in it lies on its right, on items of the next
    column -> the ends of other nets' wires into that column between theirs, (net, depth)."""
    out: dict[int, dict[str, list[tuple[str, float]]]] = {}
    for c in range(len(layers)):
        left, _ = channel_sides(layers, c - 1)
        ends = [(net, depth[it] + dy) for it in layers[c] for net, dy in it.left]
        for net in sorted({net for net, _ in ends if net not in left}):
            ys = [y for n, y in ends if n == net]
            if len(ys) >= 2:
                lo, hi = min(ys), max(ys)
                out.setdefault(c - 1, {})[net] = sorted({(n, y) for n, y in ends if n != net and lo + _EPS < y < hi - _EPS})
    return out


def _gutters(drops: dict[int, dict[str, list[tuple[str, float]]]]) -> dict[int, set[str]]:
    """Channel -> the nets whose wire there runs down the room just left of the next
    column's symbols (its gutter), not in a lane of the channel.

    A net whose every end in a channel lies on its right, on items of the next column
    (a turned pot's output and the input of the amplifier it feeds; a wire that comes
    back round the foot of the column to an input), needs no lane: its wire can drop
    beside the inputs it feeds, if no other wire enters the column between its ends
    (it would cross it).  Its wire is then shorter, and crosses no lane of the channel.
    ``drops``: as :func:`_drops` finds them.  (:func:`_crossing_gutters` drops more, once
    the lanes are known.)"""
    out: dict[int, set[str]] = {}
    for k, nets in drops.items():
        for net, between in nets.items():
            if not between:
                out.setdefault(k, set()).add(net)
    return out


def _crossing_gutters(drops, gutter: dict[int, set[str]], segments, sheet: _Sheet) -> dict[int, set[str]]:
    """The nets that may drop down a gutter (see :func:`_gutters`) across other wires into
    the column, because their wire in the channel crosses at least as many: each such
    wire is then crossed once by the drop instead, and the wire is shorter.  A drop never
    meets the end of a wire in the gutter (that would read as a junction)."""
    out: dict[int, set[str]] = {}
    for k, nets in drops.items():
        x = sheet.col_x[k + 1] + SYMBOL_X / 2
        taken = set(gutter.get(k, ()))
        gains = []
        for net, between in nets.items():
            if net in taken or not between:
                continue
            crossed = _crossed_before(segments, net, x)
            if len(between) <= crossed:
                gains.append((len(between) - crossed, net, between))
        for _, net, between in sorted(gains):
            if not {n for n, _ in between} & taken and not any(net in {n for n, _ in nets[t]} for t in taken):
                taken.add(net)
                out.setdefault(k, set()).add(net)
    return out


def _crossed_before(segments, net: str, x: float) -> int:
    """How many times the wires of ``net`` cross another net's left of ``x``."""
    # every other net under one name: the crossings found are then all with ``net``'s wires
    wires = [Wire(n if n == net else "", (p, q)) for n, p, q in segments]
    return sum(cx < x - _EPS for xs in hop_points(wires).values() for cx in xs)


def _wires(layers, depth, sheet: _Sheet, placed, conns, recorded, top, gutter):
    """Every segment (net, p, q) of the layout; and the pens (channel -> top of the pen)."""
    segs = []
    fed = {c.net for c in conns}

    def lane_x(k: int, net: str) -> float:
        return sheet.col_x[k + 1] + SYMBOL_X / 2 if net in gutter.get(k, ()) else sheet.lane_x(k, net)

    for k in sorted(set(sheet.lane) | set(gutter)):
        left, right = channel_sides(layers, k)
        for net in sorted(set(sheet.lane.get(k, ())) | gutter.get(k, set())):
            ys = [-(top + depth[it] + dy) for it, dy in left.get(net, []) + right.get(net, [])]
            x = lane_x(k, net)
            segs.append((net, (x, min(ys)), (x, max(ys))))
    for c, column in enumerate(layers):
        for it in column:
            if it.element is None:
                y = -(top + depth[it])
                segs.append((it.net, (lane_x(c - 1, it.net), y), (lane_x(c, it.net), y)))
    for net, src, dst, port in conns:
        p = placed[dst]
        k = p.col if p.turned else p.col - 1
        if port == "ic":
            ix, iy = p.port("ic")
            hook = iy + IC_HOOK
            segs += [(net, (lane_x(k, net), hook), (ix, hook)), (net, (ix, hook), (ix, iy))]
        else:
            px, py = p.port(port)
            segs.append((net, (lane_x(k, net), py), (px, py)))
    pens = {}
    for p in placed.values():
        net = p.element.output
        ox, oy = p.out()
        end = [lane_x(p.col - p.turned, net)] if net in fed else []
        px = ox + PEN_DX
        for name in recorded.get(p.designator, []):
            pens[name] = (px, oy - PEN_DROP)
            segs.append((net, (px, oy), (px, oy - PEN_DROP)))
            end.append(px)
            px += pen_width(name) + PEN_GAP
        if end:
            segs.append((net, (ox, oy), (min(end) if p.turned else max(end), oy)))
    return segs, pens

