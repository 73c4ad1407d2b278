"""Boards that compute Zadeh's system function of a linear time-varying problem.

From a problem ``A(p, t) y = B(p, t) x`` (see :mod:`analogsim.analysis.zadeh`)
:func:`system_function_board` builds equation (26) at one frequency, split
into real and imaginary parts, as a problem of its own, gives its variables
maxima, and scales it into a board with :func:`analogsim.scaling.scaler.scale_problem`.
``analogsim sysfun`` writes both files side by side, so that ``check`` can run
the board against the exact solution of the (26)-problem.

**Maxima.**  One machine unit stands for the same amount in the real and the
imaginary part (as in the report's scaling, and so that the two halves of the
board are alike).  Where the caller does not give a maximum for derivative k,
it is estimated: the largest of ``|Hr^(k)|``, ``|Hi^(k)|`` on an exact digital
run from the board's start, and -- for k = 0 -- of the real and imaginary parts
of the frozen system function (30) at every instant where the frozen system
is stable, because a frozen run of the board (``run --freeze``) settles there.
The largest value times the margin 1.25, rounded up to 1, 2, 2.5 or 5 × 10ⁿ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..analysis.maxima import MARGIN, nice_ceiling
from ..analysis.zadeh import SystemFunctionProblem, frozen_system_function, linear_system, system_function_problem
from ..errors import ProblemError
from ..problem import Problem, parse_problem, solve_exact
from ..problem.names import prime_name
from .scaler import ESTIMATE_EVALUATIONS, ScaledBoard, scale_problem

__all__ = ["MAX_ORDER", "SystemFunctionBoard", "system_function_board", "estimate_maxima"]

#: Highest order of the source equation a system-function board is built for
#: (its board has 2n integrators, and (26) of order n has products of every α_k
#: with n - k + 1 derivatives: beyond 4 the set-up outgrows a REAC installation).
MAX_ORDER = 4
#: Points of the estimate run and of the frozen sweep.
ESTIMATE_POINTS = 2001


@dataclass
class SystemFunctionBoard:
    """A system-function set-up: the (26)-problem and its scaled board.

    ``maxima[k]`` is the maximum of derivative k of both parts; ``estimated``
    lists the k whose maximum was estimated (with the reason in ``warnings``).
    """

    sfp: SystemFunctionProblem
    scaled: ScaledBoard
    maxima: dict[int, float]
    estimated: list[int] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def problem_text(self) -> str:
        return self.sfp.text

    @property
    def board_text(self) -> str:
        return self.scaled.text

    @property
    def problem(self) -> Problem:
        return self.sfp.problem


def _frozen_stable(system, t: np.ndarray, omega: float) -> np.ndarray:
    """Where the frozen system ``A(p, t*)`` is stable (every root in the left half plane)."""
    alphas = np.array([system.alpha_value(k, t) for k in range(system.n + 1)])  # (n+1, T)
    stable = np.empty(t.shape, dtype=bool)
    for i in range(t.size):
        roots = np.roots(alphas[::-1, i])
        stable[i] = bool(np.all(roots.real < 0))
    return stable


def estimate_maxima(sfp, given: Mapping[int, float] | None = None, margin: float = MARGIN) -> tuple[dict[int, float], list[int], list[str]]:
    """Maxima of derivatives 0..n of both parts of ``sfp`` (see the module notes).

    Returns ``(maxima, estimated, notes)``.  Raises :class:`ProblemError` if a
    maximum is missing and the estimate run fails.
    """
    system = sfp.system
    n = system.n
    given = {int(k): float(v) for k, v in (given or {}).items()}
    for k, v in given.items():
        if not 0 <= k <= n:
            raise ProblemError(f"a maximum for derivative {k} of H: expected derivatives 0 to {n}")
        if not (v > 0 and math.isfinite(v)):
            raise ProblemError(f"the maximum of {prime_name('H', k)} must be a positive number, got {v!r}")
    missing = [k for k in range(n + 1) if k not in given]
    if not missing:
        return dict(sorted(given.items())), [], []
    start, stop = system.span
    grid = np.unique(np.concatenate([np.linspace(start, stop, ESTIMATE_POINTS), system.corners()]))
    try:
        run = solve_exact(sfp.problem, t_eval=grid, max_evaluations=ESTIMATE_EVALUATIONS)
    except ProblemError as err:
        raise ProblemError(
            f"the estimate run of the system function failed ({err.message}); give the maxima "
            "(--max H=VALUE, --max H'=VALUE, ...)",
            system.problem.location,
        ) from None
    peaks = {}
    for k in range(n + 1):
        real, imag = sfp.names(k)
        peaks[k] = float(max(np.max(np.abs(run.traces[real])), np.max(np.abs(run.traces[imag]))))
    frozen_peak = 0.0
    stable = _frozen_stable(system, grid, sfp.omega)
    if stable.any():
        hf = frozen_system_function(system, grid[stable], sfp.omega)
        finite = np.isfinite(hf)
        if finite.any():
            frozen_peak = float(max(np.max(np.abs(hf[finite].real)), np.max(np.abs(hf[finite].imag))))
    maxima, notes = dict(given), []
    for k in missing:
        peak = peaks[k] if k else max(peaks[0], frozen_peak)
        maxima[k] = nice_ceiling(peak * margin) if peak > 0 else 1.0
        what = prime_name("H", k)
        source = f"the run reaches {peaks[k]:.4g}"
        if k == 0 and frozen_peak > 0:
            source += f", the frozen system function {frozen_peak:.4g}"
        notes.append(f"maximum of {what} (both parts) estimated: {source}; times the margin {margin:g} gives {maxima[k]:g}")
    return dict(sorted(maxima.items())), missing, notes


def system_function_board(
    source: Problem,
    omega: float,
    *,
    input: str | None = None,
    output: str | None = None,
    start: str = "zero",
    init: Mapping[str, float] | None = None,
    maxima: Mapping[int, float] | None = None,
    time_scale: float | None = None,
    problem_ref: str = "",
    problem_path: str | None = None,
    margin: float = MARGIN,
) -> SystemFunctionBoard:
    """The set-up that computes the system function of ``source`` at ``omega``.

    Parameters
    ----------
    source : Problem
        The problem ``A(p, t) y = B(p, t) x`` (order n <= 4, input derivatives below n).
    omega : float
        Frequency, rad per unit of the independent variable.
    input, output : str, optional
        As :func:`analogsim.analysis.zadeh.linear_system`.
    start : {"zero", "frozen"}
        The integrators' start; ``init`` replaces single values (``{"Hr": 1.0}``).
    maxima : mapping, optional
        ``k -> maximum`` of derivative k of both parts; the rest are estimated.
    time_scale : float, optional
        Problem units per machine second (default: the scaler's choice).
    problem_ref : str
        How the board names its problem file (relative to the board).
    problem_path : str, optional
        The path the (26)-problem will be written to (for its error messages).

    Raises
    ------
    ProblemError
        For a source the system function cannot be built from, or one the
        scaler cannot patch.
    """
    system = linear_system(source, input=input, output=output)
    if system.n > MAX_ORDER:
        raise ProblemError(
            f"the eq of {system.output!r} is of order {system.n}: system-function boards are built for orders "
            f"up to {MAX_ORDER}",
            source.formulas[system.output].location,
        )
    sfp = system_function_problem(system, omega, start=start, init=init, source=source.path)
    full, estimated, notes = estimate_maxima(sfp, maxima, margin)
    sfp = system_function_problem(system, omega, start=start, init=init, maxima=full, source=source.path)
    if problem_path is not None:
        sfp = _reparsed(sfp, problem_path)
    scaled = scale_problem(sfp.problem, time_scale=time_scale, problem_ref=problem_ref, margin=margin)
    return SystemFunctionBoard(sfp, scaled, full, estimated, [*notes, *scaled.warnings])


def _reparsed(sfp, path: str):
    from dataclasses import replace

    return replace(sfp, problem=parse_problem(sfp.text, path))
