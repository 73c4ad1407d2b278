"""Zadeh's system function of the wind filter: the digital references.

For ``A(p, h) y = B(p, h) x`` with ``p = d/dh`` the system function

    H(jω, h) = ∫ g(h, τ) e^{-jω(h-τ)} dτ                               (5)

satisfies  Σ_k (1/k!) ∂^k A(jω, h)/∂(jω)^k · d^k H/dh^k = B(jω, h)     (26)

which for the wind filter ``A = p² + a1 p + a0``, ``B = b1 p + b0`` is the
real pair (28)-(29) the report patched on the REAC.  This module gives

* :func:`frozen_system_function` -- (30), the coefficients frozen at ``h``;
* :func:`solve_system_function` -- the exact digital solution of (28)-(29);
* :func:`successive_approximations` -- the slowly-varying series (32)-(33).

The closed form (24) of the report's first-order Euler example is
:mod:`analogsim.record.euler_model`.

Units: altitude (the report's ``t``) in km, ``ω`` in rad/km, ``H`` in the
units of ``y`` per unit white-noise intensity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

import numpy as np
from numpy.polynomial import Chebyshev

from ..errors import ProblemError
from .segments import DEFAULT_ATOL, grid_with_corners, integrate_pieces

__all__ = [
    "SystemFunctionSolution",
    "frozen_system_function",
    "system_function_rhs",
    "solve_system_function",
    "SuccessiveApproximations",
    "successive_approximations",
    "check_omega",
]


class SystemFunctionSolution(NamedTuple):
    """A digital solution of (28)-(29), sampled at ``h`` (km).

    Unpacks as ``h, Hr, Hi, dHr, dHi``; ``dHr``, ``dHi`` are dH/dh (per km).
    """

    h: np.ndarray
    Hr: np.ndarray
    Hi: np.ndarray
    dHr: np.ndarray
    dHi: np.ndarray

    @property
    def H(self) -> np.ndarray:
        """``Hr + j Hi``."""
        return self.Hr + 1j * self.Hi


def check_omega(omega: float) -> float:
    """``omega`` as a float; refused when it is not finite."""
    omega = float(omega)
    if not math.isfinite(omega):
        raise ProblemError(f"omega must be finite, got {omega}")
    return omega


def frozen_system_function(model, h, omega):
    """The frozen system function (30): ``(b0 + jω b1) / (a0 - ω² + jω a1)``.

    Parameters
    ----------
    model : WindModel or FunctionModel
        Coefficients (anything with ``coefficients(h)``).
    h : float or array_like
        Altitude(s) in km at which the coefficients are frozen.
    omega : float or array_like
        Frequency in rad/km (broadcast against ``h``).

    Returns
    -------
    complex or numpy.ndarray of complex
    """
    a0, a1, b0, b1 = (np.asarray(c, dtype=float) for c in model.coefficients(h))
    jw = 1j * np.asarray(omega, dtype=float)
    value = (b0 + jw * b1) / (a0 + jw**2 + jw * a1)
    return complex(value) if np.ndim(value) == 0 else value


def system_function_rhs(piece, omega: float) -> Callable:
    """Right-hand side of (28)-(29) for state ``[Hr, Hi, Hr', Hi']`` on one segment.

    ``piece`` is anything with ``coefficients(h) -> (a0, a1, b0, b1)``.
    """
    w, w2 = omega, omega * omega

    def rhs(h, y):
        a0, a1, b0, b1 = piece.coefficients(h)
        hr, hi, dr, di = y
        k = a0 - w2
        return [
            dr,
            di,
            b0 - a1 * dr + 2.0 * w * di - k * hr + a1 * w * hi,  # (28)
            w * b1 - a1 * di - 2.0 * w * dr - k * hi - a1 * w * hr,  # (29)
        ]

    return rhs


def _initial_state(init, omega: float, h0: float, first_piece) -> np.ndarray:
    """``[Hr, Hi, Hr', Hi']`` at ``h0`` for the named or given initial condition."""
    if isinstance(init, str):
        if init == "zero":
            # Input switched on at h0, zero state: H(h0) = 0 and H'(h0) = g(h0, h0) = b1(h0).
            return np.array([0.0, 0.0, first_piece.coefficients(h0)[3], 0.0])
        if init == "frozen":
            # The report's Figure 30: start on the frozen value, derivatives zero.
            hf = frozen_system_function(first_piece, h0, omega)
            return np.array([hf.real, hf.imag, 0.0, 0.0])
        raise ProblemError(f"init must be 'zero', 'frozen' or (Hr, Hi, Hr', Hi'), got {init!r}")
    state = np.asarray(init, dtype=float)
    if state.shape != (4,) or not np.all(np.isfinite(state)):
        raise ProblemError(f"init must be 'zero', 'frozen' or 4 finite numbers, got {init!r}")
    return state


def _eval_grid(h_eval, h0: float, h1: float, model) -> np.ndarray:
    if h_eval is None:
        return grid_with_corners(model, h0, h1, 401)
    grid = np.atleast_1d(np.asarray(h_eval, dtype=float))
    if np.any(grid < h0) or np.any(grid > h1):
        raise ProblemError(f"h_eval must lie in [{h0:g}, {h1:g}] km")
    return grid


def solve_system_function(
    model,
    omega: float,
    h0: float,
    h1: float,
    init="zero",
    h_eval=None,
    rtol: float = 1e-11,
    atol: float = DEFAULT_ATOL,
) -> SystemFunctionSolution:
    """The exact digital solution of (28)-(29) from ``h0`` up to ``h1``.

    Integrated with DOP853, restarting at every coefficient corner.

    Parameters
    ----------
    model : WindModel or FunctionModel
        The coefficients.
    omega : float
        Frequency in rad/km.
    h0, h1 : float
        Start and end altitudes in km, ``h1 > h0``.
    init : {"zero", "frozen"} or sequence of 4 floats
        ``"zero"``: input switched on at ``h0`` with zero state, so
        ``H(h0) = 0``, ``Hr'(h0) = b1(h0)``, ``Hi'(h0) = 0`` -- then ``H``
        equals the transform (5) of the weighting function.  ``"frozen"``:
        ``H(h0) = H_f(jω, h0)``, zero derivatives (the report's Figure 30).
        Or ``(Hr, Hi, Hr', Hi')`` at ``h0``.
    h_eval : array_like, optional
        Altitudes to sample (within ``[h0, h1]``); default 401 even points
        plus the corners.
    rtol, atol : float
        Solver tolerances.

    Returns
    -------
    SystemFunctionSolution
        ``h, Hr, Hi, dHr, dHi`` as arrays.

    Raises
    ------
    ProblemError
        On ``h1 <= h0``, a bad ``init`` or ``h_eval`` outside the span.
    RunError
        If the solver fails.
    """
    omega = check_omega(omega)
    h0, h1 = float(h0), float(h1)
    if not h1 > h0:
        raise ProblemError(f"solve_system_function runs upwards: need h1 > h0, got {h0:g}, {h1:g}")
    pieces = model.pieces(h0, h1)
    y0 = _initial_state(init, omega, h0, pieces[0][2])
    grid = _eval_grid(h_eval, h0, h1, model)
    solution = integrate_pieces(
        pieces, lambda piece: system_function_rhs(piece, omega), y0, rtol=rtol, atol=atol
    )
    states = solution(grid)
    return SystemFunctionSolution(grid, *states.T)


# ---------------------------------------------------------------------------
# Successive approximations (32)-(33)
# ---------------------------------------------------------------------------


def _vectorized(f) -> Callable:
    """A coefficient as a vectorized callable (numbers become constants)."""
    if callable(f):
        return lambda t: np.broadcast_to(np.asarray(f(t), dtype=float), np.shape(t))
    value = float(f)
    return lambda t: np.full(np.shape(t), value)


@dataclass(frozen=True)
class SuccessiveApproximations:
    """The terms ``H_0, H_1, ...`` of (32)-(33) as Chebyshev interpolants on ``span``.

    Attributes
    ----------
    omega : float
        Frequency (rad per unit of ``t``).
    span : tuple of float
        Interval of ``t`` on which the terms are represented.
    terms : tuple of numpy.polynomial.Chebyshev
        ``terms[i]`` interpolates ``H_i(jω, t)`` (complex coefficients).
    """

    omega: float
    span: tuple
    terms: tuple

    @property
    def order(self) -> int:
        """Highest term index."""
        return len(self.terms) - 1

    def term(self, i: int, t, derivative: int = 0):
        """``d^derivative H_i / dt^derivative`` at ``t``."""
        series = self.terms[i]
        return (series.deriv(derivative) if derivative else series)(np.asarray(t, dtype=float))

    def partial_sum(self, n: int, t, derivative: int = 0):
        """``Σ_{i<=n} H_i`` (or its derivative) at ``t``: the order-``n`` approximation."""
        return sum(self.term(i, t, derivative) for i in range(n + 1))


#: Largest Chebyshev tail (last 4 coefficients) accepted, relative to H_0.
_TAIL_TOLERANCE = 1e-8
#: Coefficients below this (relative to H_0) are rounding noise and set to zero.
_CHOP = 1e-14


def _a_derivative_factors(a_funcs, omega: float, t: np.ndarray) -> list[np.ndarray]:
    """``(1/k!) ∂^k A(jω, t)/∂(jω)^k`` for k = 0..n, at ``t``.

    With ``A = Σ_m α_m (jω)^m`` this is ``Σ_{m>=k} C(m, k) α_m (jω)^{m-k}``.
    """
    jw = 1j * omega
    alphas = [f(t) for f in a_funcs]
    n = len(alphas) - 1
    return [
        sum(math.comb(m, k) * alphas[m] * jw ** (m - k) for m in range(k, n + 1))
        for k in range(n + 1)
    ]


def _interpolate(func, span, degree: int, what: str, scale: float | None = None) -> Chebyshev:
    """Chebyshev interpolant of ``func`` on ``span``; refuse if it is not resolved.

    ``scale`` is the size against which the interpolant's tail is judged
    (default its own largest coefficient); the correction terms are judged
    against ``H_0``, since their rounding noise is inherited from it.
    """
    series = Chebyshev.interpolate(func, degree, domain=list(span))
    magnitude = np.abs(series.coef)
    scale = magnitude.max() if scale is None else scale
    # Chop coefficients at rounding level: differentiating rounding noise
    # amplifies it by ~degree² per derivative (a constant H_0 would otherwise
    # produce a noisy, nonzero H_2).
    series.coef[magnitude <= _CHOP * scale] = 0.0
    # An analytic function's coefficients decay geometrically; a tail that has
    # not decayed means the derivatives taken from it would be garbage.
    if magnitude[-4:].max() > _TAIL_TOLERANCE * scale:
        raise ProblemError(
            f"{what} is not resolved by a degree-{degree} Chebyshev interpolant on "
            f"[{span[0]:g}, {span[1]:g}]: use smooth coefficients, a shorter span "
            "or a higher degree"
        )
    return series


def successive_approximations(
    a_coeffs: Sequence,
    b_coeffs: Sequence,
    omega: float,
    span: tuple[float, float],
    order: int = 2,
    *,
    degree: int = 96,
) -> SuccessiveApproximations:
    """Successive approximations (32)-(33) to the system function.

    For ``A(p, t) y = B(p, t) x`` with ``A = Σ_m α_m(t) p^m``,
    ``B = Σ_m β_m(t) p^m``:

        H_0 = B(jω, t) / A(jω, t)                             (frozen, (30))
        H_i = -(1/A) Σ_{k>=1} (1/k!) ∂^k A/∂(jω)^k · d^k H_{i-1}/dt^k   (32)

    and ``H ≈ H_0 + ... + H_order`` (33).

    Parameters
    ----------
    a_coeffs : sequence of callables or floats
        ``[α_0, α_1, ..., α_n]`` (the wind filter: ``[a0, a1, 1]``).  Callables
        take an array of ``t`` and must be analytic on ``span``.
    b_coeffs : sequence of callables or floats
        ``[β_0, ..., β_m]`` (the wind filter: ``[b0, b1]``).
    omega : float
        Frequency (rad per unit ``t``; rad/km for the wind model).
    span : (float, float)
        Interval of ``t`` on which to build the terms.
    order : int
        Highest term ``H_order`` (0 = the frozen system function only).
    degree : int
        Degree of the Chebyshev interpolants.

    Returns
    -------
    SuccessiveApproximations

    Raises
    ------
    ProblemError
        On a bad argument, or coefficients the interpolant cannot resolve.

    Notes
    -----
    The t-derivatives of ``H_{i-1}`` are taken *spectrally*: each term is
    interpolated at Chebyshev points on ``span`` and differentiated exactly as
    a polynomial.  For analytic coefficients this is accurate to near rounding
    without asking the caller for coefficient derivatives (``H_2`` of a
    second-order filter already needs fourth derivatives of ``H_0``).  The
    series is meant for *slowly* varying, smooth coefficients; it is not
    defined across the kinks of a piecewise-linear table (there ``d^k H_0``
    has delta functions), so apply it segment by segment there if at all.
    """
    omega = check_omega(omega)
    if len(a_coeffs) < 2 or len(b_coeffs) < 1:
        raise ProblemError("a_coeffs needs at least [alpha_0, alpha_1]; b_coeffs at least [beta_0]")
    if order < 0:
        raise ProblemError(f"order must be >= 0, got {order}")
    span = (float(span[0]), float(span[1]))
    if not span[1] > span[0]:
        raise ProblemError(f"span must be increasing, got {span}")
    a_funcs = [_vectorized(f) for f in a_coeffs]
    b_funcs = [_vectorized(f) for f in b_coeffs]

    def frozen(t):
        factors = _a_derivative_factors(a_funcs, omega, t)
        b = sum(f(t) * (1j * omega) ** m for m, f in enumerate(b_funcs))
        return b / factors[0]

    terms = [_interpolate(frozen, span, degree, "H_0")]
    scale = float(np.abs(terms[0].coef).max())
    for i in range(1, order + 1):
        previous = terms[-1]

        def next_term(t, previous=previous):
            factors = _a_derivative_factors(a_funcs, omega, t)
            total = sum(factors[k] * previous.deriv(k)(t) for k in range(1, len(factors)))
            return -total / factors[0]

        terms.append(_interpolate(next_term, span, degree, f"H_{i}", scale))
    return SuccessiveApproximations(omega, span, tuple(terms))
