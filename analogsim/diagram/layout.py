"""The layout of a computer diagram, computed from the board's graph.

1. **Graph.** One node per element, an edge from the element that drives a
   net to every element that reads it (inputs and IC terminals).
2. **Loops.** The loops of an analog set-up close at summing points (an
   amplifier adding two or more inputs, where the terms of an equation
   meet); the period's diagrams start a row there and bring the terms back
   to it.  So the edges into a summing point that lie on a loop are taken as
   feedback; what is left is ordered by the greedy method of Eades, Lin and
   Smyth (sources first, sinks last, otherwise the element with the most
   inputs, an amplifier before a pot, then the order of the board's lines).
3. **Columns** are the longest-path levels of that order, the flow of the
   signal; pots and references then move to the column just before the
   element they feed, as the period drew them.
4. **Rows.** Left to right an element takes the row of what feeds it from
   the column before, right to left a pot takes the row of the amplifier it
   feeds; where two want one row, the one that continues a chain from the
   column before, then the one that starts the longer chain, wins it.  So
   integrator chains come out straight.
5. **Wires** are orthogonal: every output leaves to the channel on the right
   of its column, every input comes in from the channel on the left of its
   column; a wire that has further to go (feedback included) runs along the
   gap between two rows.  Each net has its own vertical lane in a channel
   and its own horizontal lane in a gap, so different nets cross but never
   run together, and no wire passes under a symbol.

``# @place col=N row=M`` on an element line pins it (:mod:`.hints`).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..elements import ELEMENTS
from ..netlist.ir import Board, Element
from .hints import Hint, placement_hints
from .symbols import Shape, shape_of

__all__ = ["Placed", "Segment", "Wire", "Layout", "layout_board", "connections", "BIG_PT", "SMALL_PT", "TITLE_PT", "UNIT_INCHES", "EM", "MARGIN"]

CELL_W = 1.8  # the narrowest column: symbol, output stub, net label
CELL_H = 1.6  # the lowest row: symbol, its settings above and below
SYMBOL_X = 0.4  # the symbol's left edge within its cell
ABOVE = BELOW = 0.45  # room above and below a symbol for its settings, pens
#: Text sizes (points), paper per diagram unit (inches), and the width of a
#: character of DejaVu Sans in ems: what the layout needs to make labels fit.
BIG_PT, SMALL_PT, TITLE_PT = 7.0, 5.5, 9.0
UNIT_INCHES = 0.5
EM = 0.6
LANE = 0.16  # distance between two wires in a channel or gap
PAD = 0.2  # a channel's or gap's clearance each side
MARGIN = 0.5
TITLE = 0.8
#: A net shown by a recorder channel gets its pen below the output wire, this far right
#: of the output, hung this far down; pens of one net stand this far apart.
PEN_DX = 0.3
PEN_DROP = 0.3
PEN_W = 1.0
#: A pen's chart box: its size, and how far left of its hanger it starts.
PEN_BOX = (0.85, 0.3)
PEN_INSET = 0.1


@dataclass
class Placed:
    element: Element
    col: int
    row: int
    shape: Shape
    x: float = 0.0  # the symbol's origin: the middle of its left edge
    y: float = 0.0
    right: float = 0.0  # the right edge of its cell

    @property
    def designator(self) -> str:
        return self.element.designator

    def box(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the symbol."""
        s = self.shape
        return (self.x, self.y - s.height / 2, self.x + s.width, self.y + s.height / 2)

    def out(self) -> tuple[float, float]:
        return (self.x + self.shape.output[0], self.y + self.shape.output[1])

    def port(self, port) -> tuple[float, float]:
        dx, dy = self.shape.ic if port == "ic" else self.shape.inputs[port]
        return (self.x + dx, self.y + dy)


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
    segments: list[Segment]
    dots: list[tuple[float, float]]
    width: float
    height: float
    columns: int
    rows: int
    pens: dict[str, tuple[float, float]] = field(default_factory=dict)  # channel -> the top of its pen

    @property
    def wires(self) -> list[Wire]:
        return [Wire(s.net, ((s.x0, s.y0), (s.x1, s.y1))) for s in self.segments]

    def pen_box(self, name: str) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the chart box of the pen of channel ``name``."""
        x, y = self.pens[name]
        w, h = PEN_BOX
        return (x - PEN_INSET, y - h, x - PEN_INSET + w, y)


# -- graph and levels -----------------------------------------------------------------------------
def connections(board: Board) -> list[tuple[str, str, str, object]]:
    """(net, driver, reader, port) for every patch cord; port an input index or "ic"."""
    drivers = board.drivers()
    out = []
    for el in board.elements:
        for i, inp in enumerate(el.inputs):
            if inp.net in drivers:
                out.append((inp.net, drivers[inp.net].designator, el.designator, i))
        ic = el.param("ic")
        if ELEMENTS[el.kind].integrates and ic in drivers:
            out.append((ic, drivers[ic].designator, el.designator, "ic"))
    return out


def _eades(graph: nx.DiGraph, rank: dict[str, int], amplifiers: set[str]) -> list[str]:
    """A vertex order with few edges pointing backward (Eades, Lin, Smyth 1993);
    where a loop must be opened other than at a summing point, it opens at an amplifier."""
    g = graph.copy()
    g.remove_edges_from(list(nx.selfloop_edges(g)))
    left: list[str] = []
    right: list[str] = []
    while g:
        moved = True
        while moved:
            moved = False
            for n in sorted((n for n in g if g.out_degree(n) == 0), key=rank.get, reverse=True):
                right.insert(0, n)
                g.remove_node(n)
                moved = True
            for n in sorted((n for n in g if g.in_degree(n) == 0), key=rank.get):
                left.append(n)
                g.remove_node(n)
                moved = True
        if g:
            n = max(g, key=lambda v: (g.in_degree(v), v in amplifiers, -rank[v]))
            left.append(n)
            g.remove_node(n)
    return left + right


def _amplifiers(board: Board) -> set[str]:
    return {el.designator for el in board.elements if ELEMENTS[el.kind].family == "amplifier"}


def _summing_points(board: Board) -> set[str]:
    """Amplifiers that sum two or more inputs: where the terms of an equation meet,
    and where the period's diagrams start a row (the chain of integrators it feeds)."""
    amplifiers = _amplifiers(board)
    return {el.designator for el in board.elements if el.designator in amplifiers and len(el.inputs) >= 2}


def _levels(board: Board, graph: nx.DiGraph, flow: nx.DiGraph, order: list[str], hints: dict[str, Hint]) -> dict[str, int]:
    pos = {n: i for i, n in enumerate(order)}
    forward = nx.DiGraph([(u, v) for u, v in flow.edges if pos[u] < pos[v]])
    forward.add_nodes_from(order)
    level = {}
    for n in order:
        level[n] = max((level[u] + 1 for u in forward.predecessors(n)), default=0)
    # pots and references go just before the element they feed (a pot feeding a pot follows it)
    precedes = {el.designator for el in board.elements if ELEMENTS[el.kind].symbol.precedes}
    for _ in range(2):
        for n in reversed(order):
            succ = [level[s] for s in graph.successors(n) if s != n]
            if n in precedes and succ:
                level[n] = min(succ) - 1
    low = min(level.values(), default=0)
    level = {n: c - low for n, c in level.items()}
    if not any(h.col is not None for h in hints.values()):
        used = sorted(set(level.values()))
        level = {n: used.index(c) for n, c in level.items()}
    for n, h in hints.items():
        if h.col is not None:
            level[n] = h.col
    return level


def _rows(graph: nx.DiGraph, flow: nx.DiGraph, level: dict[str, int], order: list[str], hints: dict[str, Hint]) -> dict[str, int]:
    """Rows within the columns, chains kept straight.

    Left to right, an element takes the row of what feeds it from the column
    before (a pot the row of its amplifier, an integrator the row of its pot);
    right to left, an element fed from nowhere just before it (a pot before
    a summing point, a reference) moves to the rows of what it feeds.  Each
    column then takes whole rows as near those as it can, in that order."""
    columns: dict[int, list[str]] = defaultdict(list)
    for n in order:
        columns[level[n]].append(n)
    fixed = {n: h.row for n, h in hints.items() if h.row is not None}
    row: dict[str, float] = {}
    keys = sorted(columns)
    undirected = graph.to_undirected()

    def mean(values):
        values = list(values)
        return sum(values) / len(values) if values else None

    # the longest chain an element starts wins the row it wants
    forward = nx.DiGraph([(u, v) for u, v in flow.edges if level[u] < level[v]])
    forward.add_nodes_from(order)
    depth: dict[str, int] = {}
    for n in reversed(list(nx.topological_sort(forward))):
        depth[n] = max((depth[s] + 1 for s in forward.successors(n)), default=0)

    def place(c, desired):
        nodes = columns[c]
        taken = {fixed[n] for n in nodes if n in fixed}
        def chained(n):  # fed from the column before: it continues a chain
            return any(level[u] == c - 1 for u in flow.predecessors(n))

        for n in sorted((n for n in nodes if n not in fixed), key=lambda n: (not chained(n), -depth[n], desired[n], order.index(n))):
            row[n] = _nearest_free(desired[n], taken)
            taken.add(row[n])
        for n in nodes:
            if n in fixed:
                row[n] = fixed[n]

    for sweep in range(3):
        for c in keys:  # left to right: follow what feeds you from the column before
            desired = {}
            for i, n in enumerate(columns[c]):
                d = mean(row[u] for u in flow.predecessors(n) if level[u] == c - 1 and u in row)
                if d is None and sweep:
                    d = row.get(n)
                if d is None:
                    d = mean(row[u] for u in undirected.neighbors(n) if u in row and level[u] != c)
                desired[n] = d if d is not None else float(i)
            place(c, desired)
        for c in reversed(keys):  # right to left: starts of chains go to what they feed
            desired = {}
            for n in columns[c]:
                fed = any(level[u] == c - 1 for u in flow.predecessors(n))
                d = None if fed else mean(row[s] for s in graph.successors(n) if level[s] == c + 1)
                desired[n] = d if d is not None else row[n]
            place(c, desired)
    if not fixed:
        low = min(row.values(), default=0)
        row = {n: int(r - low) for n, r in row.items()}
    return {n: int(r) for n, r in row.items()}


def _nearest_free(want: float, taken: set[int]) -> int:
    """The whole row nearest ``want`` that is not taken (below first on a tie)."""
    base = max(0, int(round(want)))
    for step in range(len(taken) + 2):
        for r in (base + step, base - step):
            if r >= 0 and r not in taken:
                return r
    raise AssertionError("unreachable")


# -- wires ----------------------------------------------------------------------------------------
class _Router:
    """Symbolic routes: vertical trunks in channels (channel k lies right of column k),
    horizontal tracks in gaps (gap g lies above row g), resolved to numbers later."""

    def __init__(self):
        self.trunks: dict[tuple[int, str], list] = defaultdict(list)  # (channel, net) -> y refs
        self.tracks: dict[tuple[int, str], list] = defaultdict(list)  # (gap, net) -> x refs
        self.segments: list[tuple[str, tuple, tuple, tuple, tuple]] = []  # net, x0, y0, x1, y1 (refs)
        self.stubs: dict[int, list[tuple[str, tuple]]] = defaultdict(list)  # channel -> (net, y ref)
        self.taps: dict[int, list[tuple[str, tuple]]] = defaultdict(list)

    def route(self, net: str, src: Placed, dst: Placed, port) -> None:
        ks = src.col
        ys = ("row", src.row, src.shape.output[1])
        if (ks, net) not in self.trunks:
            self.segments.append((net, ("px", src.designator, src.shape.output[0]), ys, ("ch", ks, net), ys))
            self.stubs[ks].append((net, ys))
        self.trunks[(ks, net)].append(ys)
        if port == "ic":
            g = dst.row
            x_ic = ("px", dst.designator, dst.shape.ic[0])
            self.trunks[(ks, net)].append(("gap", g, net))
            self.tracks[(g, net)] += [("ch", ks, net), x_ic]
            self.segments.append((net, x_ic, ("gap", g, net), x_ic, ("row", dst.row, dst.shape.ic[1])))
            return
        kt = dst.col - 1
        dy = dst.shape.inputs[port][1]
        yt = ("row", dst.row, dy)
        self.segments.append((net, ("ch", kt, net), yt, ("px", dst.designator, 0.0), yt))
        self.taps[kt].append((net, yt))
        self.trunks[(kt, net)].append(yt)
        if kt != ks:
            g = dst.row if src.row <= dst.row else dst.row + 1
            self.trunks[(ks, net)].append(("gap", g, net))
            self.trunks[(kt, net)].append(("gap", g, net))
            self.tracks[(g, net)] += [("ch", ks, net), ("ch", kt, net)]


def _lane_order(nets: list[str], stubs, taps, yof) -> list[str]:
    """Lanes of one channel, left to right: where an output stub and another net's
    input tap lie at the same height, the stub's net must come first, or the two
    would run together."""
    order = nx.DiGraph()
    order.add_nodes_from(nets)
    for n1, y1 in stubs:
        for n2, y2 in taps:
            if n1 != n2 and abs(yof(y1) - yof(y2)) < 1e-9:
                order.add_edge(n1, n2)
    while not nx.is_directed_acyclic_graph(order):  # a swap of two rows: it cannot be drawn apart
        order.remove_edge(*nx.find_cycle(order)[0])
    key = {n: i for i, n in enumerate(nets)}
    return list(nx.lexicographical_topological_sort(order, key=key.get))


def layout_board(board: Board) -> Layout:
    """Place every element of ``board`` on a grid and route its wires (see module doc)."""
    hints = placement_hints(board)
    rank = {el.designator: i for i, el in enumerate(board.elements)}
    conns = connections(board)
    graph = nx.DiGraph()
    graph.add_nodes_from(rank)
    graph.add_edges_from((s, t) for _, s, t, _ in conns)
    # the loops are cut where they close: at the inputs of summing points that lie on a loop
    flow = graph.copy()
    heads = _summing_points(board)
    loop = {n: i for i, scc in enumerate(nx.strongly_connected_components(graph)) for n in scc}
    flow.remove_edges_from([(u, v) for u, v in graph.edges if v in heads and loop[u] == loop[v]])
    order = _eades(flow, rank, _amplifiers(board))
    level = _levels(board, graph, flow, order, hints)
    row = _rows(graph, flow, level, order, hints)
    placed = {el.designator: Placed(el, level[el.designator], row[el.designator], shape_of(el)) for el in board.elements}
    columns = max(p.col for p in placed.values()) + 1
    rows = max(p.row for p in placed.values()) + 1

    router = _Router()
    for net, s, t, port in conns:
        router.route(net, placed[s], placed[t], port)

    # gaps: heights from their lanes; rows: centres
    gap_nets: dict[int, list[str]] = defaultdict(list)
    for g, net in router.tracks:
        gap_nets[g].append(net)
    gap_h = {g: max(2 * PAD, 2 * PAD + (len(gap_nets[g]) - 1) * LANE) for g in range(rows + 1)}
    row_h = {r: CELL_H for r in range(rows)}
    for p in placed.values():
        row_h[p.row] = max(row_h[p.row], p.shape.height + ABOVE + BELOW)
    row_y, y = {}, -(MARGIN + TITLE)
    for r in range(rows):
        y -= gap_h[r]
        row_y[r] = y - row_h[r] / 2
        y -= row_h[r]
    bottom = y - gap_h[rows] - MARGIN

    def yof(ref) -> float:
        if ref[0] == "row":
            return row_y[ref[1]] + ref[2]
        g, net = ref[1], ref[2]
        top = row_y[g] + row_h[g] / 2 if g < rows else row_y[rows - 1] - row_h[rows - 1] / 2 - gap_h[rows]
        return top + PAD + gap_lane[g][net] * LANE

    gap_lane = {}
    for g, nets in gap_nets.items():
        gap_lane[g] = {n: i for i, n in enumerate(sorted(dict.fromkeys(nets), key=lambda n: _first_x(router, g, n, placed)))}

    # channels: widths from their lanes, lane order from the stubs and taps
    chan_nets: dict[int, list[str]] = defaultdict(list)
    for k, net in router.trunks:
        if net not in chan_nets[k]:
            chan_nets[k].append(net)
    lanes = {}
    for k, nets in chan_nets.items():
        ordered = _lane_order(sorted(nets, key=lambda n: np.mean([yof(r) for r in router.trunks[(k, n)]])), router.stubs[k], router.taps[k], yof)
        lanes[k] = {n: i for i, n in enumerate(ordered)}
    chan_w = {k: max(2 * PAD, 2 * PAD + (len(chan_nets.get(k, ())) - 1) * LANE) for k in range(-1, columns)}
    pens_of: dict[str, int] = defaultdict(int)
    drivers = board.drivers()
    for ch in board.channels:
        if ch.net in drivers:
            pens_of[drivers[ch.net].designator] += 1
    col_w = {c: CELL_W for c in range(columns)}
    for p in placed.values():
        label = len(p.element.output) * EM * SMALL_PT / 72.0 / UNIT_INCHES + 0.2
        pens = PEN_DX + PEN_W * pens_of[p.designator] if pens_of[p.designator] else 0.0
        col_w[p.col] = max(col_w[p.col], SYMBOL_X + p.shape.width + max(label, pens) + 0.1)
    col_x, x = {}, MARGIN
    for c in range(columns):
        x += chan_w[c - 1]
        col_x[c] = x
        x += col_w[c]
    width = x + chan_w[columns - 1] + MARGIN

    def xof(ref) -> float:
        if ref[0] == "px":
            return placed[ref[1]].x + ref[2]
        k, net = ref[1], ref[2]
        return col_x[k] + col_w[k] + PAD + lanes[k][net] * LANE if k >= 0 else col_x[0] - chan_w[-1] + PAD + lanes[k][net] * LANE

    for p in placed.values():
        p.x = col_x[p.col] + SYMBOL_X
        p.y = row_y[p.row]
        p.right = col_x[p.col] + col_w[p.col]

    segments = [Segment(net, xof(a), yof(b), xof(c), yof(d)) for net, a, b, c, d in router.segments]
    for (k, net), refs in router.trunks.items():
        ys = [yof(r) for r in refs]
        x = xof(("ch", k, net))
        segments.append(Segment(net, x, min(ys), x, max(ys)))
    for (g, net), refs in router.tracks.items():
        xs = [xof(r) for r in refs]
        y = yof(("gap", g, net))
        segments.append(Segment(net, min(xs), y, max(xs), y))
    segments = [s for s in segments if abs(s.x1 - s.x0) > 1e-9 or abs(s.y1 - s.y0) > 1e-9]
    pens = {}
    for ch in board.channels:
        src = placed.get(drivers[ch.net].designator) if ch.net in drivers else None
        if src is None:
            continue
        ox, oy = src.out()
        px = ox + PEN_DX + PEN_W * sum(1 for q in pens.values() if abs(q[1] - oy) < 1e-9 and q[0] >= ox)
        pens[ch.name] = (px, oy - PEN_DROP)
        segments += [Segment(ch.net, ox, oy, px, oy), Segment(ch.net, px, oy, px, oy - PEN_DROP)]
    return Layout(board, placed, segments, _dots(segments), width, -bottom, columns, rows, pens)


def _first_x(router: _Router, g: int, net: str, placed) -> float:
    xs = []
    for ref in router.tracks[(g, net)]:
        xs.append(ref[1] if ref[0] == "ch" else placed[ref[1]].col)
    return min(xs)


def _dots(segments: list[Segment]) -> list[tuple[float, float]]:
    """Junctions: points where three or more wire ends of one net meet."""
    by_net: dict[str, list[Segment]] = defaultdict(list)
    for s in segments:
        by_net[s.net].append(s)
    dots = []
    for segs in by_net.values():
        ends = {(round(x, 9), round(y, 9)) for s in segs for x, y in ((s.x0, s.y0), (s.x1, s.y1))}
        for px, py in ends:
            count = 0
            for s in segs:
                if (round(s.x0, 9), round(s.y0, 9)) == (px, py) or (round(s.x1, 9), round(s.y1, 9)) == (px, py):
                    count += 1
                elif _inside(s, px, py):
                    count += 2
            if count >= 3:
                dots.append((px, py))
    return sorted(dots)


def _inside(s: Segment, x: float, y: float) -> bool:
    if abs(s.x0 - s.x1) < 1e-9:
        return abs(x - s.x0) < 1e-9 and min(s.y0, s.y1) + 1e-9 < y < max(s.y0, s.y1) - 1e-9
    return abs(y - s.y0) < 1e-9 and min(s.x0, s.x1) + 1e-9 < x < max(s.x0, s.x1) - 1e-9
