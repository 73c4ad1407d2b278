"""The solver loop: one of scipy's ODE solvers stepped from corner to corner.

A run of the machine is smooth between *corners* -- the instants a function
generator driven by a time base passes a breakpoint, or a noise generator
takes its next sample -- and its right-hand side is continuous across them
(the tables and the noise record are straight lines joined end to end).
So no step may straddle a corner, but nothing needs to start again there:
the solver runs to the corner as its bound, the bound moves on to the next
corner, and the solver goes on with the step size and the last derivative
it had (for the one-step methods; BDF's history and LSODA's bound inside
its Fortran state are started afresh at each corner instead).  A board with
a noise generator has a corner every sample: restarting the solver at each
would cost an initial-step estimate and a fresh start hundreds of times a run.

A board with switches (comparators, limiters, elements with memory) goes
through the same loop with a *switching* object
(:mod:`analogsim.runtime.switching`): after every accepted step its
switching functions are looked at; where one crossed zero the root is found
on the step's dense output (:func:`analogsim.runtime.lamps.crossing`, the
root finder solve_ivp uses for its events), the step ends there, the
switches change over, and a new solver starts from that state.

The loop calls ``on_step(t, y)`` once per accepted step (the run guards:
:mod:`analogsim.runtime.guard`) and keeps what the overload lamps need
(:mod:`analogsim.runtime.lamps`): the state at every step end, and its rate
there (``slopes``: the solver's last derivative, which the explicit methods
keep anyway).  The lamps look at those and at the samples after the solve,
all at once, bound every output over every step from them
(:mod:`analogsim.runtime.peaks`), and find the instant of a crossing, and the
extremes inside a step near the level, on the dense output of its step,
recomputed: a step is a
deterministic function of where it starts and how long it is
(:meth:`Stepper.dense_between`).  Step ends are handed over in chunks
(``on_steps``) so that a long run of a large batch (an ensemble) never holds
all of them.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolution, OdeSolver, Radau, solve_ivp

try:  # the dense outputs of RK23, RK45 and DOP853 (scipy's own module; without it, no shortcut)
    from scipy.integrate._ivp.rk import Dop853DenseOutput, RkDenseOutput
except ImportError:  # pragma: no cover - every scipy since 1.7 has them
    RkDenseOutput = Dop853DenseOutput = None

__all__ = ["Stepper", "Integration", "METHODS"]

#: The methods solve_ivp knows by name.
METHODS = {"RK23": RK23, "RK45": RK45, "DOP853": DOP853, "Radau": Radau, "BDF": BDF, "LSODA": LSODA}
#: Methods that carry on across a corner (one-step methods: their state at a
#: step end is the solution there and, for the explicit ones, its derivative).
_CARRY_ON = (RK23, RK45, DOP853, Radau)
#: Step ends kept before they are handed to ``on_steps`` (values, not bytes: states × steps).
CHUNK_VALUES = 2_000_000
#: Sample values (states × samples) whose interpolation waits to be done all at once.
SAMPLE_VALUES = 200_000


class _Samples:
    """The samples of a run, interpolated on the dense output of the step each lies in.

    One interpolation per step costs more than the step itself on a small
    board (a dense-output call is a dozen numpy operations on a handful of
    numbers), so the polynomials of RK23's, RK45's and DOP853's steps are kept
    and evaluated together, the same polynomials scipy's
    :class:`~scipy.integrate.DenseOutput` evaluates (DOP853's by the same
    element-wise operations in the same order, so to the last bit); any other
    method's dense output is called as it comes."""

    def __init__(self, t_eval: np.ndarray, n: int, window: int | None = None):
        self.t_eval = t_eval
        # None: room for every sample; else for about ``window`` at a time (:meth:`release`)
        self.window = window
        self.values = np.empty((n, t_eval.size if window is None else min(window, t_eval.size)))
        self.offset = 0  # samples before it were handed over and let go
        self._held: list[tuple[RkDenseOutput, int, int]] = []
        self._count = 0
        self._limit = max(1, SAMPLE_VALUES // max(n, 1))

    def take(self, dense, a: int, b: int, now: bool = False) -> None:
        """Samples ``a`` to ``b`` (exclusive) lie in the step of ``dense`` (``now``: interpolated at once)."""
        if b - self.offset > self.values.shape[1]:  # (one step may hold more than the window)
            grown = np.empty((self.values.shape[0], b - self.offset))
            grown[:, : self.values.shape[1]] = self.values
            self.values = grown
        if now or RkDenseOutput is None or type(dense) not in (RkDenseOutput, Dop853DenseOutput):
            self.values[:, a - self.offset : b - self.offset] = dense(self.t_eval[a:b])
            return
        self._held.append((dense, a, b))
        self._count += b - a
        if self._count >= self._limit:
            self.flush()

    def flush(self) -> None:
        """Interpolate every sample held."""
        held, self._held, self._count = self._held, [], 0
        if not held:
            return
        for kind in {type(d) for d, _, _ in held}:
            these = [entry for entry in held if type(entry[0]) is kind]
            counts = np.array([b - a for _, a, b in these])
            step = np.repeat(np.arange(len(these)), counts)
            where = np.concatenate([np.arange(a, b) for _, a, b in these])
            t_old = np.array([d.t_old for d, _, _ in these])[step]
            h = np.array([d.h for d, _, _ in these])[step]
            x = (self.t_eval[where] - t_old) / h
            y_old = np.stack([d.y_old for d, _, _ in these])[step]  # (samples, n)
            if kind is RkDenseOutput:
                order = these[0][0].order
                p = np.cumprod(np.repeat(x[:, None], order + 1, axis=1), axis=1)  # x, x^2, ... as scipy forms them
                Q = np.stack([d.Q for d, _, _ in these])  # (steps, n, order + 1)
                y = h[:, None] * np.einsum("snk,sk->sn", Q[step], p) + y_old
            else:  # DOP853: scipy's nested form, term by term
                F = np.stack([d.F for d, _, _ in these])[step]  # (samples, terms, n)
                x = x[:, None]
                y = np.zeros_like(y_old)
                for i in range(F.shape[1]):
                    y += F[:, F.shape[1] - 1 - i]
                    y *= x if i % 2 == 0 else 1 - x
                y += y_old
            self.values[:, where - self.offset] = y.T

    def between(self, a: int, b: int) -> np.ndarray:
        """Samples ``a`` to ``b`` (exclusive), not let go."""
        return self.values[:, a - self.offset : b - self.offset]

    def held(self, sent: int, done: int) -> bool:
        """Whether the samples taken since ``sent`` fill the window (time to hand them over)."""
        return self.window is not None and done - sent >= self.window

    def release(self, upto: int) -> None:
        """The samples before ``upto`` (all taken so far) were handed over: fresh room for the next."""
        self.values = np.empty((self.values.shape[0], min(self.window or 1, self.t_eval.size - upto)))
        self.offset = upto


@dataclass
class Integration:
    """What one call of :meth:`Stepper.integrate` gives.

    ``t``/``y``: the requested samples (``y`` of shape (n, samples));
    ``status`` 0 (done) or -1 (the solver failed; ``message`` says why, ``t_failed`` where);
    ``steps``: accepted steps; ``nfev``: right-hand-side evaluations;
    ``pieces``: with a switching object, the dense output of each stretch
    between two switching instants (:class:`scipy.integrate.OdeSolution`)
    and the switch positions it was solved with."""

    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    steps: int
    nfev: int
    t_failed: float | None = None
    pieces: list = field(default_factory=list)
    #: the state where the run ended (t1, or where it failed): a run that lets its samples
    #: go (``keep_samples=False``) still tells where it is
    y_end: np.ndarray | None = None


class Stepper:
    """A method and its options (``rtol``, ``atol``, ``first_step``, ``max_step``, ...),
    as :func:`scipy.integrate.solve_ivp` takes them."""

    def __init__(self, method="DOP853", **options):
        if isinstance(method, str):
            if method not in METHODS:
                raise ValueError(f"`method` must be one of {sorted(METHODS)} or an OdeSolver class")
            method = METHODS[method]
        elif not (isinstance(method, type) and issubclass(method, OdeSolver)):
            raise ValueError(f"`method` must be one of {sorted(METHODS)} or an OdeSolver class")
        self.method = method
        self.options = {k: v for k, v in options.items() if v is not None}
        self._carry_on = issubclass(method, _CARRY_ON)
        self.progress: tuple = ([], [], [])

    def integrate(self, fun, t0: float, t1: float, y0: np.ndarray, t_eval: np.ndarray, corners=(), on_step=None, on_steps=None,
                  switching=None, keep_samples: bool = True, slopes: bool = False, on_dense=None,
                  chunk_values: int | None = None) -> Integration:
        """Integrate ``fun`` from ``t0`` to ``t1``, no step straddling a corner.

        ``t_eval``: increasing sample times in ``[t0, t1]``; ``corners``:
        increasing times inside ``(t0, t1)``; ``on_step(t, y)`` at the start,
        after every accepted step and at every restart; ``on_steps(step_t,
        step_y, t, y)`` with the step ends (times, states (n, k)) in chunks,
        each chunk starting where the one before ended (the first at ``(t0,
        y0)``), and the samples taken since the chunk before; ``switching``:
        the switches to stop and change over at (see the module's text);
        ``keep_samples=False``: the samples handed to ``on_steps`` are let go
        (the result's ``y`` holds only those taken after the last chunk);
        ``slopes``: ``on_steps`` takes a fifth argument, the state's rate at every
        step end (the solver's last derivative where it keeps one); where the
        switches change over, the step end comes twice, with the rate before
        and after; ``on_dense(t_old, t, dense)`` after every accepted step, with its
        dense output (a transport delay's past); ``chunk_values``: states × step ends a
        chunk holds at most (default :data:`CHUNK_VALUES`)."""
        t_eval = np.asarray(t_eval, dtype=float)
        grid = t_eval.tolist()  # bisect on a list: no numpy call per step
        bounds = [float(c) for c in corners if t0 < c < t1] + [float(t1)]
        y0 = np.asarray(y0, dtype=float)
        chunk = max(2, (chunk_values or CHUNK_VALUES) // max(y0.size, 1))
        # (a batch's samples, states × members × samples, need not all be held at once)
        sampler = _Samples(t_eval, y0.size, window=None if keep_samples else chunk)
        sent = 0  # samples handed over with a chunk
        step_t, step_y = [float(t0)], [y0]
        solver = self.method(fun, t0, y0, bounds[0], **self.options)
        step_f = [_rate(solver, fun, t0, y0)] if slopes else None
        self.progress = (step_t, step_y, step_f)  # the step ends not yet handed over (a diagnosis may look)
        done = 0  # samples taken
        steps = nfev = 0
        pieces = _Pieces(self.method, switching, t0, y0, t1 - t0)
        if on_step is not None:
            on_step(float(t0), y0)
        b = 0
        while True:
            if solver.status != "running":
                b += 1
                if b == len(bounds):
                    break
                nfev += solver.nfev if not self._carry_on else 0
                solver = self._next_segment(solver, fun, bounds[b])
                continue
            message = solver.step()
            if solver.status == "failed":
                sampler.flush()
                if on_steps is not None:
                    on_steps(*_chunk(step_t, step_y), t_eval[sent:done], sampler.between(sent, done), *_rates(step_f))
                return Integration(
                    t_eval[sampler.offset : done], sampler.between(sampler.offset, done), status=-1, message=str(message),
                    steps=steps, nfev=nfev + solver.nfev, t_failed=float(solver.t), pieces=pieces.done(),
                    y_end=np.array(solver.y, dtype=float),
                )
            t, y = solver.t, solver.y
            steps += 1
            if on_step is not None:
                on_step(t, y)
            dense = fired = None
            if switching is not None:
                dense = solver.dense_output()
                fired = pieces.step(solver.t_old, t, y, dense)
                if fired is not None:
                    t, y = fired, dense(fired)  # the step ends at the switching instant
            if on_dense is not None:
                on_dense(solver.t_old, t, dense if dense is not None else solver.dense_output())
            step_t.append(t)
            step_y.append(y)
            if slopes:
                step_f.append(_rate(solver, fun, t, y) if fired is None else np.asarray(fun(t, y), dtype=float))
            upto = bisect_right(grid, t)
            if upto > done:
                sampler.take(dense or solver.dense_output(), done, upto, now=dense is not None)
                done = upto
            if on_steps is not None and (len(step_t) >= chunk or sampler.held(sent, done)):
                sampler.flush()
                on_steps(*_chunk(step_t, step_y), t_eval[sent:done], sampler.between(sent, done), *_rates(step_f))
                sent = done
                if not keep_samples:
                    sampler.release(sent)
                step_t, step_y = [t], [y]
                step_f = step_f[-1:] if slopes else None
                self.progress = (step_t, step_y, step_f)
            if fired is not None:
                if done == len(grid):  # (the samples end at t1: the switch fell on the run's end)
                    break
                nfev += solver.nfev
                pieces.change(t, y)
                solver = self.method(fun, t, y, bounds[b], **self.options)  # afresh: the right-hand side jumped
                if slopes:  # the same instant again, with the rate the new positions give
                    step_t.append(t)
                    step_y.append(y)
                    step_f.append(_rate(solver, fun, t, y))
                if on_step is not None:
                    on_step(t, y)
        nfev += solver.nfev
        sampler.flush()
        if on_steps is not None and (len(step_t) > 1 or sent < done):
            on_steps(*_chunk(step_t, step_y), t_eval[sent:done], sampler.between(sent, done), *_rates(step_f))
        return Integration(t_eval[sampler.offset : done], sampler.between(sampler.offset, done), status=0, message="",
                           steps=steps, nfev=nfev, pieces=pieces.done(), y_end=np.array(step_y[-1], dtype=float))

    def _next_segment(self, solver: OdeSolver, fun, bound: float) -> OdeSolver:
        if self._carry_on:
            # the same solver, its bound moved on: it keeps its step size and its last derivative
            solver.t_bound = bound
            solver.status = "running"
            return solver
        options = {k: v for k, v in self.options.items() if k != "first_step"}
        return self.method(fun, solver.t, solver.y, bound, **options)

    def dense_between(self, fun, t_old: float, y_old: np.ndarray, t_new: float):
        """The dense output over one accepted step, recomputed from its start:
        the same method from the same state over the same length gives the same step."""
        options = {k: v for k, v in self.options.items() if k != "first_step"}
        sol = solve_ivp(fun, (t_old, t_new), y_old, method=self.method, first_step=t_new - t_old, dense_output=True, **options)
        return sol.sol


def _rate(solver: OdeSolver, fun, t: float, y: np.ndarray) -> np.ndarray:
    """The state's rate at ``(t, y)``: the solver's last derivative where it keeps one
    (the explicit Runge-Kutta methods and Radau), else one more evaluation."""
    f = getattr(solver, "f", None)
    return f if f is not None else np.asarray(fun(t, y), dtype=float)


def _chunk(step_t: list, step_y: list) -> tuple[np.ndarray, np.ndarray]:
    # (states, step ends) as a view of (step ends, states): each state vector stays one piece of memory
    return np.array(step_t), np.array(step_y).T


def _rates(step_f) -> tuple:
    return () if step_f is None else (np.array(step_f).T,)


class _Pieces:
    """The stretches of a switched run between its switching instants: their
    dense outputs, and the switching functions watched over each step."""

    def __init__(self, method, switching, t0: float, y0: np.ndarray, span: float):
        self.switching = switching
        self.alt_segment = method in (BDF, LSODA)  # as solve_ivp joins its steps
        self.pieces: list = []
        if switching is not None:
            switching.begin(t0, y0, span)
            self._start(t0, y0)

    def _start(self, t: float, y: np.ndarray) -> None:
        self.ends, self.dense = [float(t)], []
        self.positions = self.switching.positions()
        self.g = self.switching.events(t, y)

    def step(self, t_old: float, t: float, y: np.ndarray, dense) -> float | None:
        """After an accepted step: the switching instant in it, if a function crossed (else None)."""
        g_new = self.switching.events(t, y)
        root = self.switching.first_crossing(self.g, g_new, dense, t_old, t)
        self.g = g_new
        self.ends.append(float(t) if root is None else root)
        self.dense.append(dense)
        return root

    def _close(self) -> None:
        if self.dense:
            self.pieces.append((OdeSolution(self.ends, self.dense, alt_segment=self.alt_segment), self.positions))

    def change(self, t: float, y: np.ndarray) -> None:
        """The switches that crossed at ``t`` change over; a new stretch starts."""
        self._close()
        self.switching.change(t, y)
        self._start(t, y)

    def done(self) -> list:
        if self.switching is None:
            return []
        self._close()
        self.dense = []
        return self.pieces
