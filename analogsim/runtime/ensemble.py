"""Ensembles: one board, many independent noise realizations, one vectorized solve.

A Monte Carlo study on the machine of the period was a long series of runs
with the noise generator left running.  The emulator stacks the members side
by side (``n`` states × ``members``) and integrates them together: the batch
right-hand side is compiled with ``ensemble=members`` (see
:func:`analogsim.compile.compile_board`), which gives every noise generator a
record per member (member 0 is the record a single run of the board gets; see
:mod:`analogsim.elements.noise`).  Everything else -- pots, tables, time
base -- is shared.

The solve has the same corners as a single run (function generator
breakpoints crossed by a time base, noise sample instants: no step
straddles one), so each member is an exact solution of the board for its
own record.

Overloads are reported per member: every watched output of every member has
a lamp (:mod:`analogsim.runtime.lamps`), which lights at the root of ``|v| = 1`` on
the dense output of the step where that member's output crossed full scale.
Each :class:`MemberOverload` names the member, the element, that instant
and its peak.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from .batch import BatchSolve, Progress
from ..compile import CompiledBoard, compile_board
from ..errors import RunError
from .guard import RunGuard
from ..netlist.ir import Board
from .result import Record, channels_of, record_fields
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
    progress: bool = False,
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
    progress : bool
        A progress line on stderr (for a long ensemble).
    **solver
        ``solve_ivp`` options (default :data:`analogsim.runtime.run.DEFAULT_SOLVER`).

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
    if not batch.batch.noise:
        notes.append("the board has no noise generator: every member runs the same record")
    nets = batch.batch.members  # every member with its own noise record, at many instants at once
    x0 = single.initial_state()
    n = single.n_states
    hint = batch.solver_hint
    if hint.get("method") and not solver.get("method"):
        raise RunError(
            f"the {batch.profile.name} profile's fast amplifier lags make this set-up stiff: an ensemble of "
            f"{members} members would take hours; run the ensemble on a profile without them (e.g. ideal), "
            "or give a solver method= to try anyway"
        )
    options = {**DEFAULT_SOLVER, **{k: v for k, v in solver.items() if v is not None}}
    guard = RunGuard.from_options(single, options)  # step-count, wall-time, divergence guards (analogsim.runtime.guard)
    guard.members = members
    notes += single.notes
    channels = channels_of(board, batch.net_names)
    channel_index = [batch.net_index(c.net) for c in channels]
    solve = BatchSolve(batch.batch.rhs, nets, n, members, [k for _, k in batch.watched], batch.profile.overload,
                       options, guard, record=channel_index, compiled=batch,
                       meter=Progress(f"ensemble of {members} members", until, progress))
    y = np.repeat(x0[:, None], members, axis=1).reshape(-1)
    solve.look(np.array([0.0]), y[:, None], record=bool(grid[0] == 0.0))
    later = grid[grid > 0.0]
    if n:
        # corners: table breakpoints the time base passes, and every noise sample instant
        solve.solve(0.0, until, y, later, single.segment_times(0.0, x0, until))
        solve.meter.done()
    else:
        solve.look(later, np.zeros((0, later.size)))
    t, values = solve.recorded()
    traces = {c.name: np.ascontiguousarray(values[i].T) for i, c in enumerate(channels)}  # (members, samples)
    overloads = []
    for lamp in solve.lamps.lit():
        designator, k = batch.watched[lamp.watched]
        overloads.append(MemberOverload(lamp.member, designator, batch.net_names[k], lamp.time, lamp.peak, lamp.peak_time))
    return EnsembleResult(
        members=members,
        t=t,
        traces=traces,
        overloads=overloads,
        profile=batch.profile.name,
        solver=options,
        notes=notes,
        **record_fields(board, channels),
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
