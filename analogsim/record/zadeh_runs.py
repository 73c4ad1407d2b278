"""Running system-function set-ups for the record: a board built by
:func:`analogsim.scaling.sysfun.system_function_board` (or a shipped one), its
``H`` in problem units against the independent variable, and its overloads.

An amplifier that ends a run at exactly one machine unit -- a time base that
reaches full scale at the end of its range -- lights the emulator's lamp by a
rounding error of a few units in the last place.  That is not an overload of
the set-up, and the record keeps it apart (:func:`split_overloads`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import RunError

__all__ = ["RunTraces", "run_traces", "values_at", "split_overloads", "ROUNDING_PCT"]

#: An "overload" smaller than this (percent beyond full scale) is rounding.
ROUNDING_PCT = 1e-9


@dataclass
class RunTraces:
    """One run: ``t`` (problem units), ``H`` and ``dH`` (complex, problem units), overloads."""

    t: np.ndarray
    H: np.ndarray
    dH: np.ndarray | None
    overloads: list = field(default_factory=list)
    at_full_scale: list = field(default_factory=list)
    result: object = None


def split_overloads(overloads) -> tuple[list, list]:
    """``(real overloads, outputs that only touched full scale to rounding)``."""
    real = [o for o in overloads if o.excess_pct > ROUNDING_PCT]
    touched = [o for o in overloads if o.excess_pct <= ROUNDING_PCT]
    return real, touched


def run_traces(board, real: str = "Hr", imag: str = "Hi", dreal: str | None = None, dimag: str | None = None,
               samples: int = 1001, profile: str | None = None, params=None) -> RunTraces:
    """Run ``board`` for its operate time and read ``H = real + j imag`` (channel names)."""
    result = board.run(samples=samples, profile=profile, params=params)
    traces = result.problem_traces()
    for name in (real, imag, dreal, dimag):
        if name is not None and name not in traces:
            raise RunError(f"board {board.path or board.title!r} has no channel {name!r}")
    H = traces[real] + 1j * traces[imag]
    dH = traces[dreal] + 1j * traces[dimag] if dreal and dimag else None
    over, touched = split_overloads(result.overloads)
    return RunTraces(np.asarray(result.problem_t), H, dH, over, touched, result)


def values_at(t: np.ndarray, values: np.ndarray, wanted, tol: float = 1e-9) -> np.ndarray:
    """``values`` at the samples ``wanted`` of ``t`` (each must be a sample, to ``tol``)."""
    out = []
    for w in np.atleast_1d(wanted):
        i = int(np.argmin(np.abs(t - w)))
        if abs(t[i] - w) > tol * max(1.0, abs(w)):
            raise RunError(f"no sample at {w:g} (nearest {t[i]:g})")
        out.append(values[i])
    return np.array(out)
