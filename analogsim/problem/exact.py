"""The exact digital solver: the reference every analog run is judged against.

:func:`solve_exact` integrates a :class:`~.model.Problem` in problem units
with :func:`scipy.integrate.solve_ivp` at a tight tolerance.  Two things make
"exact" deserve its name:

* the tolerance is tight and cannot be loosened past :data:`LOOSEST_RTOL`,
  and the absolute tolerance follows each state's estimated maximum, so a
  state that passes through zero keeps its digits;
* the integration restarts at every table corner.  A piecewise-linear
  coefficient has a kink there; a step straddling it would lose the solver's
  order of accuracy, so each segment between corners is a run of its own and
  the dense outputs are stitched together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from ..deadline import check as check_deadline
from ..errors import ProblemError
from .model import Problem

__all__ = [
    "ExactSolution",
    "solve_exact",
    "LOOSEST_RTOL",
    "TIGHTEST_RTOL",
    "ATOL_FACTOR",
    "METHODS",
    "MAX_EVALUATIONS",
    "MAX_NONFINITE",
]

#: The loosest relative tolerance accepted; a reference must be well below any analog error.
LOOSEST_RTOL = 1e-10
#: Below this scipy raises the tolerance itself, with a warning (100 machine epsilons).
TIGHTEST_RTOL = 100 * np.finfo(float).eps
#: Default absolute tolerance of a state: this times its estimated maximum.
ATOL_FACTOR = 1e-13
#: Methods offered: an explicit 8th-order Runge-Kutta, and an implicit one for stiff problems.
METHODS = ("DOP853", "Radau")
#: Right-hand-side evaluations after which a run is abandoned.
MAX_EVALUATIONS = 2_000_000
#: Consecutive non-finite right-hand sides after which a run is abandoned.  A
#: trial stage may overflow once and be rejected; a hundred in a row (about
#: nine rejected steps, the step shrunk a millionfold) is no transient.
MAX_NONFINITE = 100


@dataclass(frozen=True, eq=False)
class ExactSolution:
    """The exact solution of a problem, in problem units.

    Attributes
    ----------
    t : ndarray
        values of the independent variable (``t_eval``, or the solver's steps).
    traces : dict[str, ndarray]
        every derivative 0 .. order of every variable, by name (``"x"``,
        ``"x'"``, ``"x''"``), each of the shape of ``t``, and every output
        (``output NAME = EXPR``) by its name.
    units : dict[str, str]
        unit of each trace and of the independent variable.
    independent : str
        name of the independent variable.
    segments : tuple[tuple[float, float], ...]
        the runs between table corners, in order.
    problem : Problem
        the problem solved (after ``params`` overrides).
    method, rtol, atol, nfev
        how it was solved: method, tolerances (atol per state), evaluations.
    """

    t: np.ndarray
    traces: dict[str, np.ndarray]
    units: dict[str, str]
    independent: str
    segments: tuple[tuple[float, float], ...]
    problem: Problem = field(repr=False)
    method: str = "DOP853"
    rtol: float = 1e-11
    atol: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    nfev: int = 0
    _dense: tuple = field(default=(), repr=False)

    def __call__(self, t) -> dict[str, np.ndarray]:
        """Every trace at ``t`` (float or array inside the range), from the stitched dense output."""
        t = np.asarray(t, dtype=float)
        start, stop = self.segments[0][0], self.segments[-1][1]
        _check_inside(t, start, stop, self.problem)
        flat = t.reshape(-1)
        states = _dense_states(self._dense, self.segments, flat)
        traces = _traces(self.problem, flat, states)
        return {name: value.reshape(t.shape) for name, value in traces.items()}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.traces[name]


class _TooManyEvaluations(Exception):
    pass


class _NonFinite(Exception):
    def __init__(self, t, y):
        self.t, self.y = t, y


def solve_exact(
    problem: Problem,
    t_eval: Sequence[float] | np.ndarray | None = None,
    rtol: float = 1e-11,
    atol: float | Sequence[float] | None = None,
    params: Mapping[str, float] | None = None,
    *,
    method: str = "DOP853",
    max_evaluations: int = MAX_EVALUATIONS,
) -> ExactSolution:
    """Solve ``problem`` over its independent range to a tight tolerance.

    Parameters
    ----------
    problem : Problem
    t_eval : array_like, optional
        where to report the solution (inside the range, nondecreasing);
        default: the solver's own steps, corners included.
    rtol : float
        relative tolerance, at most :data:`LOOSEST_RTOL` (1e-10).
    atol : float or array_like, optional
        absolute tolerance, one value or one per state; default
        :data:`ATOL_FACTOR` times each state's estimated maximum (where a
        maximum is not given: times the largest of 1 and the initial
        magnitudes of that variable's derivatives).
    params : mapping, optional
        param overrides, as :meth:`Problem.with_params`.
    method : {"DOP853", "Radau"}
        Radau for stiff problems.
    max_evaluations : int
        right-hand-side evaluations after which the run is abandoned.

    Returns
    -------
    ExactSolution

    Raises
    ------
    ProblemError
        for a tolerance looser than 1e-10 or otherwise invalid, an unknown
        method, ``t_eval`` outside the range, or a failure of the solver
        (naming the segment and where it stopped).
    """
    if not isinstance(problem, Problem):
        raise ProblemError(f"solve_exact needs a Problem, got {type(problem).__name__}")
    if params:
        problem = problem.with_params(**dict(params))
    rtol = _check_rtol(rtol, problem)
    if method not in METHODS:
        raise ProblemError(f"unknown method {method!r}: expected one of {', '.join(METHODS)}", problem.location)
    atol_v = _atol(problem, atol)
    ind = problem.independent
    edges = [ind.start, *problem.breakpoints().tolist(), ind.stop]
    segments = tuple(zip(edges[:-1], edges[1:]))
    t_eval_a = None if t_eval is None else _check_t_eval(t_eval, problem)

    count = [0]
    nonfinite = [0, None]  # length of the current streak, and where it began

    def fun(t, y):
        count[0] += 1
        if count[0] > max_evaluations:
            raise _TooManyEvaluations
        if not count[0] & 255:  # the command's wall-clock budget (analogsim.deadline)
            check_deadline(f"the exact solver ({method}) had reached {ind.name} = {float(t):.6g} of {ind.start:g} to "
                           f"{ind.stop:g} after {count[0]} evaluations of the right-hand side", problem.location)
        d = problem.rhs(t, y)
        if np.isfinite(d).all():
            nonfinite[0] = 0
        else:
            if nonfinite[0] == 0:
                nonfinite[1] = (t, np.array(y, copy=True))
            nonfinite[0] += 1
            if nonfinite[0] >= MAX_NONFINITE:
                raise _NonFinite(*nonfinite[1])
        return d

    y = problem.initial_state()
    dense, ts, ys = [], [], []
    for i, (a, b) in enumerate(segments):
        sol = _run_segment(fun, a, b, y, method, rtol, atol_v, problem, count, max_evaluations)
        dense.append(sol.sol)
        skip = 1 if i else 0  # a segment starts where the previous ended
        ts.append(sol.t[skip:])
        ys.append(sol.y[:, skip:])
        y = sol.y[:, -1]

    if t_eval_a is None:
        t = np.concatenate(ts)
        states = np.concatenate(ys, axis=1)
    else:
        t = t_eval_a
        states = _dense_states(tuple(dense), segments, t)
    if not np.all(np.isfinite(states)):
        raise ProblemError(
            f"the exact solver ({method}) produced non-finite values while solving {ind.name} "
            f"from {ind.start!r} to {ind.stop!r}", problem.location
        )
    return ExactSolution(
        t=t,
        traces=_traces(problem, t, states),
        units=problem.units(),
        independent=ind.name,
        segments=segments,
        problem=problem,
        method=method,
        rtol=rtol,
        atol=atol_v,
        nfev=count[0],
        _dense=tuple(dense),
    )


def _run_segment(fun, a, b, y0, method, rtol, atol, problem, count, max_evaluations):
    name = problem.independent.name
    doing = f"the exact solver ({method}) integrating {name} from {a!r} to {b!r}"
    # a right side that is not finite where the segment starts can never recover
    if not np.all(np.isfinite(problem.rhs(a, y0))):
        raise _nonfinite_error(doing, problem, a, y0)
    try:
        # trial stages may overflow and be rejected; numpy need not warn about it
        with np.errstate(all="ignore"):
            sol = solve_ivp(
                fun, (a, b), y0, method=method, rtol=rtol, atol=atol, dense_output=True,
                vectorized=(method == "Radau"),
            )
    except _TooManyEvaluations:
        hint = "; the problem may be stiff: try method='Radau'" if method == "DOP853" else ""
        raise ProblemError(
            f"{doing}: gave up after {max_evaluations} evaluations of the right-hand side{hint}", problem.location
        ) from None
    except _NonFinite as err:
        raise _nonfinite_error(doing, problem, err.t, err.y) from None
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
        raise ProblemError(f"{doing}: {err}", problem.location) from None
    if sol.status != 0:
        where = float(sol.t[-1]) if sol.t.size else a
        raise ProblemError(f"{doing}: stopped at {name} = {where!r}: {sol.message}", problem.location)
    if not np.all(np.isfinite(sol.y)):
        raise ProblemError(f"{doing}: the solution became non-finite (NaN or overflow)", problem.location)
    return sol


def _nonfinite_error(doing: str, problem: Problem, t, y) -> ProblemError:
    y = np.asarray(y, dtype=float).reshape(len(problem.state_names()), -1)[:, 0]
    state = ", ".join(f"{n} = {float(v):.6g}" for n, v in zip(problem.state_names(), y))
    return ProblemError(
        f"{doing}: the right-hand side is not finite (NaN or infinite) at {problem.independent.name} = "
        f"{float(t):.9g}, {state}; check the equations for square roots or logarithms of negative values, "
        "division by zero, or overflow",
        problem.location,
    )


def _check_rtol(rtol, problem: Problem) -> float:
    try:
        value = float(rtol)
    except (TypeError, ValueError):
        raise ProblemError(f"rtol={rtol!r}: expected a number", problem.location) from None
    if not math.isfinite(value) or value > LOOSEST_RTOL:
        raise ProblemError(
            f"rtol={rtol!r} is looser than {LOOSEST_RTOL:g}: the exact solver is the reference for "
            f"analog runs and needs rtol <= {LOOSEST_RTOL:g}",
            problem.location,
        )
    if value < TIGHTEST_RTOL:
        raise ProblemError(
            f"rtol={rtol!r} is below {TIGHTEST_RTOL:.3g} (100 machine epsilons), which floating point cannot deliver",
            problem.location,
        )
    return value


def _atol(problem: Problem, atol) -> np.ndarray:
    n = len(problem.state_names())
    if atol is None:
        out = []
        for v in problem.variables.values():
            fallback = max([1.0, *(abs(x) for x in v.initial)])
            out.extend(ATOL_FACTOR * (v.maxima[k] if v.maxima[k] is not None else fallback) for k in range(v.order))
        return np.array(out)
    try:
        arr = np.array(atol, dtype=float)
    except (TypeError, ValueError):
        raise ProblemError(f"atol={atol!r}: expected a number or one per state", problem.location) from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise ProblemError(
            f"atol={atol!r}: expected a positive number, or {n} of them for {', '.join(problem.state_names())}",
            problem.location,
        )
    return arr


def _check_inside(t: np.ndarray, start: float, stop: float, problem: Problem) -> None:
    if not np.all(np.isfinite(t)):
        raise ProblemError("t_eval holds NaN or infinite values", problem.location)
    # a hair of slack: start + k*step can land an ulp past the end
    slack = 1e-12 * max(abs(start), abs(stop), stop - start)
    if t.size and (t.min() < start - slack or t.max() > stop + slack):
        raise ProblemError(
            f"t_eval from {float(t.min())!r} to {float(t.max())!r} leaves the range {start!r} .. {stop!r} of "
            f"{problem.independent.name!r}",
            problem.location,
        )


def _check_t_eval(t_eval, problem: Problem) -> np.ndarray:
    try:
        t = np.array(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise ProblemError("t_eval: expected an array of numbers", problem.location) from None
    if t.ndim != 1:
        raise ProblemError(f"t_eval of shape {t.shape}: expected a one-dimensional array", problem.location)
    _check_inside(t, problem.independent.start, problem.independent.stop, problem)
    if np.any(np.diff(t) < 0):
        raise ProblemError("t_eval must be nondecreasing", problem.location)
    return t


def _dense_states(dense: tuple, segments, t: np.ndarray) -> np.ndarray:
    edges = np.array([a for a, _ in segments] + [segments[-1][1]])
    # a corner belongs to the segment that starts there (both agree to rounding)
    which = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(segments) - 1)
    n = dense[0](edges[0]).shape[0]
    out = np.empty((n, t.size))
    for i in np.unique(which):
        mask = which == i
        a, b = segments[i]
        out[:, mask] = dense[i](np.clip(t[mask], a, b)).reshape(n, -1)
    return out


def _traces(problem: Problem, t: np.ndarray, states: np.ndarray) -> dict[str, np.ndarray]:
    """States plus the highest derivative of each variable (from the right-hand side)."""
    d = problem.rhs(t, states) if t.size else np.zeros_like(states)
    traces: dict[str, np.ndarray] = {}
    row = 0
    for v in problem.variables.values():
        for k, name in enumerate(v.derivative_names()):
            traces[name] = states[row + k] if k < v.order else d[row + v.order - 1]
        row += v.order
    if problem.outputs:  # algebraic outputs (output NAME = EXPR), from the same states
        traces.update(problem.output_values(t, states) if t.size else {n: np.zeros(0) for n in problem.outputs})
    return {name: np.array(value, dtype=float) for name, value in traces.items()}
