"""One solve for many members: what sweeps and ensembles share.

A batch stacks ``m`` members of one board side by side (``n`` states × ``m``
members, raveled state first) and integrates them together with the batch
right-hand side.  The members share the solver's steps; their overload
lamps (:mod:`analogsim.runtime.lamps`) look at every member's watched outputs at the
samples and the step ends, a chunk of steps at a time, and inside the steps
whose bound comes near the level (:mod:`analogsim.runtime.peaks`), and find
each crossing on the recomputed dense output of its step.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..errors import RunError
from .integrate import Integration, Stepper
from .lamps import Lamps
from .memory import MemberSwitching, holding
from .options import check_finite, nonfinite, refiner
from .peaks import PeakSearch, clear
from .result import channels_of, lit_overloads, record_fields
from .stats import Streamed

__all__ = ["BatchSolve", "BLOCK_VALUES", "CHUNK_VALUES", "Progress", "run_members"]


#: Values per array the nets are evaluated in (instants × members): operands that stay in
#: the processor's cache and in the allocator's pool cost a third of large ones.
BLOCK_VALUES = 4_000
#: Values per array the step ends are screened in (instants × members, three instants a step end).
SCREEN_VALUES = 50_000
#: States × step ends a chunk of a batch's steps holds (:meth:`Stepper.integrate`): an eighth of a
#: single run's, so that a block of an ensemble works in about sixty megabytes (docs/batches.md);
#: the chunks are not seen in the numbers.
CHUNK_VALUES = 250_000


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
    the lamps' look at them; ``samples``: how many it will record (room for
    them is laid out at once, in the record's final layout); ``stream``: the recorded nets
    are not kept but summed up as they come (:class:`~analogsim.runtime.stats.Streamed`:
    each sample's moments over the members, and the members' last values)."""

    def __init__(self, rhs, nets, n: int, members: int, index, level: float, options: dict, guard, record, compiled,
                 meter: "Progress | None" = None, samples: int = 0, stream: bool = False):
        try:
            self.stepper = Stepper(**options)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None
        self.rhs, self.nets, self.n, self.m = rhs, nets, n, members
        self.index = np.asarray(index, dtype=int)
        self.level = float(level)
        self.lamps = Lamps(len(self.index), level, members, defer=True)
        self.search = PeakSearch(compiled, self.index)
        self.guard = guard
        self.compiled = compiled  # to name an element whose value is not finite
        self.meter = meter
        self.record = np.asarray(record, dtype=int)
        self.switching = None  # every member's elements with memory (analogsim.runtime.memory), if any
        self._times = np.empty(samples)
        self.streamed = Streamed(self.record.size, members) if stream else None
        # (recorded nets, members, samples); a streamed record holds none
        self._record = np.empty((self.record.size, members, 0 if stream else samples))
        self._filled = 0

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples so far: times (S,) and the recorded nets, (len(record), members, S)."""
        return self._times[: self._filled], self._record[:, :, : self._filled]

    def drain(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples so far, as :meth:`recorded` (copies), and room for the next ones: a
        caller that solves a long run piece by piece keeps only a piece's samples."""
        times, record = (a.copy() for a in self.recorded())
        self._filled = 0
        return times, record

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
            with self._holding(t[a:b]):
                values = self.nets(t[a:b, None], np.ascontiguousarray(X[:, :, a:b].transpose(0, 2, 1)))
            yield a, b, values

    def _holding(self, t):
        """The generated code with every member's elements with memory as they were at the times ``t``."""
        memories = self.switching.memories if self.switching else None
        return holding(memories.lock if memories else None, memories.at(t) if memories else None)

    def _watched(self, values, size: int) -> np.ndarray:
        out = np.empty((self.index.size, size, self.m))
        for i, k in enumerate(self.index):
            out[i] = values[k]  # constants and shared nets broadcast
        return out

    def _points(self, t: np.ndarray, Y: np.ndarray, sample: np.ndarray, refine, steps=None) -> None:
        """The lamps look at the points ``t`` (states ``Y``) in time order, and inside
        the ``steps`` they lie on; the ones marked ``sample`` are recorded."""
        C, m = self.record.size, self.m
        kept = np.empty((C, int(np.count_nonzero(sample)), m))
        watched = np.empty((self.index.size, t.size, m))
        filled = 0
        for a, b, values in self._blocks(t, Y):
            watched[:, a:b] = self._watched(values, b - a)
            here = sample[a:b]
            count = int(np.count_nonzero(here))
            if C and count:
                for i, k in enumerate(self.record):
                    kept[i, filled : filled + count] = np.broadcast_to(values[k], (b - a, m))[here]
            filled += count
        if self.index.size:
            try:
                self.lamps.look(t, watched, refine, steps)
            except FloatingPointError as err:
                raise nonfinite(self.compiled, int(self.index[err.args[0]]), float(t[-1])) from None
        self._keep(t[sample], kept)

    def _scan(self, t: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """The samples ``t`` (states ``Y``) recorded, and the largest |v| of every watched
        output over them (in any order)."""
        W, C, m = self.index.size, self.record.size, self.m
        top = np.zeros(W)
        kept = np.empty((C, t.size, m))
        for a, b, values in self._blocks(t, Y):
            if W:
                watched = self._watched(values, b - a)
                top = np.maximum(top, np.maximum(watched.max(axis=(1, 2)), -watched.min(axis=(1, 2))))
            for i, k in enumerate(self.record):
                kept[i, a:b] = values[k]
        self._keep(t, kept)
        return top

    def _keep(self, t: np.ndarray, kept: np.ndarray) -> None:
        check_finite(self.compiled, self.record, t, kept, self.guard.first_member)
        a, b = self._filled, self._filled + t.size
        if b > self._times.size:  # more than the samples announced: room for them
            grow = b - self._times.size
            self._times = np.concatenate([self._times, np.empty(grow)])
            if self.streamed is None:
                self._record = np.concatenate([self._record, np.empty(self._record.shape[:2] + (grow,))], axis=2)
        self._times[a:b] = t
        if self.streamed is None:
            self._record[:, :, a:b] = kept.transpose(0, 2, 1)
        else:
            self.streamed.add(kept)
        self._filled = b

    def solve(self, t0: float, t1: float, y0: np.ndarray, t_eval: np.ndarray, corners=()) -> Integration:
        """From ``t0`` to ``t1`` (``y0`` raveled); raises :class:`RunError` if the solver fails."""
        fun = self.rhs
        self.guard.batch = self.compiled.batch  # (to name the member whose value is not finite)
        try:
            with self.guard.solving(t0, t1):
                self.guard.start(fun, t0, y0)
                run = self.stepper.integrate(self.guard.watching(fun), t0, t1, y0, t_eval, corners, on_step=self._step,
                                             on_steps=self._chunk, switching=self.switching, keep_samples=False, slopes=True,
                                             chunk_values=CHUNK_VALUES)
        except (ValueError, TypeError) as err:
            raise self.guard.solver_error(err, t0, t1) from None
        if run.status < 0:
            raise RunError(f"the batched solve stopped at t={run.t_failed:g} s: {run.message}")
        return run

    def _step(self, t: float, y: np.ndarray) -> None:
        self.guard.step(t, y)
        if self.meter is not None:
            self.meter.update(t)

    def _chunk(self, step_t, step_y, t, y, step_f) -> None:
        # first a scan of the samples and the step ends as they come: in a run without an
        # overload no output passes the level, nor any step's bound, and the lamps need not
        # put the points in order
        top = self._scan(t, y)
        top_steps, last, screen = self._screen(step_t, step_y, step_f)
        top = np.maximum(top, top_steps)
        if not np.isfinite(top).all():
            raise nonfinite(self.compiled, int(self.index[int(np.argmax(~np.isfinite(top)))]), float(step_t[-1]))
        if not (top > self.level).any() and screen.clear:
            if self.index.size:
                self.lamps.passed(float(step_t[-1]), last)
            return
        dense = self._dense(step_t, step_y)
        steps = screen.steps(lambda i: self._on_step(step_t, dense(i)))
        points = np.concatenate([t, step_t])
        order = np.argsort(points, kind="stable")
        n, m, nets = self.n, self.m, self.nets

        def value(y, tt, k, member):
            x = y(tt).reshape(n, 1, m)
            with self._holding(np.array([tt])):
                return float(np.broadcast_to(nets(np.array([[tt]]), x)[k], (1, m))[0, member])

        refine = refiner(self.lamps, self.index, step_t, dense, value)
        # (the samples are recorded already)
        self._points(points[order], np.concatenate([y, step_y], axis=1)[:, order], np.zeros(points.size, bool), refine, steps)

    def _screen(self, step_t, step_y, step_f):
        """The largest |v| of every watched output at the step ends, the outputs at the last,
        and the screen of the steps (:class:`~analogsim.runtime.peaks.Screen`), a block of
        step ends at a time (each block's first the one before's last)."""
        W, S, n, m = self.index.size, step_t.size, self.n, self.m
        screen = self.search.screen(step_t, self.level, m)
        top, last = np.zeros(W), np.zeros((W, m))
        span = max(2, SCREEN_VALUES // (3 * m))
        Ys, Fs = (z.reshape(n, m, S).transpose(0, 2, 1) for z in (step_y, step_f))  # (states, step ends, members)
        for a in range(0, max(S - 1, 1), span - 1):
            b = min(S, a + span)
            k = b - a
            # the step ends and their offsets in one evaluation
            X = np.empty((n, 3 * k, m))
            Y, F = Ys[:, a:b], Fs[:, a:b]
            X[:, :k] = Y
            np.multiply(F, -screen.back[a:b, None], out=X[:, k : 2 * k])
            X[:, k : 2 * k] += Y
            np.multiply(F, screen.ahead[a:b, None], out=X[:, 2 * k :])
            X[:, 2 * k :] += Y
            t = np.concatenate(screen.probed(a, b))
            with self._holding(t):
                values = self.nets(t[:, None], X)

            def row(net, values=values, k=k):
                v = _columns(values[net], 3 * k)
                return v[:k], v[k : 2 * k], v[2 * k :]

            ra, rb = (float(r.max(initial=0.0)) for r in screen.ratios(a, b))
            scratch = {width: np.empty((k, width)) for width in (1, m)}
            near: dict[int, list] = {}  # the outputs a look at the members' largest terms does not clear, by width
            for w, net in enumerate(self.index):
                ends = row(int(net))
                v = ends[0]
                size = max(v.max(), -v.min())
                top[w] = max(top[w], size)
                last[w] = v[-1]
                if not clear(*ends, ra, rb, screen.level, scratch[v.shape[1]], size):
                    near.setdefault(v.shape[1], []).append((w, ends))
            groups = [([w for w, _ in rows], tuple(np.stack([e[j] for _, e in rows]) for j in range(3))) for rows in near.values()]
            screen.add(a, k, groups, row)
        return top, last, screen

    def _dense(self, step_t, step_y):
        """``dense(i)``: the dense output of step ``i`` of a chunk, recomputed at most once."""
        memories = self.switching.memories if self.switching else None
        cache: dict[int, object] = {}

        def dense(i):
            if i not in cache:
                held = memories.at(step_t[i : i + 1])[:, 0] if memories else None  # each member's states over the step
                with holding(memories.lock if memories else None, held):
                    cache[i] = self.stepper.dense_between(self.rhs, step_t[i - 1], step_y[:, i - 1], step_t[i])
            return cache[i]

        return dense

    def _on_step(self, step_t, y):
        """``at`` of :meth:`PeakSearch.peaks` on the dense output ``y`` of a step."""
        n, m = self.n, self.m

        def at(tt):
            X = np.ascontiguousarray(y(tt).reshape(n, m, tt.size).transpose(0, 2, 1))
            with self._holding(tt):
                values = self.nets(tt[:, None], X)
            return lambda k: np.broadcast_to(values[k], (tt.size, m))

        return at


def _columns(value, size: int) -> np.ndarray:
    """A net of the batch code at ``size`` instants as (instants, columns): one column
    for a net every member shares, a column a member otherwise."""
    v = np.asarray(value, dtype=float)
    if v.ndim < 2:  # a number, or one per member
        v = np.broadcast_to(v.reshape(1, -1), (size, v.size))
    return v


def run_members(compiled, board, x0: np.ndarray, until: float, t_eval: np.ndarray, corners, options: dict, guard,
                meter: Progress, sample_start: bool = True, traces: bool = True) -> dict:
    """IC, then OP to ``until`` for the members of a sweep's or an ensemble's
    compile, in one batched solve: ``x0`` (n, members) their initial states,
    ``t_eval`` the sample times after 0 (``sample_start``: 0 is one too),
    ``corners`` every member's.  Gives the fields of the record
    (:class:`~analogsim.runtime.result.Result`) that every batch has; ``traces=False``:
    no member's trace is held, and ``streamed`` (:class:`~analogsim.runtime.stats.Streamed`)
    has each sample's moments and the members' last values instead."""
    if compiled.histories is not None:
        raise RunError(
            "a transport delay reads the past of one run: a sweep or an ensemble of a board with a delay is "
            "not available (run the members one at a time, --set)"
        )
    n, m = x0.shape
    channels = channels_of(board, compiled.net_names)
    record = [compiled.net_index(c.net) for c in channels]
    solve = BatchSolve(compiled.batch.rhs, compiled.batch.members, n, m, [k for _, k in compiled.watched],
                       compiled.profile.overload, options, guard, record, compiled, meter=meter,
                       samples=t_eval.size + int(sample_start), stream=not traces)
    y0 = x0.reshape(-1)
    switching = MemberSwitching(compiled, m)
    if switching:  # the end of IC: every member's elements with memory take their states
        switching.start(0.0, y0)
        solve.switching = switching
    solve.look(np.array([0.0]), y0[:, None], record=sample_start)
    if n:
        solve.solve(0.0, until, y0, t_eval, corners)
    else:  # no integrators: the nets follow the time base alone
        solve.look(t_eval, np.zeros((0, t_eval.size)))
    meter.done()
    t, values = solve.recorded()
    streamed = solve.streamed.by_name([c.name for c in channels]) if solve.streamed is not None else None
    return dict(
        members=m, t=t, streamed=streamed,
        traces={c.name: values[i] for i, c in enumerate(channels)} if traces else None,  # (members, samples), each contiguous
        overloads=lit_overloads(compiled, solve.lamps, members=True), modes=np.where(t > 0.0, "OP", "IC"),
        profile=compiled.profile.name, solver=options, **record_fields(board, channels),
    )
