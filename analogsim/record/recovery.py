"""Four coefficients from two numbers: the two-frequency recovery of the wind
model from Table 1, and what it takes to trust it.

Table 1 gives the calculated frozen system function (30),
``H_f = (b0 + jω b1)/(a0 - ω² + jω a1)``, at ω = 0.1 and 0.01 rad/km.  Multiplied
out, ``H a0 + jωH a1 - b0 - jω b1 = ω² H``; its real and imaginary parts at the
two frequencies are four linear equations in ``a0, a1, b0, b1``.  The equations
are ill-conditioned (condition numbers of several thousand), so a small error
in one printed number can move the coefficients a long way.  This module gives
the solve, its condition number, the smallest change of one number that would
make a row's frozen filter stable, and the readings of a number that looks
misprinted (a lost digit, a wrong sign).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import optimize

from ..errors import ProblemError

__all__ = [
    "COEFFICIENT_NAMES",
    "SCALING_MAXIMA",
    "Reading",
    "coefficients_from_frozen",
    "condition_number",
    "stable",
    "inside_maxima",
    "smallest_stabilizing_change",
    "misprint_readings",
    "largest_step",
]

#: Order of the coefficients in the rows, the files and the models.
COEFFICIENT_NAMES = ("a0", "a1", "b0", "b1")

#: Scaling maxima of the report's system-function set-up: every coefficient its
#: scaled equations (36)-(37) print follows from them (docs/record.md).
SCALING_MAXIMA = {"a0": 0.05, "a1": 0.1, "b0": 0.01, "b1": 0.01}

#: The parts of one frequency's value, in the order the solve takes them.
PARTS = ("real", "imaginary")


def _system(omegas: Sequence[float], values: Sequence[complex]) -> tuple[np.ndarray, np.ndarray]:
    matrix, rhs = [], []
    for omega, value in zip(omegas, values):
        H = complex(value)
        # H a0 + jωH a1 - b0 - jω b1 = ω² H, split into real and imaginary parts.
        terms = (H, 1j * omega * H, -1.0 + 0j, -1j * omega)
        matrix.append([t.real for t in terms])
        matrix.append([t.imag for t in terms])
        rhs.extend([(omega**2 * H).real, (omega**2 * H).imag])
    return np.array(matrix), np.array(rhs)


def coefficients_from_frozen(omegas: Sequence[float], values: Sequence[complex]) -> np.ndarray:
    """Solve (30) for ``[a0, a1, b0, b1]`` given H_f at two frequencies (rad/km).

    Raises
    ------
    ProblemError
        If the four equations are singular (e.g. equal frequencies).
    """
    matrix, rhs = _system(omegas, values)
    try:
        return np.linalg.solve(matrix, rhs)
    except np.linalg.LinAlgError as err:
        raise ProblemError(
            f"frozen system function at omega = {list(omegas)} does not determine "
            "a0, a1, b0, b1 (singular equations)"
        ) from err


def condition_number(omegas: Sequence[float], values: Sequence[complex]) -> float:
    """The condition number of the four equations (how far a relative error in the
    numbers can grow in the coefficients)."""
    return float(np.linalg.cond(_system(omegas, values)[0]))


def stable(values) -> bool:
    """``a0, a1 > 0``: the frozen filter's poles in the left half-plane."""
    return bool(values[0] > 0 and values[1] > 0)


def inside_maxima(values) -> bool:
    return all(abs(v) <= SCALING_MAXIMA[n] for n, v in zip(COEFFICIENT_NAMES, values))


def _changed(values: Sequence[complex], index: int, delta: float) -> list[complex]:
    """``values`` with number ``index`` (2·frequency + part) changed by ``delta``."""
    out = [complex(v) for v in values]
    k, part = divmod(index, 2)
    out[k] += delta if part == 0 else 1j * delta
    return out


def smallest_stabilizing_change(omegas, values, reach: float = 0.02, steps: int = 400) -> tuple[int, float] | None:
    """The change of one of the four numbers (index 2·frequency + part) with the
    smallest size that makes ``a0, a1 > 0``: ``(index, delta)``, or None within ``reach``."""

    def margin(index, delta):
        c = coefficients_from_frozen(omegas, _changed(values, index, delta))
        return min(c[0], c[1])

    best = None
    for index in range(2 * len(values)):
        for sign in (1.0, -1.0):
            grid = sign * np.linspace(0.0, reach, steps + 1)
            m = [margin(index, d) for d in grid]
            cross = next((i for i in range(1, len(m)) if m[i] > 0 >= m[i - 1]), None)
            if cross is None:
                continue
            delta = optimize.brentq(lambda d: margin(index, d), grid[cross - 1], grid[cross], xtol=1e-12)
            if best is None or abs(delta) < abs(best[1]):
                best = (index, float(delta))
    return best


def largest_step(a: np.ndarray, b: np.ndarray, dh: float) -> float:
    """The largest change per km between two coefficient sets, in % of each one's maximum."""
    return max(abs(x - y) / SCALING_MAXIMA[n] * 100.0 / abs(dh) for n, x, y in zip(COEFFICIENT_NAMES, a, b))


@dataclass(frozen=True)
class Reading:
    """One reading of a suspect number: what it is taken to be, and what the row then gives."""

    label: str
    value: float
    coefficients: tuple[float, float, float, float]
    stable: bool
    inside: bool
    step_pct: float  # the largest change per km from the neighbouring usable row, % of a maximum

    @property
    def continues(self) -> bool:
        """Stable and inside the maxima: a row the model could use."""
        return self.stable and self.inside


def misprint_readings(omegas, values, index: int, neighbour: np.ndarray, dh: float) -> list[Reading]:
    """Number ``index`` of a row read as printed, with its sign changed, with a lost
    digit (a tenth of it), and with both."""
    x = (complex(values[index // 2]).real, complex(values[index // 2]).imag)[index % 2]
    out = []
    for label, v in (("as printed", x), ("sign changed", -x), ("a lost digit", x / 10.0), ("a lost digit, sign changed", -x / 10.0)):
        c = coefficients_from_frozen(omegas, _changed(values, index, v - x))
        out.append(Reading(label, float(v), tuple(float(t) for t in c), stable(c), inside_maxima(c),
                           largest_step(c, neighbour, dh)))
    return out
