"""Batched runs: one board, many values of a param, solved side by side in blocks of members.

The machine of the period ran a parameter study one run at a time; the
emulator stacks the runs side by side in one state vector (``n`` states ×
``m`` members) and integrates them together.  Settings that depend on the
swept param become arrays in the generated right-hand side (see
``compile_board(..., sweep=...)``); everything else is shared.

Every member has its own overload lamps (:mod:`analogsim.runtime.lamps`): each
lights at the root of ``|v| = 1`` on the dense output of the step where that
member's output crossed full scale.
"""

from __future__ import annotations

import numpy as np

from ..check import SettingResolver, resolve_params
from .batch import Progress
from .footprint import check_chunked
from .guard import sample_count
from ..compile import CompiledBoard, compile_board, swept_and_derived
from ..errors import RunError, did_you_mean
from ..expr import parse_expr
from ..netlist.ir import Board
from .options import operate_time, solver_settings
from .result import SweepResult
from .study import Study, StudyMeter, block_members, chunk_blocks, joined, run_study

__all__ = ["SweepResult", "sweep_board", "parse_sweep", "Progress"]


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``NAME=START:STOP:N`` -> (name, values)."""
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    try:
        if not sep or len(parts) != 3:
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise RunError(f"--sweep {text!r}: expected NAME=START:STOP:N") from None
    if n < 1 or n > 100_000 or not (np.isfinite(start) and np.isfinite(stop)):
        raise RunError(f"--sweep {text!r}: N must be 1 to 100000 and the ends finite")
    return name.strip(), np.linspace(start, stop, n)


def member_initial_state(compiled: CompiledBoard, board: Board, base: dict, param: str, values: np.ndarray) -> np.ndarray:
    """Every member's IC: the board's, except where an IC's formula depends on the swept param."""
    n, m = compiled.n_states, len(values)
    x = np.repeat(compiled.initial_state()[:, None], m, axis=1) if n else np.zeros((0, m))
    depends = swept_and_derived(board, {param})  # (params computed from the swept one count)
    drivers = set(board.drivers())
    base_resolver = SettingResolver(board, compiled.params, drivers)
    swept = [
        i for i, el in enumerate(compiled.state_elements)
        if el.param("ic") is not None and base_resolver.net_or_number(el, "ic")[0] is None
        and parse_expr(el.param("ic"), el.location).names & depends
    ]
    for j, v in enumerate(values if swept else ()):
        resolver = SettingResolver(board, resolve_params(board, {**base, param: v}), drivers)
        for i in swept:
            x[i, j] = resolver.net_or_number(compiled.state_elements[i], "ic")[1]
    if compiled.layout.ic_nets:
        nets = compiled.nets(0.0, x)
        for i, k in compiled.layout.ic_nets.items():
            x[i] = np.broadcast_to(nets[k], (m,))
    return x


def sweep_board(
    board: Board,
    param: str,
    values,
    until: float | None = None,
    profile=None,
    params: dict | None = None,
    samples: int = 1001,
    progress: bool = False,
    memory=None,
    keep_members: bool = True,
    block: int | None = None,
    chunk: int | None = None,
    workers: int | None = None,
    executor=None,
    **solver,
) -> SweepResult:
    """Run ``board`` once for every value of ``param``, the members side by side in blocks.

    ``param`` is a board param, or a net: then each member holds that net at
    its value, as ``--freeze`` does for one run (the report froze the time
    input of its function generators to check the frozen system function).
    ``memory``: the budget in bytes (default: a share of the machine's; 0: none),
    refused up front with its estimate (:mod:`analogsim.runtime.footprint`).
    ``keep_members=False``: every member's last values and overloads only, not
    its traces (a long sweep in bounded memory).  ``block``, ``chunk``,
    ``workers``, ``executor``: as :func:`analogsim.runtime.ensemble.run_ensemble`
    (:mod:`analogsim.runtime.study`)."""
    values = np.atleast_1d(np.asarray(values, dtype=float))
    if values.ndim != 1 or values.size == 0 or not np.isfinite(values).all():
        raise RunError(f"sweep of {param}: expected a list of one or more finite values, got {values.tolist()!r}")
    base = dict(params or {})
    if param not in {p.name for p in board.params} and param not in board.drivers():
        raise RunError(
            f"--sweep {param}: the board has no param or net {param!r}"
            f"{did_you_mean(param, [*(p.name for p in board.params), *board.drivers()])} "
            f"(params: {', '.join(p.name for p in board.params) or 'none'}; a net is held at each value)"
        )
    compiled = compile_board(board, profile=profile, params=base, sweep={param: values})
    until = operate_time(board, compiled, until, swept=param)
    x0 = member_initial_state(compiled, board, base, param, values)
    size = block_members(values.size, compiled.n_states, block)
    blocks = chunk_blocks(chunk, size)
    # the real machine's stiff lags want an implicit method (its raised step budget is a single run's)
    options, _ = solver_settings(compiled, solver, hints=("method",), members=size)
    corners = compiled.segment_times(0.0, x0, until)  # every member's (each block stops at all of them)
    grid = np.linspace(0.0, until, sample_count(samples))
    t_eval = np.union1d(grid[1:], corners)  # the corners join the record, as in a single run
    what = f"the sweep of {param} ({len(values)} members)"
    check_chunked(compiled, what, len(values), size, t_eval.size + 1, len(corners), until, options["method"], keep=keep_members,
                  workers=workers, memory=memory)
    study = Study(board, "sweep", values.size, until, t_eval, np.asarray(corners, dtype=float), True,
                  profile=profile, params=base, solver=dict(solver), param=param, keep=keep_members)
    meter = StudyMeter(f"sweep of {param} ({len(values)} members)", values.size, until, progress)
    parts = run_study(study, size, blocks, values=values, executor=executor, workers=workers, meter=meter)
    meter.done()
    fields = joined(parts, keep_members)
    for key in ("channels", "moments"):
        fields.pop(key)
    return SweepResult(param=param, values=values, **fields)
