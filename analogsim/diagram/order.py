"""What stands in each column of a computer diagram, top to bottom.

A column holds its elements and, for every net whose wires run past it, one
wire passing through (the dummy nodes of Sugiyama's method): a wire goes
left to right from the output of its element to the column before each
element that reads it, and a feedback wire goes back the same way, past the
columns in between.  The order within the columns is found in three passes,
each keeping the order with the fewest crossings it has seen:

1. barycentre sweeps on the places in the columns (each item moves to the mean
   place of what it is wired to in the column before, then after);
2. sweeps on the heights :mod:`.place` gives: each item moves to the mean height
   of the other ends of its wires, those across a channel pulling harder than
   those on its own side (a feedback wire's turn), for a few such pulls;
3. sifting: each item tried in every place of its column; a passing wire's
   place also pays for the length of its vertical runs (no long detour for one
   crossing fewer).

Asked for shorter wires too, passes 2 and 3 count each unit of vertical wire as a
part of a crossing, and sifting also moves a net's wire through a row of columns
all at once; an order it finds so is kept only if it adds no crossing.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from ..netlist.ir import Board, Element
from .hints import Hint
from .items import Column, Item, channel_sides
from .metrics import PEN_BOX, PEN_DROP, Conn
from .crossings import Wiring
from .place import depths
from .symbols import IC_HOOK, margins_of, shape_of

__all__ = ["columns_of", "order"]

#: Sweeps on places; at most on heights, and how many in a row may bring nothing better.
_SWEEPS = 8
_REFINE = 10
_PATIENCE = 3
#: What sifting pays, in crossings, for a unit (half an inch) of the vertical wire of a
#: passing wire: a feedback wire is not sent round the far end of a column to save a
#: crossing at the price of a long detour.
_RUN = 0.5
#: Room kept between two items when a sweep packs a column (the placement then sets it).
_PACK = 0.2
#: Where a pen's chart box ends below the output it hangs from.
_PEN_BOTTOM = PEN_DROP + PEN_BOX[1] + 0.08


def _element_item(el: Element, col: int, conns: list[Conn], text: str | None, pens: int, fed: bool) -> Item:
    shape = shape_of(el)
    above, below = margins_of(el, text)
    item = Item(el.designator, col, up=shape.height / 2 + above, down=shape.height / 2 + below, element=el)
    if pens:
        item.down = max(item.down, _PEN_BOTTOM - shape.output[1])
    for c in conns:
        if c.reader != el.designator:
            continue
        dy = shape.height / 2 + IC_HOOK if c.port == "ic" else shape.inputs[c.port][1]
        item.left.append((c.net, -dy))
    if fed:
        item.right.append((el.output, -shape.output[1]))
    return item


def _turn(item: Item) -> Item:
    """A pot turned round: its input on the right, its output on the left (a pot is drawn
    alike both ways round)."""
    item.left, item.right = item.right, item.left
    return item


def columns_of(
    board: Board, conns: list[Conn], col: dict[str, int], texts: dict, hints: dict[str, Hint], turned=frozenset()
) -> list[Column]:
    """The items of every column, in a first order (the board's); the pots of ``turned``
    turned round (they read from the channel on their right and feed the one on their left)."""
    read = defaultdict(list)
    for c in conns:
        read[c.net].append(col[c.reader] - 1 + (c.reader in turned))
    pens = defaultdict(int)
    drivers = board.drivers()
    for ch in board.channels:
        if ch.net in drivers:
            pens[drivers[ch.net].designator] += 1
    ncols = max(col.values(), default=0) + 1
    layers: list[Column] = [[] for _ in range(ncols)]
    for el in board.elements:
        item = _element_item(el, col[el.designator], conns, texts.get(el.designator), pens[el.designator], bool(read[el.output]))
        if el.designator in turned:
            _turn(item)
        hint = hints.get(el.designator)
        item.row = hint.row if hint else None
        layers[item.col].append(item)
    for el in board.elements:
        if not read[el.output]:
            continue
        out = col[el.designator] - (el.designator in turned)
        lo, hi = min(out, *read[el.output]), max(out, *read[el.output])
        for c in range(lo + 1, hi + 1):
            layers[c].append(Item(f"{el.output}|{c}", c, [(el.output, 0.0)], [(el.output, 0.0)], net=el.output))
    return layers


def _spot(item: Item, dy: float, pos: dict) -> float:
    """An item's place in its column, a port a little above or below its middle."""
    return pos[item] + 0.4 * dy / max(item.up + item.down, 1e-9)


def _edges(layers, k: int, pos: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    left, right = channel_sides(layers, k)
    a, b, n = [], [], []
    for i, net in enumerate(sorted(set(left) & set(right))):
        for li, ldy in left[net]:
            for ri, rdy in right[net]:
                a.append(_spot(li, ldy, pos)), b.append(_spot(ri, rdy, pos)), n.append(i)
    return np.array(a), np.array(b), np.array(n)


def _crossings(layers, k: int, pos: dict) -> int:
    """Crossings of the straight lines from the left to the right ends of each net of a channel."""
    a, b, n = _edges(layers, k, pos)
    if len(a) < 2:
        return 0
    cross = ((a[:, None] - a[None, :]) * (b[:, None] - b[None, :]) < 0) & (n[:, None] != n[None, :])
    return int(np.count_nonzero(cross)) // 2


def _positions(layers) -> dict:
    return {item: i for column in layers for i, item in enumerate(column)}


def _total(layers) -> int:
    pos = _positions(layers)
    return sum(_crossings(layers, k, pos) for k in range(-1, len(layers)))


def _barycentres(layers, c: int, k: int, pos: dict) -> dict:
    """Mean places of what each item of column ``c`` is wired to across channel ``k``."""
    left, right = channel_sides(layers, k)
    other, mine = (left, "left") if k == c - 1 else (right, "right")
    out = {}
    for item in layers[c]:
        spots = [_spot(o, dy, pos) for net, _ in getattr(item, mine) for o, dy in other.get(net, ())]
        out[item] = sum(spots) / len(spots) if spots else float(pos[item])
    return out


def _pin_rows(column: Column) -> None:
    """Items a hint pins to a row keep the order of their rows."""
    slots = [i for i, item in enumerate(column) if item.row is not None]
    pinned = sorted((column[i] for i in slots), key=lambda it: it.row)
    for i, item in zip(slots, pinned):
        column[i] = item


def _sweep(layers, down: bool) -> None:
    cs = range(1, len(layers)) if down else range(len(layers) - 2, -1, -1)
    for c in cs:
        pos = _positions(layers)
        bary = _barycentres(layers, c, c - 1 if down else c, pos)
        layers[c].sort(key=lambda it: (bary[it], pos[it]))
        _pin_rows(layers[c])


#: The pulls tried of a wire's end on the same side of a channel (a feedback wire's
#: turn), against that of an end across it.
_PULLS = (0.25, 0.5, 0.75)


def _wanted(layers, c: int, depth: dict, pull: float) -> dict:
    """Where each item of column ``c`` would like its axis: at the mean depth of the
    other ends of its wires in the channels on either side."""
    sides = [(channel_sides(layers, c - 1), "left", 1), (channel_sides(layers, c), "right", 0)]
    out = {}
    for item in layers[c]:
        total = weight = 0.0
        for sides_k, mine, across in sides:
            for net, dy in getattr(item, mine):
                for side, ends in enumerate(sides_k):
                    w = 1.0 if side != across else pull
                    for o, odo in ends.get(net, ()):
                        if o is not item:
                            total += w * (depth[o] + odo - dy)
                            weight += w
        out[item] = total / weight if weight else depth[item]
    return out


def _refine(layers, down: bool, depth: dict, pull: float) -> None:
    """One sweep by depths: each column sorted by where its items would like to be."""
    cs = range(len(layers)) if down else range(len(layers) - 1, -1, -1)
    for c in cs:
        want = _wanted(layers, c, depth, pull)
        layers[c].sort(key=lambda it: (want[it], depth[it]))
        _pin_rows(layers[c])
        y = None
        for it in layers[c]:  # the column packed near where its items want to be
            y = want[it] if y is None else max(want[it], y + it.up + _PACK)
            depth[it] = y
            y += it.down


def _sift(layers, wiring: Wiring, depth: np.ndarray, run: float) -> bool:
    """Move each item of a column to the place in it where the crossings on its two sides
    are fewest (the item put midway between its new neighbours), an element's place paying
    ``run`` for each unit of the vertical wire of its channels.  Whether any moved."""
    moved = False
    for c, column in enumerate(layers):
        for item in list(column):
            if item.row is not None:
                continue
            i = wiring.index[item]
            here, old = column.index(item), depth[i]
            rest = [it for it in column if it is not item]
            ys = [depth[wiring.index[it]] for it in rest]
            slots = [ys[0] - item.down - 1.0] if ys else [old]
            slots += [(a + b) / 2 for a, b in zip(ys, ys[1:])] + ([ys[-1] + item.up + 1.0] if ys else [])
            price = _RUN if item.element is None else run
            best, where = wiring.score(depth, (c - 1, c), price), here
            for q, y in enumerate(slots):
                if q == here:
                    continue
                depth[i] = y
                count = wiring.score(depth, (c - 1, c), price)
                if count < best:
                    best, where = count, q
            if where != here:
                column[:] = rest[:where] + [item] + rest[where:]
                depth[i] = slots[where]
                moved = True
            else:
                depth[i] = old
    return moved


def _runs_through(layers) -> list[list[Item]]:
    """The passing wires of each net through two or more columns in a row."""
    by_net = defaultdict(list)
    for column in layers:
        for it in column:
            if it.element is None:
                by_net[it.net].append(it)
    runs = []
    for items in by_net.values():
        for it in items:
            if runs and runs[-1][-1].net == it.net and runs[-1][-1].col == it.col - 1:
                runs[-1].append(it)
            else:
                runs.append([it])
    return [r for r in runs if len(r) > 1]


def _sift_runs(layers, wiring: Wiring, depth: np.ndarray, run: float) -> bool:
    """Move each net's wire through a row of columns, all its passing wires at once, to the
    height where the crossings and vertical wire (at ``run``, at least what a passing wire
    pays) of the channels on its way are least: one passing wire moved alone would only
    bend its wire.  Whether any moved."""
    moved = False
    price = max(run, _RUN)
    for items in _runs_through(layers):
        at = [wiring.index[it] for it in items]
        old = depth[at].copy()
        ways = range(items[0].col - 1, items[-1].col + 1)
        ys = sorted({float(depth[wiring.index[o]]) for it in items for o in layers[it.col] if o is not it})
        heights = [(a + b) / 2 for a, b in zip(ys, ys[1:])] + ([ys[0] - 1.0, ys[-1] + 1.0] if ys else [])
        best, where = wiring.score(depth, ways, price), None
        for y in heights:
            depth[at] = y
            value = wiring.score(depth, ways, price)
            if value < best - 1e-9:
                best, where = value, y
        if where is None:
            depth[at] = old
            continue
        depth[at] = where
        for it in items:  # into its column's order at its new height
            rest = [o for o in layers[it.col] if o is not it]
            k = sum(1 for o in rest if depth[wiring.index[o]] < where)
            layers[it.col][:] = rest[:k] + [it] + rest[k:]
        moved = True
    return moved


def _by_heights(layers, wiring: Wiring, depth: dict, run: float) -> tuple[int, list, dict]:
    """Pass 2 (see the module's doc) from the present order: (crossings, order, depths) of
    the order with the fewest crossings, each unit of vertical wire counted as ``run`` of one."""
    start = [list(c) for c in layers]
    count, score = _value(wiring, depth, run)
    best = (count, start, depth)
    for pull in _PULLS:
        _restore(layers, start)
        now, stale = dict(depth), 0
        for i in range(_REFINE):
            if score == 0 or stale >= _PATIENCE:
                break
            _refine(layers, i % 2 == 0, dict(now), pull)
            now = depths(layers)
            count, value = _value(wiring, now, run)
            stale += 1
            if value < score:
                best, score, stale = (count, [list(c) for c in layers], now), value, 0
    return best


def _value(wiring: Wiring, depth: dict, run: float) -> tuple[int, float]:
    """The floor of the crossings at ``depth``; and that with each unit of vertical wire
    counted as ``run`` of a crossing."""
    vector = wiring.vector(depth)
    return wiring.least(vector), wiring.score(vector, wiring.channels, run)


def order(layers: list[Column], wiring: Wiring, run: float = 0.0) -> dict[Item, float]:
    """Order the items of every column (in place) for few crossings; their depths.  ``run``:
    what a unit of vertical wire costs, in crossings, in passes 2 and 3 (0: crossings alone)."""
    for column in layers:
        _pin_rows(column)
    best, best_order = _total(layers), [list(c) for c in layers]
    for i in range(_SWEEPS):
        _sweep(layers, down=i % 2 == 0)
        count = _total(layers)
        if count < best:
            best, best_order = count, [list(c) for c in layers]
    _restore(layers, best_order)
    count, saved, depth = _by_heights(layers, wiring, depths(layers), run)
    _restore(layers, saved)
    value = _value(wiring, depth, run)[1]
    steps = [_sift, _sift_runs] if run else [_sift]
    for _ in range(_PATIENCE):
        if count == 0 and not run:
            break
        better = False
        for step in steps:
            if not step(layers, wiring, wiring.vector(depth), run):
                continue
            new = depths(layers)
            new_count, new_value = _value(wiring, new, run)
            if new_count > count or new_value >= value:  # sifting for shorter wires never adds a crossing
                _restore(layers, saved)
                continue
            count, value, depth, saved, better = new_count, new_value, new, [list(c) for c in layers], True
        if not better:
            break
    _restore(layers, saved)
    return depth


def _restore(layers, saved) -> None:
    for c, column in enumerate(saved):
        layers[c][:] = column
