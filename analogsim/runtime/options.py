"""What every kind of run settles the same way: the operate time, the solver
settings (with what the machine profile needs), the run guards, the report of
a value that is no longer finite, and the refined crossing of an overload lamp.

Single runs (:mod:`analogsim.runtime.run`), sweeps and ensembles
(:mod:`analogsim.runtime.batch`) all take them from here."""

from __future__ import annotations

import math

import numpy as np

from ..errors import RunError
from .guard import NonFiniteError, RunGuard
from .lamps import crossing

__all__ = ["DEFAULT_SOLVER", "operate_time", "solver_settings", "nonfinite", "check_finite", "refiner"]

#: Defaults tight enough for 1e-6 machine units on the shipped boards.
DEFAULT_SOLVER = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-12}


def operate_time(board, compiled, until=None, swept: str | None = None) -> float:
    """Machine seconds of OP: ``until``, else the board's ``operate`` (which may
    not depend on the ``swept`` param of a sweep)."""
    if until is None:
        if board.operate is None:
            raise RunError("the board has no `operate` time; give --until", board.header_location("operate"))
        if swept is not None and swept in board.operate.names:
            raise RunError(f"the operate time depends on the swept param {swept!r}; give --until")
        until = board.operate.value(compiled.params)
    until = float(until)
    if not (until > 0 and math.isfinite(until)):
        raise RunError(f"operate time {until!r}: expected a positive number of machine seconds", board.header_location("operate"))
    return until


def solver_settings(compiled, given: dict, hints=("method", "max_steps"), members: int = 1) -> tuple[dict, RunGuard]:
    """The solver's options: the defaults, then the profile's ``hints`` (those of
    ``compiled.solver_hint`` named, e.g. an implicit method for stiff lags),
    then what was ``given`` (None: not given); and the run guards, which take
    their options out of them (:mod:`analogsim.runtime.guard`)."""
    hint = compiled.solver_hint
    options = {**DEFAULT_SOLVER, **{k: v for k, v in hint.items() if k in hints}, **{k: v for k, v in given.items() if v is not None}}
    guard = RunGuard.from_options(compiled, options)
    guard.members = members
    return options, guard


def nonfinite(compiled, k: int, t: float, value=None, member: int | None = None) -> NonFiniteError:
    """The error for net ``k`` of ``compiled`` that became ``value`` at ``t`` (None: by ``t``)."""
    net = compiled.net_names[k]
    driver = compiled.board.drivers()[net]
    who = "" if member is None else f"member {member}: "
    when = f"non-finite by t={t:g}" if value is None else f"{value} at t={t:g}"
    return NonFiniteError(f"{who}{driver.designator} (net {net!r}) became {when} s of machine time", driver.location)


def check_finite(compiled, rows, t: np.ndarray, values: np.ndarray) -> None:
    """Raise :func:`nonfinite` for the first value that is not finite: ``values``
    of the nets ``rows`` at the times ``t``, shape (rows, samples) or (rows, samples, members)."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return
    where = np.nonzero(bad.any(axis=0))
    p = int(where[0][0])
    member = int(where[1][0]) if values.ndim == 3 else None
    column = bad[:, p] if member is None else bad[:, p, member]
    r = int(np.nonzero(column)[0][0])
    value = values[(r, p) if member is None else (r, p, member)]
    raise nonfinite(compiled, int(rows[r]), float(t[p]), value, member)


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
