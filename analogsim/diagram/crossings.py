"""Crossings in the channels of a computer diagram, counted from the depths of its items.

In a channel (the room between two columns) every net has a vertical lane; a
net's stub from an item on the left crosses the lane of another net that
lies left of its own if the stub's height is within that net's vertical run,
and a tap into an item on the right crosses the lane of a net right of its
own in the same way.  So the crossings of two nets depend on which lane is
left of the other, and ``cost[a, b]`` counts them with ``a`` on the left.
"""

from __future__ import annotations

import numpy as np

from .items import Column, Item, channel_sides

__all__ = ["Wiring"]

_EPS = 1e-6


class _Channel:
    """The ends of the nets of one channel: their net, item, depth below its axis, side."""

    def __init__(self, layers: list[Column], k: int, index: dict[Item, int]):
        left, right = channel_sides(layers, k)
        names = [n for n in sorted(set(left) | set(right)) if len(left.get(n, ())) + len(right.get(n, ())) >= 2]
        self.names = names
        rows = [(i, index[it], dy, side) for i, n in enumerate(names) for side, ends in ((0, left), (1, right)) for it, dy in ends.get(n, ())]
        a = np.array(rows, dtype=float).reshape(-1, 4)
        self.net, self.item, self.dy, self.side = a[:, 0].astype(int), a[:, 1].astype(int), a[:, 2], a[:, 3].astype(int)
        self.onehot = np.zeros((len(rows), len(names)))
        self.onehot[np.arange(len(rows)), self.net] = 1.0
        # the ends net by net, for the top and bottom of every run in one reduction each
        self._order = np.argsort(self.net, kind="stable")
        self._starts = np.flatnonzero(np.r_[True, np.diff(self.net[self._order]) != 0]) if len(rows) else np.zeros(0, int)

    def ends(self, depth: np.ndarray) -> np.ndarray:
        return depth[self.item] + self.dy

    def _runs(self, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The heights of the ends; the top and bottom of each net's vertical run."""
        y = self.ends(depth)
        if not y.size:
            return y, np.zeros(0), np.zeros(0)
        grouped = y[self._order]  # (every net has two ends or more: none is empty)
        return y, np.minimum.reduceat(grouped, self._starts), np.maximum.reduceat(grouped, self._starts)

    def costs(self, depth: np.ndarray) -> np.ndarray:
        y, lo, hi = self._runs(depth)
        inside = (lo[:, None] + _EPS < y[None, :]) & (y[None, :] < hi[:, None] - _EPS)
        left = (inside & (self.side == 0)[None, :]) @ self.onehot  # left[x, j]: j's stubs in x's run
        right = (inside & (self.side == 1)[None, :]) @ self.onehot
        return left + right.T

    def run(self, depth: np.ndarray) -> float:
        """The length of the nets' vertical runs in the channel."""
        if not len(self.names):
            return 0.0
        _, lo, hi = self._runs(depth)
        return float((hi - lo).sum())

    def least(self, depth: np.ndarray) -> int:
        if len(self.names) < 2:
            return 0
        cost = self.costs(depth)
        both = np.minimum(cost, cost.T)  # symmetric: the pairs above the diagonal are half of the rest
        return int(round((both.sum() - np.trace(both)) / 2))


class Wiring:
    """Every channel's ends, by item (they depend on the columns, not on the order within them)."""

    def __init__(self, layers: list[Column]):
        self.items = [it for col in layers for it in col]
        self.index = {it: i for i, it in enumerate(self.items)}
        self.channels = {k: _Channel(layers, k, self.index) for k in range(-1, len(layers))}

    def vector(self, depth: dict[Item, float]) -> np.ndarray:
        return np.array([depth[it] for it in self.items])

    def ends(self, depth: np.ndarray) -> dict[int, dict[str, dict]]:
        """Channel -> net -> the depths of its ends on the left and on the right, and its run."""
        out = {}
        for k, ch in self.channels.items():
            y = ch.ends(depth)
            nets = {n: {"left": [], "right": []} for n in ch.names}
            for net, side, yy in zip(ch.net, ch.side, y):
                nets[ch.names[net]]["right" if side else "left"].append(float(yy))
            for v in nets.values():
                v["lo"], v["hi"] = min(v["left"] + v["right"]), max(v["left"] + v["right"])
            out[k] = nets
        return out

    def parting(self, k: int, upper: tuple[str, float, int], lower: tuple[str, float, int], depth: dict):
        """The ends (net, height, side: 0 left, 1 right) of channel ``k`` as (item, depth
        below its axis): the upper one first."""
        ch, vector = self.channels[k], self.vector(depth)
        y = ch.ends(vector)
        found = []
        for net, height, side in (upper, lower):
            i = next(
                j for j in range(len(y))
                if ch.names[ch.net[j]] == net and ch.side[j] == side and abs(y[j] - height) < _EPS
            )
            found.append((self.items[ch.item[i]], float(ch.dy[i])))
        return tuple(found)

    def least(self, depth: np.ndarray, channels=None) -> int:
        """A floor of the crossings (each pair of nets in its better order) in ``channels`` (all)."""
        ks = self.channels if channels is None else [k for k in channels if k in self.channels]
        return sum(self.channels[k].least(depth) for k in ks)

    def score(self, depth: np.ndarray, channels, price: float) -> float:
        """The floor of the crossings in ``channels`` and the length of their nets' vertical
        runs, at ``price`` a crossing for each unit of length."""
        ks = [k for k in channels if k in self.channels]
        return sum(self.channels[k].least(depth) + price * self.channels[k].run(depth) for k in ks)
