"""One solve for many members: what sweeps and ensembles share.

A batch stacks ``m`` members of one board side by side (``n`` states × ``m``
members, raveled state first) and integrates them together with the batch
right-hand side.  The members share the solver's steps; their overload
lamps (:mod:`analogsim.lamps`) look at every member's watched outputs at the
samples and the step ends, a chunk of steps at a time, and find each
crossing on the recomputed dense output of its step.
"""

from __future__ import annotations

import numpy as np

from .errors import RunError
from .integrate import Integration, Stepper
from .lamps import Lamps, crossing

__all__ = ["BatchSolve", "member_values"]


def member_values(nets, t: np.ndarray, Y: np.ndarray, n: int, m: int, index) -> list[np.ndarray]:
    """Nets ``index`` of every member at times ``t``: for each, an array that
    broadcasts to (len(t), m) (a net every member shares may be (len(t), 1)).

    ``nets`` is a trajectory function ``f(t, x)`` taking ``t`` of shape (P, 1)
    and ``x`` of shape (n, P, m) (per-member constants broadcast on the last axis)."""
    t = np.asarray(t, dtype=float)
    X = Y.reshape(n, m, t.size).transpose(0, 2, 1)
    values = nets(t[:, None], X)
    return [np.asarray(values[k], dtype=float) for k in index]


class BatchSolve:
    """Integrate a batch and keep its lamps.

    ``nets``: the trajectory nets function of the batch (see :func:`member_values`);
    ``index``: the watched nets; ``level``: the overload level; ``record``: the
    nets to record at the samples (:meth:`recorded`), evaluated together with
    the lamps' look at them."""

    def __init__(self, rhs, nets, n: int, members: int, index, level: float, options: dict, guard, record=(), compiled=None):
        try:
            self.stepper = Stepper(**options)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None
        self.rhs, self.nets, self.n, self.m = rhs, nets, n, members
        self.index = np.asarray(index, dtype=int)
        self.level = float(level)
        self.lamps = Lamps(len(self.index), level, members)
        self.guard = guard
        self.compiled = compiled  # to name an element whose output is not finite
        self.record = np.asarray(record, dtype=int)
        self._rows = np.concatenate([self.index, self.record])  # the nets evaluated at every point
        self._recorded: list[tuple[np.ndarray, np.ndarray]] = []

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples so far: times (S,) and the recorded nets, (len(record), S, members)."""
        if not self._recorded:
            return np.zeros(0), np.zeros((self.record.size, 0, self.m))
        return np.concatenate([t for t, _ in self._recorded]), np.concatenate([v for _, v in self._recorded], axis=1)

    def _keep(self, t: np.ndarray, values: list, points: int, columns=None) -> None:
        """Record the samples ``t``: the recorded nets (after the watched ones in
        ``values``, evaluated at ``points`` instants) at ``columns`` of them."""
        rows = values[self.index.size :]
        out = np.empty((len(rows), t.size, self.m))
        for i, v in enumerate(rows):
            full = np.broadcast_to(v, (points, self.m))
            out[i] = full[columns] if columns is not None else full
        self._check_finite(t, out)
        self._recorded.append((t, out))

    def _watched_finite(self, err: FloatingPointError, t) -> RunError:
        k = int(self.index[err.args[0]])
        if self.compiled is None:
            return RunError(f"a watched output became non-finite by t={t[-1]:g} s of machine time")
        net = self.compiled.net_names[k]
        driver = self.compiled.board.drivers()[net]
        return RunError(f"{driver.designator} (net {net!r}) became non-finite by t={t[-1]:g} s of machine time", driver.location)

    def look(self, t: np.ndarray, y: np.ndarray, record: bool = True) -> None:
        """Points that are not the solver's (the start of the run): recorded, and the lamps look."""
        t = np.asarray(t, dtype=float)
        values = member_values(self.nets, t, y, self.n, self.m, self._rows)
        try:
            self.lamps.look(t, values[: self.index.size])
        except FloatingPointError as err:
            raise self._watched_finite(err, t) from None
        if record:
            self._keep(t, values, t.size)

    def _check_finite(self, t: np.ndarray, values: np.ndarray) -> None:
        bad = ~np.isfinite(values)
        if not bad.any():
            return
        r, p, m = (int(i[0]) for i in np.nonzero(bad))
        k = int(self.record[r])
        if self.compiled is None:
            raise RunError(f"member {m}: a net became {values[r, p, m]} at t={t[p]:g} s of machine time")
        net = self.compiled.net_names[k]
        driver = self.compiled.board.drivers()[net]
        raise RunError(
            f"member {m}: {driver.designator} (net {net!r}) became {values[r, p, m]} at t={t[p]:g} s of machine time",
            driver.location,
        )

    def solve(self, t0: float, t1: float, y0: np.ndarray, t_eval: np.ndarray, corners=(), fun=None) -> Integration:
        """From ``t0`` to ``t1`` (``y0`` raveled); raises :class:`RunError` if the solver fails."""
        fun = fun or self.rhs
        try:
            with self.guard.solving(t0, t1):
                run = self.stepper.integrate(fun, t0, t1, y0, t_eval, corners, on_step=self.guard.step, on_steps=self._chunk)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None
        if run.status < 0:
            raise RunError(f"the batched solve stopped at t={run.t_failed:g} s: {run.message}")
        return run

    def _chunk(self, step_t, step_y, t, y) -> None:
        points = np.concatenate([t, step_t])
        order = np.argsort(points, kind="stable")
        Y = np.concatenate([y, step_y], axis=1)[:, order]
        values = member_values(self.nets, points[order], Y, self.n, self.m, self._rows)
        self._keep(t, values, points.size, np.argsort(order, kind="stable")[: t.size])  # where the samples went
        if not self.index.size:
            return
        cache: dict[int, object] = {}

        def refine(w, m, ta, tb):
            i = max(1, min(int(np.searchsorted(step_t, tb, side="left")), step_t.size - 1))
            if i not in cache:  # one recomputed step serves every member crossing in it
                cache[i] = self.stepper.dense_between(self.rhs, step_t[i - 1], step_y[:, i - 1], step_t[i])
            dense, k = cache[i], self.index[w]

            def value(tt):
                x = dense(tt).reshape(self.n, 1, self.m)
                return float(np.broadcast_to(self.nets(np.array([[tt]]), x)[k], (1, self.m))[0, m])


            root = crossing(lambda tt: abs(value(tt)) - self.level, ta, tb)
            self.lamps.at(w, m, root, value(root))
            return root

        try:
            self.lamps.look(points[order], values[: self.index.size], refine)
        except FloatingPointError as err:
            raise self._watched_finite(err, points) from None
