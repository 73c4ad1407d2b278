"""The columns of a computer diagram: the layers of the signal's flow.

1. **Loops.** The loops of an analog set-up close at summing points (an
   amplifier adding two or more inputs, where the terms of an equation meet);
   the period's diagrams start a row there, draw the pots, products and sign
   changers that make its terms just before it, and bring the feedback wires
   back to them from the integrators.  So a loop is opened where it enters the
   terms of a summing point; what loops are left are opened by the greedy
   method of Eades, Lin and Smyth.
2. **Layers.** Every element gets a column so that the signal flows left to
   right along every cord that is not feedback, and the columns the nets' wires
   span are as few as they can be (the layering of Gansner et al., solved as a
   linear programme, whose answer is whole numbers).  A pot's wires weigh most,
   so a pot stands in the column just before what it feeds; a feedback wire may
   run back or forth, whichever comes shorter; and each column has a small
   price, so that equations that feed each other stand side by side, not in a row.
   A sign changer of a state whose wires are all feedback, when the state's own wire
   runs back anyway, leaves the end of the chain for its readers: its wire then no
   longer crosses the sheet beside its state's.
3. **Turned pots.** A pot whose input is a feedback wire may be drawn turned round,
   as the period drew a pot in a feedback path: it stands in the column of what it
   feeds, reads the wire coming back from the right and feeds to the left, so that
   wire ends at it instead of running past its reader and back.
"""

from __future__ import annotations

import networkx as nx

from ..elements import ELEMENTS
from ..netlist.ir import Board
from .hints import Hint
from .metrics import Conn
from .programme import Programme as _Programme

__all__ = ["columns", "feedback", "shifts"]

#: Weight of a net's span of columns: a pot's (or reference's); a state's (an
#: integrator's output: where the period's feedback wires start); any other's.
_NEAR, _STATE, _OTHER = 4.0, 1.0, 1.5
#: The price of a column.
_WIDE = 1.0
#: The price of a column a hint forces a wire to go against the flow.
_FORCED = 100.0


def _summing_points(board: Board) -> set[str]:
    return {el.designator for el in board.elements if ELEMENTS[el.kind].family == "amplifier" and len(el.inputs) >= 2}


def _precedes(board: Board) -> set[str]:
    return {el.designator for el in board.elements if ELEMENTS[el.kind].symbol.precedes}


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


def _chained(board: Board, graph: nx.DiGraph) -> set[str]:
    """The integrators, and the one-input amplifiers fed by one (their sign changers)."""
    states = {el.designator for el in board.elements if ELEMENTS[el.kind].integrates}
    changers = {
        el.designator
        for el in board.elements
        if ELEMENTS[el.kind].family == "amplifier" and len(el.inputs) == 1 and set(graph.predecessors(el.designator)) & states
    }
    return states | changers


def _terms(graph: nx.DiGraph, heads: set[str], chained: set[str]) -> dict[str, str]:
    """Element -> the summing point whose terms it makes: every wire from it leads, through
    other such elements, into that summing point alone.  A sum of terms may itself be a
    term of another summing point; it belongs to the last.  An integrator, and a sign
    changer of its output, stay in their chain (``chained``)."""
    root: dict[str, str] = {}

    def top(v):
        return root.get(v, v if v in heads else None)

    changed = True
    while changed:
        changed = False
        for u in sorted(graph):
            if u in chained or not graph.out_degree(u):
                continue
            tops = {top(v) for v in graph.successors(u) if v != u}
            r = tops.pop() if len(tops) == 1 else None
            if r is not None and r != u and root.get(u) != r:
                root[u] = r
                changed = True
    return root


def feedback(board: Board, conns: list[Conn]) -> set[tuple[str, str]]:
    """The (source, reader) pairs whose cords are feedback: what is left is a flow without loops."""
    rank = {el.designator: i for i, el in enumerate(board.elements)}
    graph = nx.DiGraph()
    graph.add_nodes_from(rank)
    graph.add_edges_from((c.source, c.reader) for c in conns)
    loop = {n: i for i, scc in enumerate(nx.strongly_connected_components(graph)) for n in scc}
    heads = _summing_points(board)
    terms = _terms(graph, heads, _chained(board, graph))
    cut: set[tuple[str, str]] = set()
    todo = sorted((u, v) for u, v in graph.edges if v in heads and loop[u] == loop[v])
    seen: set[tuple[str, str]] = set()
    while todo:  # a loop through the terms of a summing point opens before them
        u, v = todo.pop()
        if (u, v) in seen:
            continue
        seen.add((u, v))
        ins = sorted(w for w in graph.predecessors(u) if loop[w] == loop[u] and w != u)
        if u in terms and ins:
            todo += [(w, u) for w in ins]
        else:
            cut.add((u, v))
    flow = graph.copy()
    flow.remove_edges_from(cut)
    amplifiers = {el.designator for el in board.elements if ELEMENTS[el.kind].family == "amplifier"}
    order = {n: i for i, n in enumerate(_eades(flow, rank, amplifiers))}
    return cut | {(u, v) for u, v in flow.edges if order[u] >= order[v]}


def _loose(board: Board, conns: list[Conn], back: set[tuple[str, str]]) -> set[tuple[str, str]]:
    """The cords into the sign changers that may stand by their readers: a changer of a
    state whose every output wire is feedback, when the state's own wire runs back to
    another reader anyway; the changer then costs no wire of its own across the sheet."""
    graph = nx.DiGraph([(c.source, c.reader) for c in conns])
    graph.add_nodes_from(el.designator for el in board.elements)
    integrates = {el.designator for el in board.elements if ELEMENTS[el.kind].integrates}
    loose = set()
    for ch in _chained(board, graph) - integrates:
        outs = {(ch, r) for r in graph.successors(ch)}
        state = next(iter(graph.predecessors(ch)))  # a changer has the one input
        others = {(state, r) for r in graph.successors(state) if r != ch}
        if outs and outs <= back and others & back:
            loose.add((state, ch))
    return loose


def _free(board: Board, conns: list[Conn]) -> set[tuple[str, str]]:
    """The cords that may run back or forth: the feedback, and the cords into the sign
    changers that may stand by their readers."""
    back = feedback(board, conns)
    return back | _loose(board, conns, back)


def _turnable(board: Board, conns: list[Conn], back: set[tuple[str, str]], pinned: dict[str, int]) -> set[str]:
    """The pots that may be drawn turned round, in the feedback wire they read: a pot whose
    one cord in is feedback, not pinned to a column and recording no pen.  Turned, it
    stands beside what it feeds, reads the wire coming back from the right and feeds
    to the left, so the feedback wire no longer runs past its reader to come back to it."""
    recorded = {ch.net for ch in board.channels}
    ins: dict[str, list[tuple[str, str]]] = {}
    for c in conns:
        ins.setdefault(c.reader, []).append((c.source, c.reader))
    out = set()
    for el in board.elements:
        cords = ins.get(el.designator, [])
        if ELEMENTS[el.kind].symbol.shape != "potentiometer" or el.designator in pinned or el.output in recorded:
            continue
        if len(cords) == 1 and cords[0] in back:
            out.add(el.designator)
    return out


def _solve(board: Board, conns: list[Conn], back, pinned: dict[str, int], turned: set[str]) -> dict[str, int]:
    """Element -> its column, the pots of ``turned`` turned round: such a pot's output runs
    to the channel on its left and its input comes from the channel on its right."""
    names = [el.designator for el in board.elements]
    index = {n: i for i, n in enumerate(names)}
    pots = _precedes(board)
    states = {el.designator for el in board.elements if ELEMENTS[el.kind].integrates}
    lp = _Programme([(pinned.get(n, 0), pinned.get(n)) for n in names])
    wide = lp.variable(_WIDE)
    for n in names:
        lp.at_least([(wide, 1.0), (index[n], -1.0)], 0.0)
    extent: dict[str, tuple[int, int]] = {}
    for net, u, v in sorted(set((c.net, c.source, c.reader) for c in conns)):
        tu, tv = float(u in turned), float(v in turned)
        if net not in extent:  # the first and last channel the net's wires run in
            w = _NEAR if u in pots else (_STATE if u in states else _OTHER)
            lo, hi = lp.variable(-w), lp.variable(w)
            extent[net] = (lo, hi)
            lp.at_least([(index[u], 1.0), (lo, -1.0)], tu)
            lp.at_least([(hi, 1.0), (index[u], -1.0)], -tu)
        lo, hi = extent[net]
        lp.at_least([(index[v], 1.0), (lo, -1.0)], 1.0 - tv)
        lp.at_least([(hi, 1.0), (index[v], -1.0)], tv - 1.0)
        if (u, v) in back:  # feedback: back or forth, as the wires come shortest
            continue
        terms = [(index[v], 1.0), (index[u], -1.0)]
        if u in pinned or v in pinned:
            terms.append((lp.variable(_FORCED, 0.0), 1.0))
        lp.at_least(terms, 1.0 - tu - tv)
    x = lp.solve()
    return {n: int(round(x[index[n]])) for n in names}


def _misturned(conns: list[Conn], level: dict[str, int], turned: set[str]) -> set[str]:
    """The turned pots whose wire in does not come from the right, or whose readers do not
    read from the channel on their left: turned, they would only send their wires round.
    (An element reads from the channel on its left, a turned one from that on its right.)"""
    bad = set()
    for c in conns:
        if c.reader in turned and level[c.source] - (c.source in turned) < level[c.reader]:
            bad.add(c.reader)
        if c.source in turned and level[c.reader] + (c.reader in turned) != level[c.source]:
            bad.add(c.source)
    return bad


def columns(board: Board, conns: list[Conn], hints: dict[str, Hint], turn: bool = True) -> tuple[dict[str, int], set[str]]:
    """Element -> its column (see the module's doc), a hint's column winning; and the pots
    drawn turned round (their input on the right, their output on the left), if ``turn``."""
    back = _free(board, conns)
    names = {el.designator for el in board.elements}
    pinned = {n: h.col for n, h in hints.items() if h.col is not None and n in names}
    turned = _turnable(board, conns, back, pinned) if turn else set()
    while True:
        level = _solve(board, conns, back, pinned, turned)
        bad = _misturned(conns, level, turned)
        if not bad:
            break
        turned -= bad
    if not pinned:
        used = sorted(set(level.values()))
        level = {n: used.index(c) for n, c in level.items()}
    return level, turned


def shifts(board: Board, conns: list[Conn], hints: dict[str, Hint], level: dict[str, int], turned: set[str]) -> list[tuple[str, int]]:
    """The elements that may stand one column left or right of their column in ``level``,
    every cord that is not feedback still flowing left to right and no column added or
    left empty: (element, the other column).  Pots (each just before what it feeds),
    turned pots and the elements a hint pins stay where they are."""
    back = _free(board, conns)
    fixed = _precedes(board) | set(turned) | {n for n, h in hints.items() if h.col is not None or h.row is not None}
    ncols = max(level.values(), default=0) + 1
    count: dict[int, int] = {}
    for c in level.values():
        count[c] = count.get(c, 0) + 1
    cords = [(c.source, c.reader) for c in conns if (c.source, c.reader) not in back]
    out = []
    for el in board.elements:
        n = el.designator
        if n in fixed or count[level[n]] < 2:
            continue
        for to in (level[n] - 1, level[n] + 1):
            if not 0 <= to < ncols:
                continue
            moved = {**level, n: to}
            if all(moved[v] - moved[u] >= 1 - (u in turned) - (v in turned) for u, v in cords):
                out.append((n, to))
    return out
