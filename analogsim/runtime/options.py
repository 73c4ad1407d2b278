"""What every kind of run settles the same way: the operate time, the solver
settings (with what the machine profile needs), the run guards, the report of
a value that is no longer finite, and the refined crossing of an overload lamp.

Single runs (:mod:`analogsim.runtime.run`), sweeps and ensembles
(:mod:`analogsim.runtime.batch`) all take them from here."""

from __future__ import annotations

import math

import numpy as np

from ..errors import RunError
from .guard import MAX_STEPS, NonFiniteError, RunGuard
from .lamps import crossing

__all__ = ["DEFAULT_SOLVER", "operate_time", "solver_settings", "check_solver_number", "nonfinite", "check_finite", "refiner"]

#: Defaults tight enough for 1e-6 machine units on the shipped boards.
DEFAULT_SOLVER = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12}
#: The solver options that are numbers: what is expected, whether 0 is allowed, whether infinity is.
_NUMERIC = {
    "rtol": ("a finite, positive relative tolerance", False, False),
    "atol": ("a finite absolute tolerance of 0 or more (machine units)", True, False),
    "first_step": ("a finite, positive first step (machine seconds)", False, False),
    "max_step": ("a positive largest step (machine seconds; inf: none)", False, True),
    "min_step": ("a finite smallest step of 0 or more (machine seconds)", True, False),
}


def operate_time(board, compiled, until=None, swept: str | None = None) -> float:
    """Machine seconds of OP: ``until``, else the board's ``operate`` (which may
    not depend on the ``swept`` param of a sweep)."""
    given = until is not None
    if until is None:
        if board.operate is None:
            raise RunError("the board has no `operate` time; give --until", board.header_location("operate"))
        if swept is not None and swept in board.operate.names:
            raise RunError(f"the operate time depends on the swept param {swept!r}; give --until")
        until = board.operate.value(compiled.params)
    until = float(until)
    if not (until > 0 and math.isfinite(until)):
        if given:  # the caller's value, not the board's line
            raise RunError(f"until={until!r}: expected a positive number of machine seconds (the operate time)")
        raise RunError(f"operate time {until!r}: expected a positive number of machine seconds", board.header_location("operate"))
    return until


def solver_settings(compiled, given: dict, hints=("method", "max_steps"), members: int = 1) -> tuple[dict, RunGuard]:
    """The solver's options: the defaults, then the profile's ``hints`` (those of
    ``compiled.solver_hint`` named, e.g. an implicit method for stiff lags),
    then what was ``given`` (None: not given); and the run guards, which take
    their options out of them (:mod:`analogsim.runtime.guard`)."""
    hint = compiled.solver_hint
    options = {**DEFAULT_SOLVER, **{k: v for k, v in hint.items() if k in hints}, **{k: v for k, v in given.items() if v is not None}}
    for key in _NUMERIC.keys() & options.keys():
        check_solver_number(key, options[key])
    guard = RunGuard.from_options(compiled, options)
    guard.members = members
    if "max_steps" in hints and "max_steps" in hint and given.get("max_steps") is None:
        # a raised budget is said, never silent (docs/reliability.md)
        guard.note = (
            f"the {compiled.profile.name} profile's amplifier lags make the set-up stiff: the run may take "
            f"{guard.max_steps} solver steps (--max-steps), not {MAX_STEPS}"
        )
    return options, guard


def check_solver_number(key: str, value) -> None:
    """Refuse a tolerance or a step that is not a number the solver can use (NaN,
    infinite, negative): up front, whatever the method (a NaN tolerance sends
    every method into steps of no length, or lets LSODA run silently)."""
    what, zero, infinite = _NUMERIC[key]
    try:
        values = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        values = None
    if values is not None and values.size and values.ndim <= 1:
        ok = ~np.isnan(values) & ((values > 0) | (zero & (values == 0))) & (infinite | np.isfinite(values))
        if ok.all():
            return
    shown = value if values is None or values.ndim else float(values)
    option = f" (--{key})" if key in ("rtol", "atol") else ""  # (the two the command line takes)
    raise RunError(f"{key}={shown!r}{option}: expected {what}")


def nonfinite(compiled, k: int, t: float, value=None, member: int | None = None) -> NonFiniteError:
    """The error for net ``k`` of ``compiled`` that became ``value`` at ``t`` (None: by ``t``)."""
    net = compiled.net_names[k]
    driver = compiled.board.drivers()[net]
    who = "" if member is None else f"member {member}: "
    when = f"non-finite by t={t:g}" if value is None else f"{value} at t={t:g}"
    return NonFiniteError(f"{who}{driver.designator} (net {net!r}) became {when} s of machine time", driver.location)


def check_finite(compiled, rows, t: np.ndarray, values: np.ndarray, first: int = 0) -> None:
    """Raise :func:`nonfinite` for the first value that is not finite: ``values``
    of the nets ``rows`` at the times ``t``, shape (rows, samples) or (rows, samples, members);
    ``first``: the number of member 0 (a block of a study)."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return
    where = np.nonzero(bad.any(axis=0))
    p = int(where[0][0])
    j = int(where[1][0]) if values.ndim == 3 else None  # the member, in this batch
    column = bad[:, p] if j is None else bad[:, p, j]
    r = int(np.nonzero(column)[0][0])
    value = values[(r, p) if j is None else (r, p, j)]
    raise nonfinite(compiled, int(rows[r]), float(t[p]), value, None if j is None else j + first)


def refiner(lamps, index, step_t: np.ndarray, dense, value):
    """``refine(w, m, ta, tb)`` for :meth:`Lamps.look`: the instant output ``w``
    of member ``m`` reaches the overload level between the points ``ta`` and
    ``tb``, on the dense output of the step they lie in.

    ``dense(i)``: step ``i`` (from ``step_t[i-1]`` to ``step_t[i]``), recomputed
    at most once however many crossings it holds; ``value(y, tt, k, m)``: net
    ``k`` of member ``m`` at ``tt`` on it."""
    cache: dict[int, object] = {}
    level = lamps.level

    def refine(w, m, ta, tb):
        if not tb > ta:  # (the two sides of a switching instant)
            return tb
        i = max(1, min(int(np.searchsorted(step_t, tb, side="left")), step_t.size - 1))
        if i not in cache:
            cache[i] = dense(i)
        y, k = cache[i], index[w]
        root = crossing(lambda tt: abs(value(y, tt, k, m)) - level, ta, tb)
        lamps.at(w, m, root, value(y, root, k, m))
        return root

    return refine
