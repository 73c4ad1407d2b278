"""A linear programme written row by row, solved by HiGHS (the layering and the placement)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import coo_matrix

__all__ = ["Programme", "Infeasible"]


class Infeasible(RuntimeError):
    """A programme whose rows no point meets (wires asked to part that cannot)."""

#: A small cost on every first variable: what a programme leaves free goes left, or up.
_TIGHT = 1e-3


class Programme:
    """Minimise ``cost · x`` subject to rows ``sum(coef * x) >= bound``; the first
    variables have the given bounds, those added later their own."""

    def __init__(self, bounds: list[tuple]):
        self.cost = [_TIGHT] * len(bounds)
        self.bounds = list(bounds)
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []

    def variable(self, cost: float, low: float | None = None) -> int:
        self.cost.append(cost)
        self.bounds.append((low, None))
        return len(self.cost) - 1

    def at_least(self, terms, bound: float) -> None:
        r = len(self.rhs)
        for j, coef in terms:
            self.rows.append(r)
            self.cols.append(j)
            self.vals.append(-coef)
        self.rhs.append(-bound)

    def solve(self) -> np.ndarray:
        n = len(self.cost)
        if not self.rhs:
            return np.array([lo if lo is not None else 0.0 for lo, _ in self.bounds])
        a = coo_matrix((self.vals, (self.rows, self.cols)), shape=(len(self.rhs), n)).tocsr()
        res = linprog(np.array(self.cost), A_ub=a, b_ub=np.array(self.rhs), bounds=self.bounds, method="highs")
        if not res.success:
            raise Infeasible(f"diagram layout: {res.message}")
        return res.x
