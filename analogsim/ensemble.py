"""Ensembles: one board, many independent noise realizations, one vectorized solve.

A Monte Carlo study on the machine of the period was a long series of runs
with the noise generator left running.  The emulator stacks the members side
by side (``n`` states × ``members``) and integrates them together: the batch
right-hand side is compiled with ``ensemble=members`` (see
:func:`analogsim.compile.compile_board`), which gives every noise generator a
record per member (member 0 is the record a single run of the board gets; see
:mod:`analogsim.elements.noise`).  Everything else -- pots, tables, time
base -- is shared.

The solve is split at the same segment boundaries as a single run (function
generator breakpoints crossed by a time base, noise sample instants), so each
member is an exact solution of the board for its own record.

Overloads are reported per member.  Every watched output has a solver event
on its largest ``|v| - 1`` over the members, which stops nothing but gives
the root where the first member of a segment reaches full scale; besides,
every watched output of every member is looked at on the samples and at
every segment end (at least every noise sample).  Each
:class:`MemberOverload` names the member, the element, when it was first
seen beyond full scale (the event root when an event found it, else the
first sample or segment end beyond) and its peak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.stats import chi2

from .compile import CompiledBoard, compile_board
from .errors import RunError
from .guard import RunGuard
from .netlist.ir import Board
from .result import Record
from .run import DEFAULT_SOLVER

__all__ = ["MemberOverload", "EnsembleResult", "run_ensemble", "DEFAULT_SAMPLES", "MAX_MEMBERS"]

#: Samples of every member over the run when neither ``t_eval`` nor ``samples`` is given.
DEFAULT_SAMPLES = 201
#: Members of one ensemble at most (memory: states × members × samples).
MAX_MEMBERS = 100_000


@dataclass(frozen=True)
class MemberOverload:
    """One lit overload lamp in one member of an ensemble."""

    member: int
    element: str
    net: str
    time: float
    peak: float
    peak_time: float

    def to_dict(self) -> dict:
        return {"member": self.member, "element": self.element, "net": self.net, "time": self.time,
                "peak": self.peak, "peak_time": self.peak_time}

    def __str__(self) -> str:
        return (
            f"OVERLOAD member {self.member}: {self.element} (net {self.net!r}) at t={self.time:.9g} s: "
            f"peak {self.peak:+.6g} at t={self.peak_time:.6g} s"
        )


@dataclass(kw_only=True)
class EnsembleResult(Record):
    """The record of an ensemble: ``traces[channel]`` of shape (members, samples),
    machine units; ``t`` machine seconds; ``problem_traces()`` of the same shape."""

    members: int
    overloads: list[MemberOverload]

    def _channel(self, name: str) -> np.ndarray:
        if name not in self.traces:
            raise RunError(f"the ensemble has no channel {name!r} (channels: {', '.join(self.traces)})")
        return self.traces[name] * self.scales[name]

    def mean(self, name: str) -> np.ndarray:
        """Ensemble mean of a channel at each sample, problem units."""
        return self._channel(name).mean(axis=0)

    def variance(self, name: str, ddof: int = 1) -> np.ndarray:
        """Ensemble variance of a channel at each sample, problem units squared."""
        return self._channel(name).var(axis=0, ddof=ddof)

    def variance_band(self, name: str, confidence: float = 0.99) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sample variance and the two-sided ``confidence`` band for the true variance.

        For ``M`` independent Gaussian members, ``(M-1) s²/σ²`` is χ² with ``M-1``
        degrees of freedom, so ``[(M-1)s²/χ²_{1-α/2}, (M-1)s²/χ²_{α/2}]`` covers σ²
        with probability ``confidence``.
        """
        if not 0 < confidence < 1:
            raise RunError(f"confidence must lie in (0, 1), got {confidence}")
        s2 = self.variance(name)
        dof = self.members - 1
        alpha = 1.0 - confidence
        return s2, dof * s2 / chi2.ppf(1.0 - alpha / 2, dof), dof * s2 / chi2.ppf(alpha / 2, dof)

    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "profile": self.profile,
            "members": self.members,
            "t_end": float(self.t[-1]),
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }


def run_ensemble(
    board: Board,
    members: int,
    until: float | None = None,
    t_eval=None,
    samples: int | None = None,
    profile=None,
    params: dict | None = None,
    **solver,
) -> EnsembleResult:
    """IC, then OP for ``until`` machine seconds, for ``members`` noise realizations at once.

    Parameters
    ----------
    board : Board
    members : int
        Ensemble size, 2 to :data:`MAX_MEMBERS`.
    until : float, optional
        Machine seconds of OP (default: the board's operate time).
    t_eval : array_like, optional
        Machine times to record (within ``[0, until]``); default ``samples``
        even points (:data:`DEFAULT_SAMPLES`).
    profile, params
        As :meth:`Board.run`.
    **solver
        ``solve_ivp`` options (default :data:`analogsim.run.DEFAULT_SOLVER`).

    Returns
    -------
    EnsembleResult

    Raises
    ------
    RunError
        For a bad ensemble size, operate time or ``t_eval``, or a failed solve.
    """
    if isinstance(members, bool) or not isinstance(members, (int, np.integer)) or not 2 <= members <= MAX_MEMBERS:
        raise RunError(f"an ensemble needs 2 to {MAX_MEMBERS} members, got {members!r}")
    members = int(members)
    single = compile_board(board, profile=profile, params=params)
    batch = compile_board(board, profile=profile, params=params, ensemble=members)
    until = _operate_time(board, single, until)
    grid = _grid(t_eval, samples, until)
    notes = []
    if batch.nets_ensemble is None:
        notes.append("the board has no noise generator: every member runs the same record")
    nets = batch.nets_ensemble or batch.nets
    x0 = single.initial_state()
    n = single.n_states
    hint = getattr(batch, "solver_hint", None) or {}
    if hint.get("method") and not solver.get("method"):
        raise RunError(
            f"the {batch.profile.name} profile's fast amplifier lags make this set-up stiff: an ensemble of "
            f"{members} members would take hours; run the ensemble on a profile without them (e.g. ideal), "
            "or give a solver method= to try anyway"
        )
    options = {**DEFAULT_SOLVER, **{k: v for k, v in solver.items() if v is not None}}
    guard = RunGuard.from_options(single, options)  # step-count, wall-time, divergence guards (analogsim.guard)
    guard.members = members
    notes += list(getattr(single, "notes", ()) or ())
    watch = _EnsembleWatch(batch, nets, members)
    bounds = [0.0, *single.segment_times(0.0, x0, until), until]
    y = np.repeat(x0[:, None], members, axis=1).reshape(-1)
    kept_t, kept_v = [], []
    channel_index = _channel_nets(board, batch)
    if 0.0 in grid:
        values = watch.look(0.0, y.reshape(n, members))
        kept_t.append(0.0)
        kept_v.append(values[channel_index])
    for ta, tb in zip(bounds, bounds[1:]):
        inside = grid[(grid > ta) & (grid <= tb)]
        points = inside if inside.size and inside[-1] == tb else np.append(inside, tb)
        if n:
            try:
                with guard.solving(ta, tb):
                    sol = solve_ivp(batch.rhs_batch, (ta, tb), y, t_eval=points, events=guard.events(watch.events or []), **options)
            except (ValueError, TypeError) as err:
                raise RunError(f"solver settings rejected: {err}") from None
            if sol.status < 0:
                raise RunError(f"the ensemble's solve stopped at t={sol.t[-1] if sol.t.size else ta:g} s: {sol.message}")
            for j, (times, ys) in enumerate(zip(sol.t_events or (), sol.y_events or ())):
                for tc, yc in zip(times, ys):
                    watch.root(j, float(tc), yc.reshape(n, members))
            states = sol.y
        else:
            states = np.zeros((0, points.size))
        for j, tt in enumerate(points):
            values = watch.look(float(tt), states[:, j].reshape(n, members))
            if j < inside.size:
                kept_t.append(float(tt))
                kept_v.append(values[channel_index])
        if n:
            y = states[:, -1].copy()
    t = np.array(kept_t)
    stacked = np.stack(kept_v, axis=-1) if kept_v else np.zeros((len(channel_index), members, 0))
    names, scales, units, variables = _channel_meta(board, batch)
    traces = {name: stacked[i] for i, name in enumerate(names)}
    return EnsembleResult(
        members=members,
        t=t,
        traces=traces,
        overloads=watch.overloads(),
        scales=scales,
        units=units,
        variables=variables,
        time_unit=board.time.unit,
        time_per_second=board.time.per_second,
        time_start=board.time.start,
        board_path=board.path,
        profile=batch.profile.name,
        solver=options,
        notes=notes,
    )


def _operate_time(board: Board, compiled: CompiledBoard, until) -> float:
    if until is None:
        if board.operate is None:
            raise RunError("the board has no `operate` time; give until", board.header_location("operate"))
        until = board.operate.value(compiled.params)
    until = float(until)
    if not (until > 0 and math.isfinite(until)):
        raise RunError(f"operate time {until!r}: expected a positive number of machine seconds", board.header_location("operate"))
    return until


def _grid(t_eval, samples, until: float) -> np.ndarray:
    if t_eval is None:
        return np.linspace(0.0, until, max(int(samples or DEFAULT_SAMPLES), 2))
    grid = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if grid.ndim != 1 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
        raise RunError("t_eval: expected increasing, finite machine times")
    if grid[0] < 0 or grid[-1] > until * (1 + 1e-12):
        raise RunError(f"t_eval runs from {grid[0]:g} to {grid[-1]:g} s, outside the run (0 to {until:g} s)")
    return np.minimum(grid, until)


def _channel_nets(board: Board, compiled: CompiledBoard) -> list[int]:
    nets = [ch.net for ch in board.channels] if board.channels else compiled.net_names
    return [compiled.net_index(net) for net in nets]


def _channel_meta(board: Board, compiled: CompiledBoard):
    if board.channels:
        chans = board.channels
        return ([c.name for c in chans], {c.name: c.scale for c in chans}, {c.name: c.unit for c in chans},
                {c.name: c.variable for c in chans})
    names = list(compiled.net_names)
    return names, {n: 1.0 for n in names}, {n: "" for n in names}, {n: n for n in names}


class _EnsembleWatch:
    """Every net of every member at the looked-at instants; the overload lamps of the watched ones."""

    def __init__(self, compiled: CompiledBoard, nets, members: int):
        self.compiled, self.nets, self.members = compiled, nets, members
        self.level = compiled.profile.overload
        self.index = np.array([k for _, k in compiled.watched], dtype=int)
        self.names = [d for d, _ in compiled.watched]
        shape = (len(self.index), members)
        self.first = np.full(shape, np.inf)
        self.peak = np.zeros(shape)
        self.peak_time = np.zeros(shape)
        self.n = compiled.n_states
        self._key, self._largest_now = None, None
        # one event per watched output: the largest |v| - 1 over the members
        self.events = [self._event(j) for j in range(len(self.index))]

    def values(self, t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty((len(self.compiled.net_names), self.members))
        for k, v in enumerate(self.nets(t, x)):
            out[k] = v
        return out

    def look(self, t: float, x: np.ndarray) -> np.ndarray:
        values = self.values(t, x)
        bad = ~np.isfinite(values)
        if bad.any():
            k, m = (int(i[0]) for i in np.nonzero(bad))
            driver = self.compiled.board.drivers()[self.compiled.net_names[k]]
            raise RunError(
                f"member {m}: {driver.designator} (net {self.compiled.net_names[k]!r}) became {values[k, m]} at "
                f"t={t:g} s of machine time",
                driver.location,
            )
        if self.index.size:
            w = values[self.index]
            mag = np.abs(w)
            better = mag > np.abs(self.peak)
            self.peak = np.where(better, w, self.peak)
            self.peak_time = np.where(better, t, self.peak_time)
            self.first = np.where((mag > self.level) & (self.first > t), t, self.first)
        return values

    def _largest(self, t, y) -> np.ndarray:
        # solve_ivp hands the same (t, y) to every event of a step: evaluate the network once
        if self._key is None or self._key[0] != t or not np.array_equal(self._key[1], y):
            values = self.values(t, y.reshape(self.n, self.members))[self.index]
            self._key, self._largest_now = (t, y.copy()), np.max(np.abs(values), axis=1)
        return self._largest_now

    def _event(self, j: int):
        def event(t, y):
            return float(self._largest(t, y)[j]) - self.level

        event.direction = 1.0
        return event

    def root(self, j: int, t: float, x: np.ndarray) -> None:
        """Event ``j``'s root: the member whose output ``j`` reached full scale there."""
        m = int(np.argmax(np.abs(self.values(t, x)[self.index[j]])))
        if t < self.first[j, m]:
            self.first[j, m] = t

    def overloads(self) -> list[MemberOverload]:
        out = []
        over = np.isfinite(self.first) & (np.abs(self.peak) > self.level)
        for j, m in zip(*np.nonzero(over)):
            k = self.index[j]
            out.append(MemberOverload(int(m), self.names[j], self.compiled.net_names[k], float(self.first[j, m]),
                                      float(self.peak[j, m]), float(self.peak_time[j, m])))
        return sorted(out, key=lambda o: (o.time, o.member))
