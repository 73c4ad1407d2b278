"""Run guards: no run hangs, overflows or fails without saying why.

The REAC's lamps said when a variable left its range; these guards say when
a *run* leaves the range the solver can carry:

* a **step count** (``max_steps``, default :data:`MAX_STEPS`): the solver's
  accepted steps since IC.  When a run will plainly not finish within it --
  a stiff board under an explicit method, or an operate time far beyond the
  board's time constants -- it stops early, once a tenth of the budget is
  spent and the pace of a segment (over at least a thousand steps of it)
  projects more than ten budgets;
* a **wall-time** limit (``timeout`` seconds since IC, default none) and
  the command's deadline (:mod:`analogsim.deadline`: ``--timeout`` of every
  command, on by default);
* **divergence** (``diverge`` machine units, default :data:`DIVERGE`): an
  integrator beyond it stops the run, naming it, when and what overloaded
  before -- long before the numbers overflow;
* **non-finite values**: a state or derivative that is NaN or infinite names
  the element that produced it and the time;
* a **solver failure** (the step size collapsing) says what the solver was
  integrating, from when to when, and what the board was doing there: a
  blow-up, a stiff set-up, or the largest state.

The checks run once per accepted solver step, called by the solver loop
(:mod:`analogsim.runtime.integrate`), and on every evaluation of the
right-hand side the solver makes, accepted or not (:meth:`RunGuard.watching`:
a count, a look at the clock every :data:`_CLOCK_EVERY` evaluations, a time
that is not a number), so that a solver whose trial steps never end -- a
step of NaN length, a step size that cannot be met -- stops too; the
right-hand side itself keeps its straight-line code.  Before a solver starts,
the derivative there must be finite (:meth:`RunGuard.start`).  Stops are
:class:`~analogsim.errors.RunError` subclasses, one line each.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..deadline import WallTimeError, current
from ..errors import Location, RunError

__all__ = [
    "RunGuard",
    "StepLimitError",
    "WallTimeError",
    "DivergenceError",
    "NonFiniteError",
    "SolverFailure",
    "MAX_STEPS",
    "DIVERGE",
    "MAX_SAMPLES",
    "check_samples",
    "sample_count",
    "GUARD_OPTIONS",
    "profile_budgets",
]

#: Accepted solver steps per run (since IC).  The shipped boards take at most
#: a few thousand; a run that needs more than this is stiff or mis-timed.
MAX_STEPS = 100_000
#: An integrator beyond this many machine units (a millionfold overload) has diverged.
DIVERGE = 1e6
#: Samples one OP phase may record (each is one value per net).
MAX_SAMPLES = 1_000_000
#: The options :class:`RunGuard` takes out of a run's solver settings.
GUARD_OPTIONS = ("max_steps", "timeout", "diverge")
#: Largest board whose Jacobian is estimated for a diagnosis.
_JACOBIAN_STATES = 400
#: Steps of a segment before its pace is projected to the segment's end.
_PACE_STEPS = 1000
#: solve_ivp's explicit methods (their steps stay within the fastest time constant).
_EXPLICIT = {"RK23", "RK45", "DOP853"}
#: Right-hand-side evaluations between two looks at the clock (a power of two).
_CLOCK_EVERY = 64
#: Evaluations without an accepted step after which a solver is stuck (plus 20 per state:
#: an implicit method estimates its Jacobian column by column).
_STUCK = 10_000


class StepLimitError(RunError):
    """The run needs (or would need) more solver steps than allowed."""


class DivergenceError(RunError):
    """An integrator went beyond the divergence level."""


class NonFiniteError(RunError):
    """A state or a derivative became NaN or infinite."""


class SolverFailure(RunError):
    """The solver could not go on (its step size collapsed)."""


@dataclass(frozen=True)
class _Stopped:
    """What :meth:`RunGuard.failure` reads of a solver that stopped."""

    message: str


def sample_count(value, option: str = "samples="):
    """``value`` as a number of samples (None: the default): a whole number, at least 2."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 2:
        raise RunError(f"{option}{value!r}: expected a whole number of samples, at least 2 (the ends of the run)")
    return int(value)


def check_samples(n: int, duration: float) -> None:
    """Refuse a record of more than :data:`MAX_SAMPLES` samples for one phase."""
    if n > MAX_SAMPLES:
        raise RunError(
            f"{n} samples over {duration:g} s of machine time: more than the {MAX_SAMPLES} a run may record; "
            "ask for fewer (--samples)"
        )


def profile_budgets() -> list[str]:
    """Every machine profile's run budgets, one line each (``--help``, docs/reliability.md)."""
    from ..compile.real import STIFF_MAX_STEPS, STIFF_TAU
    from ..deadline import DEFAULT_SECONDS
    from ..machine.profiles import PROFILES

    lines = []
    for profile in PROFILES.values():
        if profile.nonideal is not None and profile.nonideal.bandwidth is not None:
            steps = (f"{STIFF_MAX_STEPS} solver steps a run while its amplifier bandwidth is on (lags faster than "
                     f"{STIFF_TAU:g} s make every set-up stiff; {MAX_STEPS} with --nonideal bandwidth=off)")
        else:
            steps = f"{MAX_STEPS} solver steps a run"
        lines.append(f"{profile.name}: {steps}, divergence beyond {DIVERGE:g} machine units, "
                     f"{DEFAULT_SECONDS:g} s of wall time a command")
    return lines


def _number(value, name: str, positive: bool = True):
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise RunError(f"{name}={value!r}: expected a number") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise RunError(f"{name}={value!r}: expected a positive finite number")
    return v


class RunGuard:
    """The guards of one machine.  ``options`` may hold ``max_steps``,
    ``timeout`` and ``diverge`` (each None for its default; ``max_steps=0``,
    ``diverge=0`` switch that guard off)."""

    def __init__(self, compiled, max_steps=None, timeout=None, diverge=None):
        self.compiled = compiled
        steps = MAX_STEPS if max_steps is None else max_steps
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise RunError(f"max_steps={max_steps!r}: expected a whole number of solver steps (0: no limit)")
        self.max_steps = int(steps) or None
        self.timeout = _number(timeout, "timeout")
        level = DIVERGE if diverge is None else diverge
        self.diverge = None if level == 0 else _number(level, "diverge")
        self._square = self.diverge * self.diverge if self.diverge else math.inf  # (beyond floating point: inf)
        self.overloads = lambda: []  # the machine points this at its overload log
        self.members = 1  # a batched solve (sweep) lays out (states, members), raveled
        self.first_member = 0  # the study's number of the batch's member 0 (a study in blocks)
        self.method = "DOP853"
        self.batch = None  # a batched solve's functions (CompiledBoard.batch), to name a member's fault
        self.note = None  # why a budget is not the default, said in the record and in a stop
        self.evals = 0  # right-hand-side evaluations, accepted steps or not
        self._accepted_at = 0  # ... when the last step was accepted
        self._stuck = _STUCK
        self.reset()

    @classmethod
    def from_options(cls, compiled, solver: dict) -> "RunGuard":
        """A guard from (and taking its options out of) a dict of solver settings."""
        guard = cls(compiled, **{k: solver.pop(k) for k in GUARD_OPTIONS if k in solver})
        guard.method = solver.get("method", guard.method)
        return guard

    # -- the life of a run -------------------------------------------------------------
    def reset(self) -> None:
        """IC: the step count and the clock start again."""
        self.steps = 0
        self.started = time.monotonic()
        self.last_t = None
        self.last_x = None
        self.phase = ("OP", 0.0, 0.0)
        self._segment_start = (0.0, 0)
        self.first_nonfinite = None  # (t, x) of the first non-finite derivative of a solver call
        self._ends, self._deadline = self._wall_limit()

    @contextmanager
    def solving(self, ta: float, tb: float, mode: str = "OP"):
        """Around one solver call: what it integrates (for messages); numpy's
        overflow warnings silenced (the guards report what they mean)."""
        self.phase = (mode, float(ta), float(tb))
        self._segment_start = (float(ta), self.steps)
        self.first_nonfinite = None
        self._ends, self._deadline = self._wall_limit()
        with np.errstate(all="ignore"):
            yield

    def _wall_limit(self):
        """When the run must stop (time.monotonic), and the command's deadline if that is what sets it."""
        ends = self.started + self.timeout if self.timeout is not None else math.inf
        command = current()
        if command is not None and command.ends < ends:
            return command.ends, command
        return ends, None

    def watching(self, rhs):
        """``rhs`` as the solver is to call it: every evaluation counted and the clock
        looked at, whether the step it belongs to is accepted or not."""
        every = _CLOCK_EVERY - 1

        def f(t, x):
            self.evals += 1
            if t != t:  # a step of NaN length: the solver would try it for ever
                raise self._lost()
            if not self.evals & every:
                self._clock(t, x)
            return rhs(t, x)

        return f

    def start(self, fun, t: float, x: np.ndarray) -> None:
        """Before a solver starts at (t, x): the derivative there must be finite
        (from a non-finite one, a solver's first step has no length it can try)."""
        self._stuck = _STUCK + 20 * int(np.size(x))
        self._accepted_at = self.evals
        try:
            with np.errstate(all="ignore"):
                finite = bool(np.isfinite(np.asarray(fun(t, x), dtype=float)).all())
        except Exception:  # (the solver meets it too, and says so)
            return
        if not finite:
            culprit = self._source_of_nonfinite(t, x) or "the derivative"
            raise NonFiniteError(
                f"{culprit} at {self._where(t)}: no solver can start from a value beyond floating point",
                self._location_of(culprit) or self._board_location(),
            )

    def checked(self, rhs):
        """``rhs`` with one check per evaluation: the first non-finite derivative
        (even in a trial step the solver goes on to reject) is kept for the
        diagnosis should the solver fail."""
        reduce = np.add.reduce

        def f(t, x):
            d = rhs(t, x)
            if self.first_nonfinite is None and not math.isfinite(reduce(d, axis=None)):
                if not np.isfinite(d).all():  # (not a sum that overflowed)
                    self.first_nonfinite = (t, np.array(x, dtype=float))
            return d

        return f

    def events(self, events) -> list:
        """The solver's event functions with the step guard added (it never fires)."""
        return [*events, self._event]

    def _event(self, t, x):
        self.step(t, x)
        return 1.0

    # -- the checks, once per accepted step ----------------------------------------------
    def step(self, t: float, x: np.ndarray) -> None:
        self.steps += 1
        self._accepted_at = self.evals
        size = float(np.dot(x, x)) if x.size else 0.0
        if not size < self._square:  # beyond the level, or NaN/inf (or a square that overflowed)
            self._state_fault(t, x)
        self.last_t, self.last_x = t, x
        if self.max_steps is not None:
            if self.steps > self.max_steps:
                raise StepLimitError(self._step_message(t, x, projected=None), self._board_location())
            if self.steps >= self.max_steps // 10 and self.steps % 256 == 0:
                projected = self._projection(t)
                if projected > 10 * self.max_steps:
                    raise StepLimitError(self._step_message(t, x, projected=projected), self._board_location())
        if time.monotonic() > self._ends:
            raise self._late(t, x)

    def _late(self, t, x) -> WallTimeError:
        mode, ta, tb = self.phase
        where = (f"t={t:.6g} s of machine time in {mode} from {ta:g} to {tb:g} s after {self.steps} solver steps"
                 + self._stiffness_hint(t, x))
        if self._deadline is not None:
            return self._deadline.error(f"the run had reached {where}", self._board_location())
        return WallTimeError(
            f"the run took more than its wall-time limit of {self.timeout:g} s (timeout=): it had reached {where}",
            self._board_location(),
        )

    # -- the checks, on every evaluation ----------------------------------------------------
    def _clock(self, t, x) -> None:
        if time.monotonic() > self._ends:
            t_at = self.last_t if self.last_t is not None else t
            raise self._late(t_at, self.last_x if self.last_x is not None else x)
        tried = self.evals - self._accepted_at
        if tried > self._stuck:
            mode, ta, tb = self.phase
            at = self.last_t if self.last_t is not None else t
            raise StepLimitError(
                f"the solver evaluated the board {tried} times without accepting a step, at t={at:.6g} s of machine "
                f"time in {mode} from {ta:g} to {tb:g} s: its step size collapsed or its tolerances cannot be met"
                + self._stiffness_hint(at, self.last_x if self.last_x is not None else x),
                self._board_location(),
            )

    def _lost(self) -> NonFiniteError:
        """The error for a solver whose time became NaN (its step had no length)."""
        t = self.last_t if self.last_t is not None else self.phase[1]
        culprit = self._source_of_nonfinite(t, self.last_x) if self.last_x is not None else None
        why = f"; {culprit} there" if culprit else "; check the tolerances and the first step"
        return NonFiniteError(
            f"the solver's step became NaN after t={t:.6g} s of machine time ({self.phase[0]} from "
            f"{self.phase[1]:g} to {self.phase[2]:g} s){why}",
            self._location_of(culprit) if culprit else self._board_location(),
        )

    def _board_location(self):
        board = self.compiled.board
        loc = board.header_location("operate")
        return loc if loc.line is not None else Location(board.path)

    def _projection(self, t: float) -> float:
        """Steps the run will have taken at the end of this segment, at the segment's pace so far."""
        ta, s0 = self._segment_start
        tb = self.phase[2]
        done = t - ta
        taken = self.steps - s0
        if done <= 0 or taken < _PACE_STEPS:  # too little of this segment to judge its pace
            return 0.0
        return self.steps + taken * (tb - t) / done

    def _state_fault(self, t: float, x: np.ndarray) -> None:
        where = self._where(t)
        bad = ~np.isfinite(x)
        if bad.any():
            i = int(np.nonzero(bad)[0][0])
            el = self._state(i)
            culprit = self._source_of_nonfinite(self.last_t, self.last_x) if self.last_x is not None else None
            more = f"; the first non-finite value came from {culprit}" if culprit and not culprit.startswith(el.designator + " ") else ""
            raise NonFiniteError(f"{el.designator} (net {el.output!r}) became {x[i]} at {where}{more}", el.location)
        if self.diverge is None:
            return
        mag = np.abs(x)
        i = int(np.argmax(mag))
        if mag[i] < self.diverge:
            return  # the sum of squares overflowed, no single state is beyond the level
        el = self._state(i)
        overloads = self.overloads()
        before = ""
        if overloads:
            shown = ", ".join(f"{o.element} at t={o.time:.6g} s" for o in overloads[:3])
            before = f" (overloaded first: {shown}{', ...' if len(overloads) > 3 else ''})"
        raise DivergenceError(
            f"{el.designator} (net {el.output!r}) diverged: it reached {x[i]:+.3g} machine units, beyond the "
            f"divergence level of {self.diverge:g}, at {where}; the run was stopped{before}",
            el.location,
        )

    # -- diagnoses --------------------------------------------------------------------------
    def _state(self, i: int):
        """The integrator of entry ``i`` of the state (a batch holds ``members`` values of each)."""
        return self.compiled.state_elements[i // self.members]

    def _where(self, t: float) -> str:
        mode, ta, tb = self.phase
        return f"t={t:.6g} s of machine time ({mode} from {ta:g} to {tb:g} s)"

    def _source_of_nonfinite(self, t, x) -> str | None:
        """The first element (in the order the network is computed) whose output
        is not finite at (t, x), or the integrator whose input sum is not (in a
        batch, of the first member where one is not)."""
        if self.members != 1:
            return self._member_source_of_nonfinite(t, x)
        compiled = self.compiled
        try:
            with np.errstate(all="ignore"):
                nets = compiled.net_values(t, np.asarray(x, dtype=float))
                deriv = np.asarray(compiled.rhs(t, np.asarray(x, dtype=float)), dtype=float)
        except Exception:  # a diagnosis must never hide the fault it explains
            return None
        drivers = compiled.board.drivers()
        for k, value in enumerate(nets):
            if not np.isfinite(value):
                el = drivers[compiled.net_names[k]]
                return f"{el.designator} (net {compiled.net_names[k]!r}) = {value}"
        for i, value in enumerate(deriv):
            if not np.isfinite(value):
                el = compiled.state_elements[i]
                return f"{el.designator}'s input sum (rate {value})"
        return None

    def _member_source_of_nonfinite(self, t, x) -> str | None:
        """:meth:`_source_of_nonfinite` for a batch (``self.batch``, states raveled state first)."""
        batch, m = self.batch, self.members
        if batch is None:
            return None
        compiled = self.compiled
        try:
            with np.errstate(all="ignore"):
                states = np.asarray(x, dtype=float).reshape(-1, m)
                nets = [np.broadcast_to(np.asarray(v, dtype=float), (m,)) for v in batch.nets(t, states)]
                deriv = np.asarray(batch.rhs(t, states.reshape(-1)), dtype=float).reshape(-1, m)
        except Exception:  # a diagnosis must never hide the fault it explains
            return None
        drivers = compiled.board.drivers()
        for k, values in enumerate(nets):
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                el = drivers[compiled.net_names[k]]
                return f"{el.designator} (net {compiled.net_names[k]!r}) of member {bad[0] + self.first_member} = {values[bad[0]]}"
        for i, rates in enumerate(deriv):
            bad = np.flatnonzero(~np.isfinite(rates))
            if bad.size:
                return f"{compiled.state_elements[i].designator}'s input sum of member {bad[0] + self.first_member} (rate {rates[bad[0]]})"
        return None

    def _fastest_mode(self, t, x) -> complex | None:
        """The eigenvalue of largest magnitude of the Jacobian at (t, x), per machine second."""
        compiled = self.compiled
        n = compiled.n_states
        if x is None or n == 0 or n > _JACOBIAN_STATES or self.members != 1:
            return None
        try:
            with np.errstate(all="ignore"):
                x = np.asarray(x, dtype=float)
                f0 = np.asarray(compiled.rhs(t, x), dtype=float)
                jac = np.empty((n, n))
                for j in range(n):
                    h = 1e-7 * max(1.0, abs(x[j]))
                    xp = x.copy()
                    xp[j] += h
                    jac[:, j] = (np.asarray(compiled.rhs(t, xp), dtype=float) - f0) / h
                if not np.isfinite(jac).all():
                    return None
                lam = np.linalg.eigvals(jac)
        except Exception:  # a diagnosis must never hide the fault it explains
            return None
        k = int(np.argmax(np.abs(lam)))
        return complex(lam[k]) if abs(lam[k]) > 0 else None

    def _stiffness_hint(self, t, x) -> str:
        fast = self._fastest_mode(t, x)
        if fast is None:
            return ""
        tau = 1.0 / abs(fast)
        mode, ta, tb = self.phase
        ratio = (tb - ta) / tau
        explicit = str(getattr(self.method, "__name__", self.method)) in _EXPLICIT
        if ratio > 1e4 and fast.real < -0.1 * abs(fast):
            advice = (
                "; an explicit method must keep its steps that short, an implicit one (--method Radau, BDF or LSODA) need not"
                if explicit else ""
            )
            return (
                f"; the board is stiff: its fastest mode decays with a time constant of {tau:.3g} s, "
                f"{ratio:.3g} times shorter than the run{advice}".replace("inf times shorter", "far shorter")
            )
        if ratio > 1e4:
            times = f"{ratio:.3g} times" if math.isfinite(ratio) else "beyond measure"
            return f"; the run lasts {times} the time constant of the board's fastest mode ({tau:.3g} s)"
        return f"; the board's fastest mode has a time constant of {tau:.3g} s"

    def _step_message(self, t, x, projected) -> str:
        mode, ta, tb = self.phase
        raised = f"; {self.note}" if self.note else ""
        if projected is None:
            head = f"the run took more than {self.max_steps} solver steps (--max-steps{raised})"
        else:
            head = (
                f"the run would take about {projected:.3g} solver steps, more than its limit of {self.max_steps} "
                f"(--max-steps{raised}), at the pace of its first {self.steps}"
            )
        fastest = self._fastest_rate(t, x) if t <= self._segment_start[0] else None  # (no headway at all)
        return (
            f"{head}: it had reached t={t:.6g} s of machine time in {mode} from {ta:g} to {tb:g} s"
            + (fastest[0] if fastest else "")
            + self._stiffness_hint(t, x)
            + "; shorten the run (--until) or raise --max-steps"
        )

    def failure(self, sol, ta: float, tb: float, mode: str = "OP") -> SolverFailure:
        """The error for a solver that gave up (``sol.status < 0``): where, what
        it was integrating, and what the board was doing there."""
        t = self.last_t if self.last_t is not None else ta
        x = self.last_x
        text = f"the solver stopped at t={t:.6g} s of machine time, integrating {mode} from {ta:g} to {tb:g} s: {sol.message}"
        why, location = "", None
        if self.first_nonfinite is not None:  # a value beyond floating point, in a step it tried
            tn, xn = self.first_nonfinite
            culprit = self._source_of_nonfinite(tn, xn)
            if culprit:
                why = f"; {culprit} at t={tn:.6g} s, beyond floating point"
                location = self._location_of(culprit)
        if not why and x is not None:
            culprit = self._source_of_nonfinite(t, x)
            if culprit:
                why = f"; {culprit} (a value beyond floating point)"
                location = self._location_of(culprit)
        if not why and x is not None and np.size(x):
            x = np.asarray(x, dtype=float)
            i = int(np.argmax(np.abs(x)))
            el = self._state(i)
            location = el.location
            why = f"; the largest state there is {el.designator} (net {el.output!r}) at {x[i]:+.3g} machine units"
            if abs(x[i]) > 1e3:
                why += " and climbing: a finite-time blow-up (the step size collapsed as it grew)"
            fastest = self._fastest_rate(t, x)
            if fastest is not None:
                why += fastest[0]
                location = fastest[1].location
            why += self._stiffness_hint(t, x)
        return SolverFailure(text.rstrip(".") + why, location or self._board_location())

    def _fastest_rate(self, t, x):
        """``("; A4 integrates at 1e+303 machine units per second", A4)`` for an absurd
        rate (beyond 1e6 machine units per second) at (t, x), else None."""
        if self.members != 1 or x is None:
            return None
        try:
            with np.errstate(all="ignore"):
                rate = np.abs(np.asarray(self.compiled.rhs(t, np.asarray(x, dtype=float)), dtype=float))
        except Exception:  # a diagnosis must never hide the fault it explains
            return None
        if not rate.size or not np.max(rate) > 1e6:
            return None
        el = self._state(int(np.argmax(rate)))
        return f"; {el.designator} integrates at {np.max(rate):.3g} machine units per second", el

    def solver_error(self, err: Exception, ta: float, tb: float, mode: str = "OP") -> RunError:
        """The error for an exception of the solver itself: a value beyond floating point
        that reached its linear algebra (a diagnosis, as for a failure), else settings it refused."""
        if "infs or NaNs" in str(err):
            return self.failure(_Stopped(f"it met a value beyond floating point ({err})"), ta, tb, mode)
        return RunError(f"solver settings rejected: {err}")

    def _location_of(self, culprit: str):
        designator = culprit.split(" ", 1)[0].split("'", 1)[0]
        for el in self.compiled.board.elements:
            if el.designator == designator:
                return el.location
        return None
