"""Running a compiled board through the machine's modes: IC, OP, HOLD.

OP integrates with :func:`scipy.integrate.solve_ivp`, split into segments at
the times a function generator driven by a time base passes a breakpoint
(so no step straddles a corner).  Every watched output (amplifiers,
multipliers, function generators) has a solver event at ``|v| = 1``: the
overload lamp lights at the root the solver finds, not at the nearest sample.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.integrate import solve_ivp

from .compile import CompiledBoard, compile_board
from .errors import RunError
from .guard import NonFiniteError, RunGuard, check_samples
from .netlist.ir import Board
from .result import Overload, Result
from .switching import Switches, solve_switched

__all__ = ["Machine", "run_board", "run_to_steady_state", "DEFAULT_SOLVER"]

#: An output must pass one machine unit by more than this to light its lamp:
#: a variable scaled to reach exactly full scale does not overload by rounding.
OVERLOAD_TOLERANCE = 1e-9

#: Defaults tight enough for 1e-6 machine units on the shipped boards.
DEFAULT_SOLVER = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12}


class _OverloadWatch:
    """Event functions for every watched output, sharing one evaluation of the
    network per (t, x), and keeping each output's running peak."""

    def __init__(self, compiled: CompiledBoard):
        self.compiled = compiled
        self.level = compiled.profile.overload
        self.index = np.array([k for _, k in compiled.watched], dtype=int)
        self.names = [d for d, _ in compiled.watched]
        self.peak = np.zeros(len(self.index))
        self.peak_time = np.zeros(len(self.index))
        self.first: dict[int, float] = {}
        self._t = None
        self._x = None
        self._values = None
        self._seen_t: list[float] = []
        self._seen_v: list[np.ndarray] = []
        nets = compiled.nets_point or compiled.nets
        index = self.index
        self._evaluate = lambda t, x: np.array(nets(t, x), dtype=float)[index]
        self.events = [self._event(j) for j in range(len(self.index))]

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        # solve_ivp hands the same (t, y) to every event function of a step:
        # evaluate the network once for all of them
        if t is not self._t or x is not self._x:
            if self._x is None or t != self._t or not np.array_equal(x, self._x):
                self._values = self._evaluate(t, x)
                self._seen_t.append(t)
                self._seen_v.append(self._values)
            self._t, self._x = t, x
        return self._values

    def forget_after(self, t: float) -> None:
        """Drop what the events looked at beyond ``t``: past a switching instant the
        solver was still integrating the switches' old positions (analogsim.switching)."""
        keep = [i for i, seen in enumerate(self._seen_t) if seen <= t]
        self._seen_t = [self._seen_t[i] for i in keep]
        self._seen_v = [self._seen_v[i] for i in keep]

    def flush(self) -> None:
        """Fold the points the events looked at (solver steps, roots) into the peaks."""
        if self._seen_t:
            self.observe(np.array(self._seen_t), np.array(self._seen_v).T)
            self._seen_t, self._seen_v = [], []

    def observe(self, t: np.ndarray, values: np.ndarray) -> None:
        """Fold samples (rows: watched outputs, columns: times) into the peaks."""
        if values.size == 0:
            return
        mag = np.abs(values)
        j = np.argmax(mag, axis=1)
        best = mag[np.arange(len(j)), j]
        better = best > np.abs(self.peak)
        self.peak = np.where(better, values[np.arange(len(j)), j], self.peak)
        self.peak_time = np.where(better, t[j], self.peak_time)
        for w in np.nonzero(best > self.level)[0]:
            if w not in self.first:
                over = np.nonzero(mag[w] > self.level)[0][0]
                self.first[int(w)] = float(t[over])

    def _event(self, j: int):
        level, values = self.level, self.values

        def event(t, x):
            return abs(values(t, x)[j]) - level

        event.direction = 1.0
        return event

    def crossed(self, j: int, t: float) -> None:
        if j not in self.first or t < self.first[j]:
            self.first[j] = float(t)

    def merge(self, other: "_OverloadWatch") -> None:
        """Fold another watch of the same board (one cycle of repetitive operation) into this one."""
        other.flush()
        better = np.abs(other.peak) > np.abs(self.peak)
        self.peak = np.where(better, other.peak, self.peak)
        self.peak_time = np.where(better, other.peak_time, self.peak_time)
        for j, t in other.first.items():
            self.crossed(j, t)

    def overloads(self) -> list[Overload]:
        self.flush()
        out = []
        for j, t in sorted(self.first.items(), key=lambda kv: kv[1]):
            if abs(self.peak[j]) <= self.level + OVERLOAD_TOLERANCE:
                continue  # touching the level (an event fires on 0 -> 0), or rounding: no lamp
            k = self.index[j]
            out.append(
                Overload(
                    element=self.names[j],
                    net=self.compiled.net_names[k],
                    time=t,
                    peak=float(self.peak[j]),
                    peak_time=float(self.peak_time[j]),
                    clipped=self.compiled.profile.clip is not None and abs(self.peak[j]) >= self.compiled.profile.clip - 1e-12,
                )
            )
        return out


class Machine:
    """A patched machine.  Starts in IC mode; ``op`` and ``hold`` advance it.

    >>> m = board.machine()            # doctest: +SKIP
    >>> m.op(3.0); m.hold(1.0); m.op(3.0)
    >>> result = m.result()
    """

    def __init__(self, compiled: CompiledBoard, samples_per_second: float | None = None, samples: int | None = None, **solver):
        self.compiled = compiled
        hint = getattr(compiled, "solver_hint", None) or {}  # e.g. an implicit method for stiff lags
        self.solver = {**DEFAULT_SOLVER, **hint, **{k: v for k, v in solver.items() if v is not None}}
        # step-count, wall-time and divergence guards (analogsim.guard): their options leave self.solver
        self.guard = RunGuard.from_options(compiled, self.solver)
        self.guard.overloads = lambda: self.watch.overloads()
        self.samples = samples
        self.samples_per_second = samples_per_second
        self.switches = Switches(compiled)  # comparators, limiters: the solver restarts at each switch
        self.ic()

    # -- modes -------------------------------------------------------------------------
    def ic(self) -> None:
        """IC (reset) mode: integrators take their initial conditions, the record is cleared."""
        self.mode = "IC"
        self.t = 0.0
        self.x = self.compiled.initial_state()
        self.watch = _OverloadWatch(self.compiled)
        self._t: list[np.ndarray] = [np.array([0.0])]
        self._x: list[np.ndarray] = [self.x[:, None].copy()]
        self._modes: list[str] = ["IC"]
        self.watch.observe(np.array([0.0]), self._watched(np.array([0.0]), self.x[:, None]))
        self.guard.reset()
        self._check_finite(np.array([0.0]), self.compiled.net_values(np.array([0.0]), self.x[:, None]))

    def op(self, duration: float, samples: int | None = None) -> None:
        """OP mode for ``duration`` machine seconds from the present state."""
        if not (duration > 0 and math.isfinite(duration)):
            raise RunError(f"operate time {duration!r}: expected a positive number of machine seconds")
        self.mode = "OP"
        t0, t1 = self.t, self.t + duration
        n = samples or self.samples or (int(duration * self.samples_per_second) + 1 if self.samples_per_second else 1001)
        check_samples(max(int(n), 2), duration)
        grid = np.linspace(t0, t1, max(int(n), 2))
        bounds = [t0, *self.compiled.segment_times(t0, self.x, t1), t1]
        x = self.x
        for ta, tb in zip(bounds, bounds[1:]):
            inside = grid[(grid > ta) & (grid <= tb)]
            if inside.size == 0 or inside[-1] != tb:
                inside = np.append(inside, tb)
            x = self._segment(ta, tb, x, inside)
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
        real machine's profile they drift and leak meanwhile: ``compiled.hold_rhs``)."""
        if not (duration >= 0 and math.isfinite(duration)):
            raise RunError(f"hold time {duration!r}: expected a non-negative number of machine seconds")
        self.mode = "HOLD"
        if getattr(self.compiled, "hold_rhs", None) is not None and duration > 0:
            n = int(duration * self.samples_per_second) + 1 if self.samples_per_second else 101
            t_eval = np.linspace(self.t, self.t + duration, max(n, 2))[1:]
            self.x = self._segment(self.t, self.t + duration, self.x, t_eval, rhs=self.compiled.hold_rhs, mode="HOLD")
            self.t += duration
            return
        self.t += duration
        self._t.append(np.array([self.t]))
        self._x.append(self.x[:, None].copy())
        self._modes.append("HOLD")

    def result(self) -> Result:
        t = np.concatenate(self._t)
        x = np.concatenate(self._x, axis=1)
        modes = np.array(self._modes)
        result = Result.from_states(self.compiled, t, x, modes, self.watch.overloads(), dict(self.solver))
        result.notes.extend(getattr(self.compiled, "notes", None) or [])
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
            self.watch = _OverloadWatch(self.compiled)
            if not (c == 0 and self.mode == "IC"):
                self._reset_phase(reset)
            t0, x0, first = self.t, self.x.copy(), len(self._t)
            self.op(period - reset, samples=samples)
            t = np.concatenate([[t0], *self._t[first:]])
            x = np.concatenate([x0[:, None], *self._x[first:]], axis=1)
            shifted = [replace(o, time=o.time - t0, peak_time=o.peak_time - t0) for o in self.watch.overloads()]
            sweep = Result.from_states(self.compiled, t - t0, x, np.array(["OP"] * t.size), shifted, dict(self.solver))
            sweep.notes.append(f"repetitive operation: cycle {c + 1} of {cycles}, OP from machine time {t0:g} s")
            sweeps.append(sweep)
            master.merge(self.watch)
        self.watch = master
        return sweeps

    def _reset_phase(self, duration: float) -> None:
        """A short IC: integrators jump to their ICs; on a real machine the lags
        and absorption branches move on meanwhile (``compiled.reset_rhs``)."""
        self.mode = "IC"
        self.x = self.compiled.reset_state(self.x)
        self._t.append(np.array([self.t]))
        self._x.append(self.x[:, None].copy())
        self._modes.append("IC")
        if duration <= 0:
            return
        rhs = getattr(self.compiled, "reset_rhs", None)
        if rhs is not None:
            t_eval = np.linspace(self.t, self.t + duration, 51)[1:]
            self.x = self._segment(self.t, self.t + duration, self.x, t_eval, rhs=rhs, mode="IC")
        else:
            self._t.append(np.array([self.t + duration]))
            self._x.append(self.x[:, None].copy())
            self._modes.append("IC")
        self.t += duration

    # -- the solver -----------------------------------------------------------------------
    def _segment(self, ta: float, tb: float, x0: np.ndarray, t_eval: np.ndarray, rhs=None, mode: str = "OP") -> np.ndarray:
        compiled = self.compiled
        if compiled.n_states == 0:
            states = np.zeros((0, t_eval.size))
        else:
            events = self.guard.events(self.watch.events)  # + the step guard (never fires)
            try:
                with self.guard.solving(ta, tb, mode):
                    if rhs is not None:  # HOLD or IC on a real machine: integrator inputs disconnected
                        sol = solve_ivp(self.guard.checked(rhs), (ta, tb), x0, t_eval=t_eval, events=events, **self.solver)
                    elif self.switches:
                        sol = solve_switched(self.switches, ta, tb, x0, t_eval, events, self.solver, forget=self.watch.forget_after)
                    else:
                        sol = solve_ivp(self.guard.checked(compiled.rhs), (ta, tb), x0, t_eval=t_eval, events=events, **self.solver)
            except (ValueError, TypeError) as err:
                raise RunError(f"solver settings rejected: {err}") from None
            if sol.status < 0:
                raise self.guard.failure(sol, ta, tb, mode)  # what it was integrating, and why it failed
            for j, times in enumerate(sol.t_events):
                if len(times):
                    self.watch.crossed(j, float(times[0]))
            states = sol.y
        values = self.compiled.net_values(t_eval, states)
        self._check_finite(t_eval, values)
        self.watch.flush()
        self.watch.observe(t_eval, values[self.watch.index])
        self._t.append(t_eval)
        self._x.append(states)
        self._modes.extend([mode] * t_eval.size)
        return states[:, -1].copy() if states.size else x0

    def _watched(self, t, states) -> np.ndarray:
        if not len(self.watch.index):
            return np.zeros((0, np.size(t)))
        return self.compiled.net_values(t, states)[self.watch.index]

    def _check_finite(self, t: np.ndarray, values: np.ndarray) -> None:
        bad = ~np.isfinite(values)
        if bad.any():
            col = int(np.nonzero(bad.any(axis=0))[0][0])
            k = int(np.nonzero(bad[:, col])[0][0])
            driver = self.compiled.board.drivers()[self.compiled.net_names[k]]
            raise NonFiniteError(
                f"{driver.designator} (net {self.compiled.net_names[k]!r}) became {values[k, col]} at "
                f"t={t[col]:g} s of machine time",
                driver.location,
            )


def run_board(board: Board, until=None, profile=None, params=None, freeze=None, samples=None, holds=(), **solver) -> Result:
    """IC, then OP until machine time ``until`` (default: the board's ``operate``).

    ``holds`` is a sequence of ``(at, duration)``: HOLD at machine time ``at`` for
    ``duration`` seconds, then OP again; the run still ends at ``until``.
    """
    compiled = compile_board(board, profile=profile, params=params, freeze=freeze)
    if until is None and freeze:
        return run_to_steady_state(compiled, samples=samples, **solver)
    if until is None:
        if board.operate is None:
            raise RunError("the board has no `operate` time; give --until", board.header_location("operate"))
        until = board.operate.value(compiled.params)
    if not (until > 0 and math.isfinite(until)):
        raise RunError(f"operate time {until!r}: expected a positive number of machine seconds", board.header_location("operate"))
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
    return max(2, int(round(n * part / whole)))
