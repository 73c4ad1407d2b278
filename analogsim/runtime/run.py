"""Running a compiled board through the machine's modes: IC, OP, HOLD.

OP integrates with one of scipy's solvers (:mod:`analogsim.runtime.integrate`), no
step straddling a *corner*: an instant a function generator driven by a
time base passes a breakpoint, or a noise generator takes a sample.  Boards
with comparators or limiters are solved piece by piece between switching
instants (:mod:`analogsim.runtime.switching`).  Every watched output (amplifiers,
multipliers, function generators) has an overload lamp
(:mod:`analogsim.runtime.lamps`): it lights at the root of ``|v| = 1`` on the dense
output of the step where the output crossed it, not at the nearest sample.
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np

from ..compile import CompiledBoard, compile_board
from ..errors import RunError
from .guard import check_samples, sample_count
from .integrate import Stepper
from .lamps import OVERLOAD_TOLERANCE, Lamps
from ..netlist.ir import Board
from .options import DEFAULT_SOLVER, check_finite, nonfinite, operate_time, refiner, solver_settings
from .peaks import PeakSearch
from .result import Overload, Result, lit_overloads
from .memory import holding
from .switching import Switches

__all__ = ["Machine", "run_board", "run_to_steady_state", "DEFAULT_SOLVER", "OVERLOAD_TOLERANCE"]

class _Watch:
    """The overload lamps of one machine (:mod:`analogsim.runtime.lamps`) and what they are told."""

    def __init__(self, compiled: CompiledBoard):
        self.compiled = compiled
        self.index = np.array([k for _, k in compiled.watched], dtype=int)
        self.names = [d for d, _ in compiled.watched]
        self.lamps = Lamps(len(self.index), compiled.profile.overload)
        self.search = PeakSearch(compiled, self.index)

    def look(self, t: np.ndarray, values: np.ndarray, refine=None, steps=None) -> None:
        """Watched outputs ``values`` (watched, points) at times ``t`` in order."""
        if self.index.size:
            try:
                self.lamps.look(t, values[:, :, None], refine, steps)
            except FloatingPointError as err:  # (the samples' check names it first; a step end can too)
                raise nonfinite(self.compiled, int(self.index[err.args[0]]), float(t[-1])) from None

    def merge(self, other: "_Watch") -> None:
        self.lamps.merge(other.lamps)

    def overloads(self) -> list[Overload]:
        return lit_overloads(self.compiled, self.lamps)


class Machine:
    """A patched machine.  Starts in IC mode; ``op`` and ``hold`` advance it.

    >>> m = board.machine()            # doctest: +SKIP
    >>> m.op(3.0); m.hold(1.0); m.op(3.0)
    >>> result = m.result()
    """

    def __init__(self, compiled: CompiledBoard, samples_per_second: float | None = None, samples: int | None = None, **solver):
        self.compiled = compiled
        # step-count, wall-time and divergence guards (analogsim.runtime.guard): their options leave self.solver
        self.solver, self.guard = solver_settings(compiled, solver)
        self.guard.overloads = self._overloads_so_far
        self.samples = sample_count(samples)  # (0 is not "the default")
        self.samples_per_second = samples_per_second
        self.switches = Switches(compiled)  # comparators, limiters: the solver restarts at each switch
        self._running = None  # (stepper, rhs) while a solve is under way
        self.ic()

    # -- modes -------------------------------------------------------------------------
    def ic(self) -> None:
        """IC (reset) mode: integrators take their initial conditions, the record is cleared."""
        self.mode = "IC"
        self.t = 0.0
        self.x = self.compiled.initial_state()
        self.watch = _Watch(self.compiled)
        self._t: list[np.ndarray] = []
        self._x: list[np.ndarray] = []
        self._held: list[np.ndarray] = []  # the states of the elements with memory at the samples
        self._modes: list[str] = []
        self._remember()
        self._keep(np.array([0.0]), self.x[:, None].copy(), "IC")
        self.guard.reset()
        with self._holding(np.array([0.0])):
            self._check_finite(np.array([0.0]), self.compiled.net_values(np.array([0.0]), self.x[:, None]))
            self.watch.look(np.array([0.0]), self._watched(np.array([0.0]), self.x[:, None]))

    def _remember(self) -> None:
        """The end of IC: the elements with memory take their states from the nets, the
        transport delays hold their inputs' values."""
        memories = self.switches.memories
        if memories:
            memories.lock.states = None  # (their code reads its inputs until they have states)
            memories.begin((self.compiled.nets_point or self.compiled.nets)(self.t, self.x))
        if self.compiled.histories is not None:
            self.compiled.histories.begin(self.t, self.x)

    def _keep(self, t: np.ndarray, x: np.ndarray, mode: str) -> None:
        """Samples join the record."""
        self._t.append(t)
        self._x.append(x)
        self._modes.extend([mode] * t.size)
        memories = self.switches.memories
        if memories:
            self._held.append(memories.at(t))

    def _holding(self, t):
        """The generated code with the elements with memory as they were at the times ``t``."""
        memories = self.switches.memories
        return holding(memories.lock, memories.at(t) if memories else None)

    def op(self, duration: float, samples: int | None = None) -> None:
        """OP mode for ``duration`` machine seconds from the present state."""
        if not (duration > 0 and math.isfinite(duration)):
            raise RunError(f"operate time {duration!r}: expected a positive number of machine seconds")
        self.mode = "OP"
        t0, t1 = self.t, self.t + duration
        n = samples or self.samples or (int(duration * self.samples_per_second) + 1 if self.samples_per_second else 1001)
        check_samples(max(int(n), 2), duration)
        grid = np.linspace(t0, t1, max(int(n), 2))
        corners = self.compiled.segment_times(t0, self.x, t1)
        # the corners join the record, so that a plot shows every breakpoint a table passed
        t_eval = np.union1d(grid[grid > t0], corners) if corners else grid[1:]
        if self.switches:  # the switch positions are settled afresh at each corner
            bounds = [t0, *corners, t1]
            x = self.x
            for ta, tb in zip(bounds, bounds[1:]):
                x = self._segment(ta, tb, x, t_eval[(t_eval > ta) & (t_eval <= tb)])
        else:
            x = self._segment(t0, t1, self.x, t_eval, corners=corners)
        self.t, self.x = t1, x

    def op_until_steady(self, chunk: float, tol: float = 1e-9, max_time: float = 1e5) -> float:
        """OP in chunks of ``chunk`` seconds until the machine is at rest.

        At rest means every integrator's rate ``|dx/dt|`` is below ``tol``
        machine units per second (so every amplifier output has stopped moving).
        Returns the machine time it took; raises :class:`RunError` if the
        machine is still moving after ``max_time`` (a diverging or undamped set-up).
        """
        start = self.t
        clip = self.compiled.profile.clip
        while True:
            rate = float(np.max(np.abs(self.compiled.rhs(self.t, self.x)), initial=0.0))
            size = float(np.max(np.abs(self.x), initial=0.0))
            if size > 1e3:
                raise RunError(
                    f"the frozen set-up diverges: an integrator reached {size:.3g} machine units after "
                    f"{self.t - start:g} s of machine time (no steady state)"
                )
            if rate < tol:
                if clip is not None and size >= clip - 1e-12:
                    raise RunError(
                        f"the machine came to rest with an integrator held at the clip level ({clip:g}) after "
                        f"{self.t - start:g} s: a saturated amplifier, not a steady state"
                    )
                return self.t - start
            if self.t - start >= max_time:
                raise RunError(
                    f"no steady state after {max_time:g} s of machine time: the fastest integrator still "
                    f"moves at {rate:.3g} machine units per second (an unstable or undamped frozen set-up?)"
                )
            self.op(chunk, samples=101)

    def hold(self, duration: float) -> None:
        """HOLD mode: the integrators keep their charge while time passes (on a
        real machine's profile they drift and leak meanwhile: ``compiled.mode_rhs.hold``)."""
        if not (duration >= 0 and math.isfinite(duration)):
            raise RunError(f"hold time {duration!r}: expected a non-negative number of machine seconds")
        self.mode = "HOLD"
        if self.compiled.mode_rhs.hold is not None and duration > 0:
            n = int(duration * self.samples_per_second) + 1 if self.samples_per_second else 101
            t_eval = np.linspace(self.t, self.t + duration, max(n, 2))[1:]
            self.x = self._segment(self.t, self.t + duration, self.x, t_eval, rhs=self.compiled.mode_rhs.hold, mode="HOLD")
            self.t += duration
            return
        self.t += duration
        self._keep(np.array([self.t]), self.x[:, None].copy(), "HOLD")

    def result(self) -> Result:
        t = np.concatenate(self._t)
        x = np.concatenate(self._x, axis=1)
        modes = np.array(self._modes)
        held = np.concatenate(self._held, axis=1) if self._held else None
        result = Result.from_states(self.compiled, t, x, modes, self.watch.overloads(), dict(self.solver), held)
        result.notes.extend(self.compiled.notes)
        if self.guard.note:
            result.notes.append(self.guard.note)
        return result

    # -- repetitive operation ----------------------------------------------------------------
    def repetitive(self, period: float, cycles: int = 10, reset: float = 0.0, samples: int | None = None) -> list[Result]:
        """Repetitive operation: ``cycles`` times IC for ``reset`` seconds, then OP
        for ``period - reset`` seconds, as for a display on an oscilloscope.

        Returns one :class:`Result` per cycle (a sweep: OP only, its time from 0
        at the start of that cycle's OP); the machine's own record
        (:meth:`result`) keeps the whole sequence in machine time.  A machine
        fresh in IC starts its first cycle at once.  On a real machine's
        profile, lags and dielectric-absorption branches keep what the short
        IC did not discharge, so successive sweeps can differ.
        """
        if not (period > 0 and math.isfinite(period)):
            raise RunError(f"repetitive period {period!r}: expected a positive number of machine seconds")
        if not (isinstance(cycles, int) and cycles >= 1):
            raise RunError(f"repetitive cycles {cycles!r}: expected a whole number, at least 1")
        if not (0 <= reset < period and math.isfinite(reset)):
            raise RunError(f"repetitive reset {reset!r}: expected 0 <= reset < period ({period:g} s)")
        master, sweeps = self.watch, []
        for c in range(cycles):
            self.watch = _Watch(self.compiled)
            if not (c == 0 and self.mode == "IC"):
                self._reset_phase(reset)
            t0, x0, first = self.t, self.x.copy(), len(self._t)
            held0 = self.switches.memories.at([t0]) if self.switches.memories else None
            self.op(period - reset, samples=samples)
            t = np.concatenate([[t0], *self._t[first:]])
            x = np.concatenate([x0[:, None], *self._x[first:]], axis=1)
            held = np.concatenate([held0, *self._held[first:]], axis=1) if held0 is not None else None
            shifted = [replace(o, time=o.time - t0, peak_time=o.peak_time - t0) for o in self.watch.overloads()]
            sweep = Result.from_states(self.compiled, t - t0, x, np.array(["OP"] * t.size), shifted, dict(self.solver), held)
            sweep.notes.append(f"repetitive operation: cycle {c + 1} of {cycles}, OP from machine time {t0:g} s")
            sweeps.append(sweep)
            master.merge(self.watch)
        self.watch = master
        return sweeps

    def _reset_phase(self, duration: float) -> None:
        """A short IC: integrators jump to their ICs; on a real machine the lags
        and absorption branches move on meanwhile (``compiled.mode_rhs.reset``)."""
        self.mode = "IC"
        self.x = self.compiled.reset_state(self.x)
        self._keep(np.array([self.t]), self.x[:, None].copy(), "IC")
        if duration > 0:
            rhs = self.compiled.mode_rhs.reset
            if rhs is not None:
                t_eval = np.linspace(self.t, self.t + duration, 51)[1:]
                self.x = self._segment(self.t, self.t + duration, self.x, t_eval, rhs=rhs, mode="IC")
            else:
                self._keep(np.array([self.t + duration]), self.x[:, None].copy(), "IC")
            self.t += duration
        self._remember()

    # -- the solver -----------------------------------------------------------------------
    def _segment(self, ta: float, tb: float, x0: np.ndarray, t_eval: np.ndarray, corners=(), rhs=None, mode: str = "OP") -> np.ndarray:
        """Integrate from ``ta`` to ``tb`` (``t_eval`` ends at ``tb``), record the samples, tell the lamps."""
        compiled = self.compiled
        if compiled.n_states == 0:
            states = np.zeros((0, t_eval.size))
            with self._holding(t_eval):
                values = compiled.net_values(t_eval, states)
            self._check_finite(t_eval, values)
            self.watch.look(t_eval, values[self.watch.index])
        else:
            switching = self.switches if rhs is None and self.switches else None  # (HOLD and IC: no switching)
            with self.guard.solving(ta, tb, mode):
                states = self._solve(rhs or compiled.rhs, ta, tb, x0, t_eval, corners, mode, switching)
        self._keep(t_eval, states, mode)
        return states[:, -1].copy() if states.size else x0

    def _stepper(self) -> Stepper:
        try:
            return Stepper(**self.solver)
        except (ValueError, TypeError) as err:
            raise RunError(f"solver settings rejected: {err}") from None

    def _overloads_so_far(self) -> list[Overload]:
        """The overloads up to the last accepted step (for a run stopped midway)."""
        running = self._running
        if running is None or len(running[0].progress[0]) < 2:
            return self.watch.overloads()
        stepper, fun = running
        step_t = np.array(stepper.progress[0])
        step_y = np.column_stack(stepper.progress[1])
        step_f = np.column_stack(stepper.progress[2])
        saved = copy.deepcopy(self.watch.lamps)  # a look ahead of the run's own: put back after
        try:
            self._look(np.zeros(0), np.zeros((len(self.compiled.net_names), 0)), step_t, step_y,
                       lambda i: stepper.dense_between(fun, step_t[i - 1], step_y[:, i - 1], step_t[i]), _along(step_t, step_y, step_f))
            return self.watch.overloads()
        finally:
            self.watch.lamps = saved

    def _solve(self, fun, ta, tb, x0, t_eval, corners, mode, switching) -> np.ndarray:
        """The solver loop from ``ta`` to ``tb``; then the samples checked and the lamps told."""
        stepper = self._stepper()
        if switching is None:
            self._running = (stepper, fun)
        steps = []
        collect = None if switching is not None else (lambda t, y, st, sy, f: steps.append((t, y, f)))
        guard = self.guard
        try:
            guard.start(fun, ta, x0)
            pasts = self.compiled.histories
            run = stepper.integrate(guard.watching(fun), ta, tb, x0, t_eval, corners, on_step=guard.step, on_steps=collect,
                                    switching=switching, slopes=switching is None,
                                    on_dense=pasts.record if pasts is not None and fun is self.compiled.rhs else None)
        except (ValueError, TypeError) as err:
            raise guard.solver_error(err, ta, tb, mode) from None
        finally:
            self._running = None
            if switching is not None:
                switching.free()
        if run.status < 0:
            if switching is None:  # once more, every derivative checked, to say what went beyond floating point
                try:
                    stepper.integrate(guard.watching(guard.checked(fun)), ta, tb, x0, t_eval, corners)
                except RunError:  # (a diagnosis never hides the failure it explains)
                    pass
            raise guard.failure(run, ta, tb, mode)
        with self._holding(run.t):
            values = self.compiled.net_values(run.t, run.y)
        self._check_finite(run.t, values)
        if switching is None:
            step_t = np.concatenate([t for t, _, _ in steps])
            step_y = np.concatenate([y for _, y, _ in steps], axis=1)
            near = _along(step_t, step_y, np.concatenate([f for _, _, f in steps], axis=1))

            def dense(i):
                return stepper.dense_between(fun, step_t[i - 1], step_y[:, i - 1], step_t[i])
        else:
            step_t, step_y, dense, near = _steps_of(run.pieces)
        self._look(run.t, values, step_t, step_y, dense, near)
        return run.y

    def _look(self, t, values, step_t, step_y, dense, near) -> None:
        """The lamps look at the samples and the step ends together, and inside the
        steps whose bound comes near the level (:mod:`analogsim.runtime.peaks`); a
        crossing is found on the dense output of its step (``dense(i)``: step ``i``,
        from ``step_t[i-1]`` to ``step_t[i]``); ``near(offsets)``: the states at the
        step ends moved by ``offsets`` along their own step."""
        watch = self.watch
        if not watch.index.size:
            return
        screen = watch.search.screen(step_t, watch.lamps.level)
        ends = []
        for tt, y in zip(screen.probed(0, step_t.size), (step_y, near(-screen.back), near(screen.ahead))):
            with self._holding(tt):
                ends.append(self.compiled.net_values(tt, y))
        groups = [(np.arange(watch.index.size), tuple(e[watch.index][:, :, None] for e in ends))]
        screen.add(0, step_t.size, groups, lambda k: tuple(e[k][:, None] for e in ends))
        points = np.concatenate([t, step_t])
        order = np.argsort(points, kind="stable")
        nets = self.compiled.nets_point
        dense = _cached(dense)

        def value(y, tt, k, m):
            if not self.switches.memories:
                return float(nets(tt, y(tt))[k])
            with holding(self.switches.memories.lock, self.switches.memories.at([tt])[:, 0]):
                return float(nets(tt, y(tt))[k])

        def on_step(i):
            y = dense(i)

            def at(tt):
                with self._holding(tt):
                    v = self.compiled.net_values(tt, y(tt))
                return lambda k: v[k][:, None]

            return at

        refine = refiner(watch.lamps, watch.index, step_t, dense, value)
        steps = screen.steps(on_step)
        at_steps = ends[0][watch.index]
        watch.look(points[order], np.concatenate([values[watch.index], at_steps], axis=1)[:, order], refine, steps)

    def _watched(self, t, states) -> np.ndarray:
        if not len(self.watch.index):
            return np.zeros((0, np.size(t)))
        return self.compiled.net_values(t, states)[self.watch.index]

    def _check_finite(self, t: np.ndarray, values: np.ndarray) -> None:
        check_finite(self.compiled, range(len(values)), t, values)


def _steps_of(pieces):
    """The step ends of a switched run's pieces, the dense output of each step, and
    ``near(offsets)`` of :meth:`Machine._look` (on the piece of each step end)."""
    ends = [piece.ts for piece, _ in pieces]
    step_t = np.concatenate(ends)
    step_y = np.concatenate([piece(ts) for (piece, _), ts in zip(pieces, ends)], axis=1)
    owner = np.concatenate([np.full(ts.size, i) for i, ts in enumerate(ends)])
    cut = np.cumsum([0] + [ts.size for ts in ends])

    def near(offsets):
        return np.concatenate([piece(ts + offsets[a:b]) for (piece, _), ts, a, b in zip(pieces, ends, cut, cut[1:])], axis=1)

    return step_t, step_y, lambda i: pieces[owner[i]][0], near


def _along(step_t: np.ndarray, step_y: np.ndarray, step_f: np.ndarray):
    """``near(offsets)`` of :meth:`Machine._look` from the state's rate at each step end."""
    return lambda offsets: step_y + offsets[None, :] * step_f


def _cached(dense):
    """``dense(i)``, each step's dense output recomputed at most once."""
    cache: dict[int, object] = {}

    def once(i):
        if i not in cache:
            cache[i] = dense(i)
        return cache[i]

    return once


def run_board(board: Board, until=None, profile=None, params=None, freeze=None, samples=None, holds=(), **solver) -> Result:
    """IC, then OP until machine time ``until`` (default: the board's ``operate``).

    ``holds`` is a sequence of ``(at, duration)``: HOLD at machine time ``at`` for
    ``duration`` seconds, then OP again; the run still ends at ``until``.
    """
    samples = sample_count(samples)
    compiled = compile_board(board, profile=profile, params=params, freeze=freeze)
    if until is None and freeze:
        return run_to_steady_state(compiled, samples=samples, **solver)
    until = operate_time(board, compiled, until)
    machine = Machine(compiled, samples=samples, **solver)
    now = 0.0
    for at, duration in sorted(holds):
        if not now < at < until:
            raise RunError(f"hold at {at:g} s does not lie inside the run after the previous hold ({now:g} to {until:g} s)")
        machine.op(at - now, samples=_share(samples, at - now, until))
        machine.hold(min(duration, until - at))
        now = machine.t
    if until - now > 0:
        machine.op(until - now, samples=_share(samples, until - now, until))
    return machine.result()


def run_to_steady_state(compiled: CompiledBoard, samples=None, tol: float = 1e-9, max_time: float = 1e5, **solver) -> Result:
    """A frozen run: OP until every integrator is at rest (see :meth:`Machine.op_until_steady`)."""
    board = compiled.board
    chunk = board.operate.value(compiled.params) if board.operate is not None else 10.0
    machine = Machine(compiled, samples=samples, **solver)
    took = machine.op_until_steady(chunk, tol=tol, max_time=max_time)
    result = machine.result()
    frozen = ", ".join(f"{k}={v:g}" for k, v in compiled.freeze.items())
    result.notes.append(
        f"frozen run ({frozen}): steady state after {took:g} s of machine time "
        f"(every integrator rate below {tol:g} machine units per second)"
    )
    return result


def _share(samples, part, whole):
    n = samples or 1001
    share = n * part / whole
    if not math.isfinite(share):  # (a run so long that n·part overflows)
        share = n * (part / whole)
    return max(2, int(round(share)))
