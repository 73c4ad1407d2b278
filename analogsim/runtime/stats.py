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

__all__ = ["Moments"]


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
        mean = {name: x.mean(axis=0) for name, x in traces.items()}
        m2 = {name: ((x - mean[name]) ** 2).sum(axis=0) for name, x in traces.items()}
        return cls(count, mean, m2)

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
