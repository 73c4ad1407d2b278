"""One solve for many members: what sweeps and ensembles share.

A batch stacks ``m`` members of one board side by side (``n`` states × ``m``
members, raveled state first) and integrates them together with the batch
right-hand side.  The members share the solver's steps; their overload
lamps (:mod:`analogsim.runtime.lamps`) look at every member's watched outputs at the
samples and the step ends, a chunk of steps at a time, and find each
crossing on the recomputed dense output of its step.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..errors import RunError
from .integrate import Integration, Stepper
from .lamps import Lamps, crossing

__all__ = ["BatchSolve", "BLOCK_VALUES", "Progress"]


#: Values per array the nets are evaluated in (instants × members): operands that stay in
#: the processor's cache and in the allocator's pool cost a third of large ones.
BLOCK_VALUES = 4_000


class Progress:
    """A progress line on stderr for long runs, at most twice a second."""

    def __init__(self, label: str, total: float, enabled: bool = True, stream=None):
        self.label, self.total, self.enabled = label, total, enabled
        self.stream = stream or sys.stderr
        self.start = self.last = time.monotonic()
        self.shown = False

    def update(self, t: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 0.5 or now - self.start < 1.0:
            return
        self.last = now
        self.shown = True
        pct = 100.0 * min(max(t / self.total, 0.0), 1.0) if self.total > 0 else 100.0
        self.stream.write(f"\r{self.label}: {pct:5.1f}% of {self.total:g} s machine time")
        self.stream.flush()

    def done(self) -> None:
        if self.shown:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self.start:.1f} s{' ' * 20}\n")
            self.stream.flush()


class BatchSolve:
    """Integrate a batch and keep its lamps.

    ``nets``: the batch's nets at many instants, ``f(t, x)`` with ``t`` of shape (P, 1) and
    ``x`` (n, P, members) (``CompiledBoard.batch.members``);
    ``index``: the watched nets; ``level``: the overload level; ``record``: the
    nets to record at the samples (:meth:`recorded`), evaluated together with
    the lamps' look at them."""

    def __init__(self, rhs, nets, n: int, members: int, index, level: float, options: dict, guard, record=(), compiled=None,
                 meter: "Progress | None" = None):
        try:
            self.stepper = Stepper(**options)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None
        self.rhs, self.nets, self.n, self.m = rhs, nets, n, members
        self.index = np.asarray(index, dtype=int)
        self.level = float(level)
        self.lamps = Lamps(len(self.index), level, members, defer=True)
        self.guard = guard
        self.compiled = compiled  # to name an element whose output is not finite
        self.meter = meter
        self.record = np.asarray(record, dtype=int)
        self._rows = np.concatenate([self.index, self.record])  # the nets evaluated at every point
        self._recorded: list[tuple[np.ndarray, np.ndarray]] = []

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples so far: times (S,) and the recorded nets, (len(record), S, members)."""
        if not self._recorded:
            return np.zeros(0), np.zeros((self.record.size, 0, self.m))
        return np.concatenate([t for t, _ in self._recorded]), np.concatenate([v for _, v in self._recorded], axis=1)

    def look(self, t: np.ndarray, y: np.ndarray, record: bool = True) -> None:
        """Points that are not the solver's (the start of the run): recorded, and the lamps look."""
        t = np.asarray(t, dtype=float)
        self._points(t, y, np.full(t.size, record), None)

    def _blocks(self, t: np.ndarray, Y: np.ndarray):
        """The nets at the points ``t`` (states ``Y``, (n·m, P)), a block of
        instants at a time (never all at once): yields (start, stop, nets)."""
        n, m, P = self.n, self.m, t.size
        X = Y.reshape(n, m, P)
        step = max(1, BLOCK_VALUES // m)
        for a in range(0, P, step):
            b = min(P, a + step)
            yield a, b, self.nets(t[a:b, None], np.ascontiguousarray(X[:, :, a:b].transpose(0, 2, 1)))

    def _watched(self, values, size: int) -> np.ndarray:
        out = np.empty((self.index.size, size, self.m))
        for i, k in enumerate(self.index):
            out[i] = values[k]  # constants and shared nets broadcast
        return out

    def _points(self, t: np.ndarray, Y: np.ndarray, sample: np.ndarray, refine) -> None:
        """The lamps look at the points ``t`` (states ``Y``) in time order; the
        ones marked ``sample`` are recorded."""
        C, m = self.record.size, self.m
        kept = np.empty((C, int(np.count_nonzero(sample)), m))
        filled = 0
        for a, b, values in self._blocks(t, Y):
            if self.index.size:
                try:
                    self.lamps.look(t[a:b], self._watched(values, b - a), refine)
                except FloatingPointError as err:
                    raise self._watched_finite(err, t[a:b]) from None
            here = sample[a:b]
            count = int(np.count_nonzero(here))
            if C and count:
                for i, k in enumerate(self.record):
                    kept[i, filled : filled + count] = np.broadcast_to(values[k], (b - a, m))[here]
            filled += count
        self._keep(t[sample], kept)

    def _scan(self, t: np.ndarray, Y: np.ndarray, record: bool) -> tuple[np.ndarray, np.ndarray]:
        """The largest |v| of every watched output over the points (any order),
        the watched outputs at the last point, and (``record``) the samples recorded."""
        W, C, m = self.index.size, self.record.size, self.m
        top = np.zeros(W)
        last = np.zeros((W, m))
        kept = np.empty((C, t.size if record else 0, m))
        for a, b, values in self._blocks(t, Y):
            if W:
                watched = self._watched(values, b - a)
                top = np.maximum(top, np.maximum(watched.max(axis=(1, 2)), -watched.min(axis=(1, 2))))
                last = watched[:, -1]
            if record:
                for i, k in enumerate(self.record):
                    kept[i, a:b] = values[k]
        if record:
            self._keep(t, kept)
        return top, last

    def _keep(self, t: np.ndarray, kept: np.ndarray) -> None:
        self._check_finite(t, kept)
        if t.size:
            self._recorded.append((t, kept))

    def _watched_finite(self, err: FloatingPointError, t) -> RunError:
        k = int(self.index[err.args[0]])
        if self.compiled is None:
            return RunError(f"a watched output became non-finite by t={t[-1]:g} s of machine time")
        net = self.compiled.net_names[k]
        driver = self.compiled.board.drivers()[net]
        return RunError(f"{driver.designator} (net {net!r}) became non-finite by t={t[-1]:g} s of machine time", driver.location)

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

    def solve(self, t0: float, t1: float, y0: np.ndarray, t_eval: np.ndarray, corners=()) -> Integration:
        """From ``t0`` to ``t1`` (``y0`` raveled); raises :class:`RunError` if the solver fails."""
        fun = self.rhs
        try:
            with self.guard.solving(t0, t1):
                run = self.stepper.integrate(fun, t0, t1, y0, t_eval, corners, on_step=self._step, on_steps=self._chunk)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None
        if run.status < 0:
            raise RunError(f"the batched solve stopped at t={run.t_failed:g} s: {run.message}")
        return run

    def _step(self, t: float, y: np.ndarray) -> None:
        self.guard.step(t, y)
        if self.meter is not None:
            self.meter.update(t)

    def _chunk(self, step_t, step_y, t, y) -> None:
        # first a scan of the samples and the step ends as they come: in a run without an
        # overload no output passes the level, and the lamps need not put the points in order
        top, _ = self._scan(t, y, record=True)
        top_steps, last = self._scan(step_t, step_y, record=False)
        top = np.maximum(top, top_steps)
        if not np.isfinite(top).all():
            raise self._watched_finite(FloatingPointError(int(np.argmax(~np.isfinite(top)))), step_t)
        if not (top > self.level).any():
            if self.index.size:
                self.lamps.passed(float(step_t[-1]), last)
            return
        points = np.concatenate([t, step_t])
        order = np.argsort(points, kind="stable")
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

        # (the samples are recorded already)
        self._points(points[order], np.concatenate([y, step_y], axis=1)[:, order], np.zeros(points.size, bool), refine)
