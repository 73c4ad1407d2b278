"""Statistics over the members of an ensemble, accumulated block by block.

A large ensemble is solved in blocks of members (:mod:`analogsim.runtime.study`);
its record keeps, for every channel at every sample, the count, the mean and
the sum of squared deviations from the mean (``M2``) of the members so far,
not every member's trace.  A block's own moments are taken in two passes over
its members (the mean, then the deviations from it); two sets of moments are
joined with the update of Chan, Golub and LeVeque (1979),

    n = na + nb,   δ = mean_b - mean_a,
    mean = mean_a + δ·nb/n,   M2 = M2_a + M2_b + δ²·na·nb/n,

which loses no more than the two-pass sums do (no difference of large
squares).  The blocks are always the same members (``docs/batches.md``) and
are joined in the order of their members, whatever order they finished in,
so the statistics are the same bytes for any number of workers or chunks.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Moments", "Streamed"]


@dataclass
class Moments:
    """``count`` members; ``mean[channel]`` and ``m2[channel]``, one value a sample (machine units)."""

    count: int = 0
    mean: dict[str, np.ndarray] = field(default_factory=dict)
    m2: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def of(cls, traces: dict[str, np.ndarray]) -> "Moments":
        """The moments of the members' ``traces[channel]`` (members, samples)."""
        count = next(iter(traces.values())).shape[0] if traces else 0
        pairs = {name: _two_pass(x) for name, x in traces.items()}
        return cls(count, {name: p[0] for name, p in pairs.items()}, {name: p[1] for name, p in pairs.items()})

    def join(self, other: "Moments") -> "Moments":
        """The moments of both sets of members (this one's first)."""
        if not self.count:
            return other
        if not other.count:
            return self
        n = self.count + other.count
        mean, m2 = {}, {}
        for name, ma in self.mean.items():
            delta = other.mean[name] - ma
            mean[name] = ma + delta * (other.count / n)
            m2[name] = self.m2[name] + other.m2[name] + delta * delta * (self.count * other.count / n)
        return Moments(n, mean, m2)

    def variance(self, name: str, ddof: int = 1) -> np.ndarray:
        """The members' variance at every sample, machine units squared."""
        return self.m2[name] / (self.count - ddof)


def _two_pass(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each column's mean and sum of squared deviations over the rows of ``x`` (members,
    samples), summed row after row (numpy's order over the outer axis of a C-ordered
    array): the same numbers for a column whether it comes with the others or in a piece
    of them.  A lone column is given a twin, since numpy would sum a single contiguous
    column in another order."""
    x = np.ascontiguousarray(x)
    lone = x.shape[1] == 1
    if lone:
        x = np.repeat(x, 2, axis=1)
    mean = x.mean(axis=0)
    m2 = ((x - mean) ** 2).sum(axis=0)
    return (mean[:1], m2[:1]) if lone else (mean, m2)


class Streamed:
    """The moments of recorded nets as their samples come, and the members' last values:
    what an ensemble's or a sweep's block gives without holding a trace.  The moments are
    the numbers :meth:`Moments.of` gives on the whole traces."""

    def __init__(self, nets: int, members: int):
        self.members = members
        self._mean: list[list[np.ndarray]] = [[] for _ in range(nets)]
        self._m2: list[list[np.ndarray]] = [[] for _ in range(nets)]
        self.last = np.full((nets, members), np.nan)

    def add(self, kept: np.ndarray) -> None:
        """Samples of the nets, ``kept`` (nets, samples, members)."""
        if not kept.shape[1]:
            return
        for i in range(kept.shape[0]):
            mean, m2 = _two_pass(kept[i].T)
            self._mean[i].append(mean)
            self._m2[i].append(m2)
            self.last[i] = kept[i, -1]

    def by_name(self, names: list[str]) -> tuple[Moments, dict[str, np.ndarray]]:
        """(the moments, each net's last value of every member), the nets named in order."""
        mean = {name: np.concatenate(self._mean[i]) if self._mean[i] else np.empty(0) for i, name in enumerate(names)}
        m2 = {name: np.concatenate(self._m2[i]) if self._m2[i] else np.empty(0) for i, name in enumerate(names)}
        return Moments(self.members, mean, m2), {name: self.last[i].copy() for i, name in enumerate(names)}
