"""Ensembles: one board, many independent noise realizations, vectorized solves in blocks.

A Monte Carlo study on the machine of the period was a long series of runs
with the noise generator left running.  The emulator stacks the members of a
block side by side (``n`` states × ``members``; the blocks, and where they run:
:mod:`analogsim.runtime.study`) and integrates them together: the batch
right-hand side is compiled with ``ensemble=range(first, last + 1)`` (see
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
Each :class:`~analogsim.runtime.result.Overload` names the member, the
element, that instant and its peak.
"""

from __future__ import annotations

import numpy as np

from .footprint import check_chunked
from .guard import sample_count
from ..compile import compile_board
from ..errors import RunError
from ..netlist.ir import Board
from .options import operate_time, solver_settings
from .result import EnsembleResult, MemberOverload
from .study import Study, StudyMeter, block_members, chunk_blocks, joined, kept_by_default, run_study

__all__ = ["MemberOverload", "EnsembleResult", "run_ensemble", "DEFAULT_SAMPLES", "MAX_MEMBERS"]

#: Samples of every member over the run when neither ``t_eval`` nor ``samples`` is given.
DEFAULT_SAMPLES = 201
#: Members of one ensemble at most (memory: states × members × samples).
MAX_MEMBERS = 100_000


def run_ensemble(
    board: Board,
    members: int,
    until: float | None = None,
    t_eval=None,
    samples: int | None = None,
    profile=None,
    params: dict | None = None,
    progress: bool = False,
    memory=None,
    keep_members: bool | None = None,
    block: int | None = None,
    chunk: int | None = None,
    workers: int | None = None,
    executor=None,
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
    memory : float or str, optional
        The memory budget in bytes (default: a share of the machine's; 0: none);
        an ensemble beyond it is refused up front with its estimate
        (:mod:`analogsim.runtime.footprint`).
    keep_members : bool, optional
        Keep every member's trace in ``traces`` (default: where they take at most
        :data:`~analogsim.runtime.study.KEEP_BYTES`); the mean and the variance are
        kept in any case, accumulated block by block.
    block : int, optional
        Members solved side by side, sharing the solver's steps (default: from the
        board's state count, :func:`~analogsim.runtime.study.block_members`); the
        numbers depend on it at the solver tolerance's level.
    chunk : int, optional
        Members a worker is handed at a time: whole blocks (default one); the
        numbers do not depend on it.
    workers : int, optional
        Local processes to solve the chunks on (default: this one).
    executor : concurrent.futures.Executor, optional
        Where to solve the chunks instead (e.g. a ``dask.distributed`` client's
        ``get_executor()``); the result is the same bytes wherever they run.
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
    size = block_members(members, single.n_states, block)
    blocks = chunk_blocks(chunk, size)
    batch = compile_board(board, profile=profile, params=params, ensemble=range(size))
    until = operate_time(board, single, until)
    grid = _grid(t_eval, samples, until)
    notes = []
    if not batch.batch.noise:
        notes.append("the board has no noise generator: every member runs the same record")
    if (batch.solver_hint or {}).get("method") and not solver.get("method"):
        raise RunError(
            f"the {batch.profile.name} profile's fast amplifier lags make this set-up stiff: an ensemble of "
            f"{members} members would take hours; run the ensemble on a profile without them (e.g. ideal), "
            "or give a solver method= to try anyway"
        )
    options, _ = solver_settings(single, solver, hints=(), members=size)
    notes += single.notes
    # corners: table breakpoints the time base passes, and every noise sample instant
    corners = single.segment_times(0.0, single.initial_state(), until)
    samples = int(np.count_nonzero(grid > 0.0)) + 1
    keep = keep_members if keep_members is not None else kept_by_default(single, members, samples)
    check_chunked(batch, f"the ensemble of {members} members", members, size, samples, 0, until, options["method"],
                  keep=keep, workers=workers, noise=True, memory=memory)  # (an ensemble records its samples only, not its corners)
    study = Study(board, "ensemble", members, until, grid[grid > 0.0], np.asarray(corners, dtype=float),
                  bool(grid[0] == 0.0), profile=profile, params=dict(params or {}), solver=dict(solver), keep=keep)
    meter = StudyMeter(f"ensemble of {members} members", members, until, progress)
    parts = run_study(study, size, blocks, executor=executor, workers=workers, meter=meter)
    meter.done()
    fields = joined(parts, keep)
    fields.pop("channels")
    return EnsembleResult(notes=notes, **fields)


def _grid(t_eval, samples, until: float) -> np.ndarray:
    if t_eval is None:
        return np.linspace(0.0, until, sample_count(samples) or DEFAULT_SAMPLES)
    grid = np.atleast_1d(np.asarray(t_eval, dtype=float))
    if grid.ndim != 1 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
        raise RunError("t_eval: expected increasing, finite machine times")
    if grid[0] < 0 or grid[-1] > until * (1 + 1e-12):
        raise RunError(f"t_eval runs from {grid[0]:g} to {grid[-1]:g} s, outside the run (0 to {until:g} s)")
    return np.minimum(grid, until)
