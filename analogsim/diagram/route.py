"""The wires of a computer diagram, once its items stand where they stand.

Every channel (the room between two columns) gives each net that runs in it a
vertical lane; the order of the lanes is the one with the fewest crossings
(found exactly in a channel of a few nets, else by moving one lane at a time
from a few starts) that never lets two nets run side by side: the stub of one
net leaving a column must not pass over the tap of another entering the next
column at about the same height; of orders with as many crossings, the one with
the shorter stubs and taps.  Where no order can keep them apart, the
placement parts them (:func:`lane_orders` says where).  Nets whose vertical
runs lie far apart share a lane.  A net's wires are then: the stub from its
output to its lane, the lane's vertical run, the taps into the inputs it feeds
and the runs through the columns it passes; they are joined into polylines,
and a point where three or more meet is a junction.
"""

from __future__ import annotations

from collections import defaultdict

import networkx as nx
import numpy as np

from .crossings import Wiring
from .metrics import LANE

__all__ = ["lane_orders", "polylines", "lane_width"]

#: Horizontal wires of two nets in one channel closer than this must not overlap.
_CLOSE = 0.2
#: Two nets share a lane only with this much room between their vertical runs.
_APART = 2 * LANE
#: The most lanes of a channel whose order is found exactly.
_EXACT = 12
_EPS = 1e-6
#: The most the ties between orders of as many crossings may weigh (less than one crossing).
_TIE = 0.5


def _close(nets: dict[str, dict]) -> nx.DiGraph:
    """An edge ``a -> b`` where net ``a`` leaves a column and net ``b`` enters the next at
    about the same height: ``a``'s lane must lie left of ``b``'s, or the two would run
    together; each edge carries those heights (``ends``: (a's, b's))."""
    names = list(nets)
    close = nx.DiGraph()
    close.add_nodes_from(range(len(names)))
    for a, na in enumerate(names):
        for b, nb in enumerate(names):
            ends = [(ya, yb) for ya in nets[na]["left"] for yb in nets[nb]["right"] if a != b and abs(ya - yb) < _CLOSE]
            if ends:
                close.add_edge(a, b, ends=ends)
    return close


def _must(close: nx.DiGraph) -> np.ndarray:
    """``before[a, b]``: net ``a``'s lane must lie left of ``b``'s (see :func:`_close`)."""
    must = close.copy()
    while not nx.is_directed_acyclic_graph(must):  # two rows swapped: the placement parts them
        must.remove_edge(*nx.find_cycle(must)[0][:2])
    n = len(must)
    before = np.zeros((n, n), dtype=bool)
    for a, b in nx.transitive_closure_dag(must).edges:
        before[a, b] = True
    return before


def clashes(nets: dict[str, dict]) -> list[tuple[str, float, str, float]]:
    """Ends of two nets that no order of lanes keeps apart (they leave and enter the
    columns in swapped order, at about the same heights): (net, height of its end on
    the left, other net, height of its end on the right)."""
    close = _close(nets)
    names = list(nets)
    out = []
    for scc in nx.strongly_connected_components(close):
        for a, b in close.subgraph(scc).edges:
            out += [(names[a], ya, names[b], yb) for ya, yb in close.edges[a, b]["ends"]]
    return sorted(out)


def _settle(seq: list[int], cost: np.ndarray, before: np.ndarray) -> list[int]:
    """Move one lane at a time to its best place while that saves crossings."""
    improved = True
    while improved:
        improved = False
        for x in list(seq):
            rest = [r for r in seq if r != x]
            at = seq.index(x)
            # x placed at q: crossings with the lanes left of it, then right of it
            left = np.concatenate([[0.0], np.cumsum(cost[rest, x])])
            right = np.concatenate([np.cumsum(cost[x, rest][::-1])[::-1], [0.0]])
            here = left + right
            lo = max([i + 1 for i, r in enumerate(rest) if before[r, x]], default=0)
            hi = min([i for i, r in enumerate(rest) if before[x, r]], default=len(rest))
            q = lo + int(np.argmin(here[lo : hi + 1]))
            if here[q] < here[at] - 1e-9:
                seq = rest[:q] + [x] + rest[q:]
                improved = True
    return seq


def _exact(cost: np.ndarray, before: np.ndarray) -> list[int]:
    """The order of fewest crossings, by dynamic programming over the sets of lanes
    placed first (for a channel of a few nets)."""
    n = len(cost)
    full = 1 << n
    over = np.zeros((full, n))  # over[s, x]: crossings of x with the lanes of set s on its left
    for b in range(n):
        over[1 << b : 2 << b] = over[: 1 << b] + cost[b]
    need = np.array([sum(1 << p for p in range(n) if before[p, x]) for x in range(n)])
    sets = np.arange(full)
    size = np.zeros(full, dtype=int)
    for b in range(n):
        size += (sets >> b) & 1
    best, last = np.full(full, np.inf), np.full(full, -1)
    best[0] = 0.0
    xs = np.arange(n)
    for k in range(n):
        s = sets[(size == k) & np.isfinite(best)]
        ok = (((s[:, None] >> xs) & 1) == 0) & ((s[:, None] & need) == need)
        value = np.where(ok, best[s][:, None] + over[s], np.inf).ravel()
        target = (s[:, None] | (1 << xs)).ravel()
        placed = np.broadcast_to(xs, (len(s), n)).ravel()
        keep = np.isfinite(value)
        target, value, placed = target[keep], value[keep], placed[keep]
        pick = np.lexsort((placed, value, target))
        first = pick[np.unique(target[pick], return_index=True)[1]]
        best[target[first]], last[target[first]] = value[first], placed[first]
    seq, s = [], full - 1
    while s:
        seq.append(int(last[s]))
        s ^= 1 << int(last[s])
    return seq[::-1]


def _ties(nets: dict[str, dict]) -> np.ndarray:
    """What breaks the ties between orders of as many crossings: ``[a, b]`` is the wire
    net ``b`` gains when its lane stands right of ``a``'s (its stubs from the column on
    the left one lane longer, its taps into the column on the right one lane shorter),
    scaled so that all of it together is less than one crossing."""
    side = np.array([len(v["left"]) - len(v["right"]) for v in nets.values()], dtype=float)
    scale = _TIE / max(1.0, len(side) * float(np.abs(side).sum()))
    return np.broadcast_to(scale * side, (len(side), len(side)))


def _order(nets: dict[str, dict], cost: np.ndarray) -> list[str]:
    """The lanes of one channel, left to right (see the module's doc), the best of a few
    starts; ``cost`` as :meth:`.crossings.Wiring.costs` gives it, for the nets in the
    order of ``nets``."""
    names = list(nets)
    cross, cost = cost, cost + _ties(nets)
    before = _must(_close(nets))
    graph = nx.DiGraph([(a, b) for a, b in zip(*np.nonzero(before))])
    graph.add_nodes_from(range(len(names)))
    best, best_cost = None, np.inf
    for key in ("lo", "hi", "mid"):
        start = {i: (nets[m]["lo"] + nets[m]["hi"] if key == "mid" else nets[m][key], m) for i, m in enumerate(names)}
        seq = _settle(list(nx.lexicographical_topological_sort(graph, key=start.get)), cost, before)
        total = sum(cost[seq[i], seq[j]] for i in range(len(seq)) for j in range(i + 1, len(seq)))
        if total < best_cost:
            best, best_cost = seq, total
    crossings = sum(cross[best[i], best[j]] for i in range(len(best)) for j in range(i + 1, len(best)))
    if crossings > np.triu(np.minimum(cross, cross.T), 1).sum() and len(names) <= _EXACT:
        best = _exact(cost, before)
    return [names[i] for i in best]


def _tracks(nets: dict[str, dict], order: list[str]) -> dict[str, int]:
    """Lanes, left to right, packed: a net takes the first lane right of every net before it
    whose vertical run comes near its own; nets far apart up and down share a lane."""
    track: dict[str, int] = {}
    for i, q in enumerate(order):
        lo, hi = nets[q]["lo"] - _APART, nets[q]["hi"] + _APART
        near = [track[p] for p in order[:i] if nets[p]["lo"] < hi and lo < nets[p]["hi"]]
        track[q] = max(near, default=-1) + 1
    return track


def lane_orders(wiring: Wiring, depth: dict, skip: dict[int, set[str]] | None = None) -> tuple[dict[int, dict[str, int]], list]:
    """Channel -> net -> its lane (0 at the left); and the ends that no order keeps
    apart, for the placement to part: [(channel, net, height on the left, other net,
    height on the right)].  ``skip``: channel -> the nets given no lane there (their
    wire runs elsewhere)."""
    out, clash = {}, []
    vector = wiring.vector(depth)
    for k, nets in wiring.ends(vector).items():
        if not nets:
            continue
        cost = wiring.channels[k].costs(vector)
        gone = (skip or {}).get(k, set())
        if gone & set(nets):
            keep = [i for i, n in enumerate(nets) if n not in gone]
            nets, cost = {n: v for n, v in nets.items() if n not in gone}, cost[np.ix_(keep, keep)]
        if nets:
            out[k] = _tracks(nets, _order(nets, cost))
            clash += [(k, *c) for c in clashes(nets)]
    return out, clash


def lane_width(lanes: dict[str, int]) -> float:
    """The width the lanes of a channel take (from the first to the last)."""
    return max(lanes.values()) * LANE if lanes else 0.0


def _key(p) -> tuple[float, float]:
    return (round(p[0], 6), round(p[1], 6))


def polylines(segments: list[tuple[str, tuple, tuple]]) -> tuple[list[tuple[str, list]], list[tuple[float, float]]]:
    """Segments (net, p, q) joined into one polyline per run between ends and
    junctions; and the junctions (three or more wires of one net meeting)."""
    by_net: dict[str, list] = defaultdict(list)
    for net, p, q in segments:
        if _key(p) != _key(q):
            by_net[net].append((_key(p), _key(q)))
    wires, dots = [], []
    for net in sorted(by_net):
        g = _graph(by_net[net])
        dots += [p for p in g if g.degree(p) >= 3]
        wires += [(net, path) for path in _runs(g)]
    return wires, sorted(dots)


def _graph(segs) -> nx.Graph:
    """The wires of one net as a graph of points, each segment split where another's end lies on it."""
    points = sorted({p for s in segs for p in s})
    g = nx.Graph()
    for p, q in segs:
        lo, hi = min(p, q), max(p, q)
        if p[0] == q[0]:
            on = [r for r in points if r[0] == p[0] and lo[1] <= r[1] <= hi[1]]
        else:
            on = [r for r in points if r[1] == p[1] and lo[0] <= r[0] <= hi[0]]
        on.sort()
        g.add_edges_from(zip(on, on[1:]))
    return g


def _runs(g: nx.Graph) -> list[list]:
    """Maximal paths through points where just two wires meet, corners kept, straight points dropped."""
    ends = sorted(p for p in g if g.degree(p) != 2)
    seen: set = set()
    runs = []

    def walk(start, nxt):
        path = [start, nxt]
        seen.add(frozenset((start, nxt)))
        while g.degree(path[-1]) == 2:
            a, b = sorted(g.neighbors(path[-1]))
            step = b if a == path[-2] else a
            if frozenset((path[-1], step)) in seen:
                break
            seen.add(frozenset((path[-1], step)))
            path.append(step)
        return path

    for p in ends:
        for q in sorted(g.neighbors(p)):
            if frozenset((p, q)) not in seen:
                runs.append(walk(p, q))
    for p in sorted(g):  # a closed loop of one net (not made by the layout, but kept)
        for q in sorted(g.neighbors(p)):
            if frozenset((p, q)) not in seen:
                runs.append(walk(p, q))
    return [_straighten(r) for r in runs]


def _straighten(path: list) -> list:
    out = [path[0]]
    for i in range(1, len(path) - 1):
        a, b, c = out[-1], path[i], path[i + 1]
        if (a[0] == b[0] == c[0]) or (a[1] == b[1] == c[1]):
            continue
        out.append(b)
    out.append(path[-1])
    return out
