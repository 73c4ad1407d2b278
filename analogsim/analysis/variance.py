"""Nonstationary variance of the wind shaping filter (derived in docs/adjoint.md).

The filter ``y'' + a1 y' + a0 y = b1 x' + b0 x``, driven by unit white noise
``x(h)`` switched on at ``h0`` with zero state, is realized in state space as

    s1 = y,  s2 = y' - b1 x,   s' = A s + B x,
    A = [[0, 1], [-a0, -a1]],   B = [b1, b0 - b1' - a1 b1],   y = s1.

Three independent routes to its output statistics, which check each other:

* the **Lyapunov** equation ``P' = A P + P Aᵀ + B Bᵀ``, ``P(h0) = 0``
  (:func:`lyapunov_variance`, :func:`lyapunov_covariance`);
* the **adjoint** (the report's "adjoint loops"): ``λ' = -Aᵀ λ`` run
  backwards from ``λ(h1) = [1, 0]`` gives the weighting function
  ``g(h1, τ) = λ(τ)·B(τ)`` in one run, and ``σ²(h1) = ∫ g² dτ``
  (:func:`weighting_function`, :func:`adjoint_variance`,
  :func:`adjoint_covariance`, :func:`zadeh_from_weighting`);
* **Monte Carlo**: an ensemble of forward runs with independent white noise
  (:func:`monte_carlo_variance`).

Units: altitudes ``h``, ``τ`` in km; ``ω`` in rad/km; white noise of unit
intensity per km (``E[x(h) x(h')] = δ(h - h')``); ``σ²`` in units of ``y²``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np
from scipy.linalg import expm
from scipy.stats import chi2

from ..errors import ProblemError
from .segments import DEFAULT_ATOL, SegmentedSolution, grid_with_corners, integrate_pieces

__all__ = [
    "StateSpace",
    "state_space",
    "LyapunovVariance",
    "lyapunov_variance",
    "lyapunov_covariance",
    "WeightingFunction",
    "weighting_function",
    "adjoint_variance",
    "adjoint_covariance",
    "zadeh_from_weighting",
    "MonteCarloVariance",
    "monte_carlo_variance",
]

_START = np.array([1.0, 0.0])  # λ(h1): picks y = s1 out of the state


# ---------------------------------------------------------------------------
# State space
# ---------------------------------------------------------------------------


class StateSpace(NamedTuple):
    """``A(h)`` (2×2) and ``B(h)`` (2,) of the realization, as callables of h in km."""

    A: Callable[[float], np.ndarray]
    B: Callable[[float], np.ndarray]


def _ab(piece, h: float) -> tuple[float, float, float, float]:
    """``(a0, a1, B1, B2)`` at ``h`` on one piece."""
    a0, a1, b0, b1 = piece.coefficients(h)
    # s2 = y' - b1 x removes x' from the equation, at the price of b1' in B.
    return a0, a1, b1, b0 - piece.b1_slope(h) - a1 * b1


def state_space(model) -> StateSpace:
    """The state-space realization of the wind filter (docs/adjoint.md, the forward board).

    Parameters
    ----------
    model : WindModel or FunctionModel
        Needs ``coefficients(h)`` and ``b1_slope(h)``.

    Returns
    -------
    StateSpace
        ``A(h) = [[0, 1], [-a0, -a1]]``, ``B(h) = [b1, b0 - b1' - a1 b1]``.
        With a piecewise-linear table ``b1'`` (hence ``B``) is
        right-continuous at the corners.
    """

    def A(h):
        a0, a1, _, _ = _ab(model, float(h))
        return np.array([[0.0, 1.0], [-a0, -a1]])

    def B(h):
        _, _, b_1, b_2 = _ab(model, float(h))
        return np.array([b_1, b_2])

    return StateSpace(A, B)


def _check_span(h_low: float, h_high: float, low: str, high: str) -> None:
    if not np.isfinite(h_low) or not np.isfinite(h_high):
        raise ProblemError(f"{low} and {high} must be finite")
    if h_high < h_low:
        raise ProblemError(f"need {high} >= {low}, got {low} = {h_low:g}, {high} = {h_high:g} km")


# ---------------------------------------------------------------------------
# Lyapunov route
# ---------------------------------------------------------------------------


class LyapunovVariance(NamedTuple):
    """Covariance of the state from the Lyapunov equation.

    ``h`` (km), ``variance`` = ``P[:, 0, 0]`` = σ²(h), ``P`` of shape (n, 2, 2).
    """

    h: np.ndarray
    variance: np.ndarray
    P: np.ndarray


def _lyapunov_rhs(piece) -> Callable:
    """``P' = A P + P Aᵀ + B Bᵀ`` in the unique entries ``[p11, p12, p22]``."""

    def rhs(h, p):
        a0, a1, b_1, b_2 = _ab(piece, h)
        p11, p12, p22 = p
        return [
            2.0 * p12 + b_1 * b_1,
            p22 - a0 * p11 - a1 * p12 + b_1 * b_2,
            -2.0 * (a0 * p12 + a1 * p22) + b_2 * b_2,
        ]

    return rhs


def _lyapunov_solution(model, h0: float, h_end: float, rtol: float) -> SegmentedSolution:
    return integrate_pieces(
        model.pieces(h0, h_end), _lyapunov_rhs, np.zeros(3), rtol=rtol, atol=DEFAULT_ATOL
    )


def lyapunov_variance(model, h0: float, h_eval, rtol: float = 1e-11) -> LyapunovVariance:
    """σ²(h) and the state covariance P(h) from ``P' = A P + P Aᵀ + B Bᵀ``, ``P(h0) = 0``.

    Parameters
    ----------
    model : WindModel or FunctionModel
        The coefficients.
    h0 : float
        Altitude (km) where the white noise is switched on (zero state).
    h_eval : float or array_like
        Altitudes (km), all ``>= h0``.
    rtol : float
        Relative tolerance (DOP853, restarting at each corner).

    Returns
    -------
    LyapunovVariance
    """
    h_eval = np.atleast_1d(np.asarray(h_eval, dtype=float))
    _check_span(float(h0), float(h_eval.min()), "h0", "h_eval")
    sol = _lyapunov_solution(model, float(h0), float(h_eval.max()), rtol)
    p = sol(h_eval)
    P = np.empty((h_eval.size, 2, 2))
    P[:, 0, 0], P[:, 0, 1], P[:, 1, 0], P[:, 1, 1] = p[:, 0], p[:, 1], p[:, 1], p[:, 2]
    return LyapunovVariance(h_eval, P[:, 0, 0].copy(), P)


def _transition_rhs(piece) -> Callable:
    """``m' = A m`` (one column of the state transition applied to a vector)."""

    def rhs(h, m):
        a0, a1, _, _ = _ab(piece, h)
        return [m[1], -a0 * m[0] - a1 * m[1]]

    return rhs


def lyapunov_covariance(model, h1: float, h2, h0: float, rtol: float = 1e-11):
    """Output covariance ``R(h1, h2) = E[y(h1) y(h2)]`` via the state transition.

    For ``h2 >= h1``, ``s(h2) = Φ(h2, h1) s(h1) + ∫_{h1}^{h2} Φ(h2, τ) B x dτ``
    and the integral is independent of ``s(h1)`` (white noise after h1), so

        R(h1, h2) = [Φ(h2, h1) P(h1)][0, 0] = [Φ(h2, h1) P(h1)[:, 0]][0].

    The column ``m = P(h1)[:, 0]`` is carried from h1 to h2 by ``m' = A m``.
    For ``h2 < h1`` the symmetry ``R(h1, h2) = R(h2, h1)`` is used.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h1 : float
        First altitude (km), ``>= h0``.
    h2 : float or array_like
        Second altitude(s) (km), each ``>= h0``.
    h0 : float
        Start altitude (km), zero state.
    rtol : float

    Returns
    -------
    float or numpy.ndarray
    """
    h1, h0 = float(h1), float(h0)
    h2_arr = np.atleast_1d(np.asarray(h2, dtype=float))
    _check_span(h0, min(h1, float(h2_arr.min())), "h0", "h1, h2")
    out = np.empty(h2_arr.size)
    above = h2_arr >= h1
    if np.any(above):
        P1 = lyapunov_variance(model, h0, h1, rtol).P[0]
        carry = integrate_pieces(
            model.pieces(h1, float(h2_arr[above].max())), _transition_rhs, P1[:, 0],
            rtol=rtol, atol=DEFAULT_ATOL,
        )
        out[above] = np.atleast_2d(carry(h2_arr[above]))[:, 0]
    for i in np.flatnonzero(~above):
        out[i] = lyapunov_covariance(model, h2_arr[i], h1, h0, rtol)
    return float(out[0]) if np.ndim(h2) == 0 else out


# ---------------------------------------------------------------------------
# Adjoint route
# ---------------------------------------------------------------------------


def _adjoint_derivative(a0: float, a1: float, lam1: float, lam2: float) -> list[float]:
    """``-Aᵀ λ`` for ``A = [[0, 1], [-a0, -a1]]``."""
    return [a0 * lam2, -lam1 + a1 * lam2]


def _adjoint_rhs(piece, extra: Callable | None = None) -> Callable:
    """``λ' = -Aᵀ λ`` (backwards in τ), plus ``extra(τ, λ, g)`` for any accumulators."""

    def rhs(tau, y):
        a0, a1, b_1, b_2 = _ab(piece, tau)
        lam1, lam2 = y[0], y[1]
        d_lam = _adjoint_derivative(a0, a1, lam1, lam2)
        if extra is None:
            return d_lam
        return d_lam + extra(tau, y, lam1 * b_1 + lam2 * b_2)

    return rhs


@dataclass(frozen=True)
class WeightingFunction:
    """The weighting function ``g(h1, τ)`` for ``h0 <= τ <= h1`` from one adjoint run.

    Attributes
    ----------
    h1 : float
        Output altitude (km).
    tau : numpy.ndarray
        Ascending grid of impulse altitudes τ (km).
    g : numpy.ndarray
        ``g(h1, τ)`` on ``tau``.
    lam : numpy.ndarray
        Adjoint state λ(τ), shape (len(tau), 2).

    Calling the object evaluates ``g(h1, τ)`` anywhere in ``[h0, h1]`` from
    the dense output.  ``g`` jumps at the corners (``B`` contains ``b1'``);
    at a corner itself the value above it is used.
    """

    h1: float
    tau: np.ndarray
    g: np.ndarray
    lam: np.ndarray
    _solution: SegmentedSolution = field(repr=False)
    _model: object = field(repr=False)

    def __call__(self, tau):
        g = _weighting_values(self._model, self._solution, tau)
        return float(g[0]) if np.ndim(tau) == 0 else g


def _weighting_values(model, solution: SegmentedSolution, tau) -> np.ndarray:
    """``g = λ(τ)·B(τ)`` from an adjoint's dense output."""
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    lam = np.atleast_2d(solution(tau))
    B = state_space(model).B
    return np.sum(lam * np.array([B(t) for t in tau]), axis=1)


def weighting_function(
    model, h1: float, h0: float, tau=None, rtol: float = 1e-11
) -> WeightingFunction:
    """The weighting function ``g(h1, τ)`` by the adjoint, run backwards from h1.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h1 : float
        Output altitude (km).
    h0 : float
        Lowest impulse altitude (km), ``<= h1``.
    tau : array_like, optional
        Grid in ``[h0, h1]``; default 801 even points plus the corners.
    rtol : float

    Returns
    -------
    WeightingFunction
    """
    h1, h0 = float(h1), float(h0)
    _check_span(h0, h1, "h0", "h1")
    sol = integrate_pieces(model.pieces(h1, h0), _adjoint_rhs, _START, rtol=rtol, atol=DEFAULT_ATOL)
    tau = grid_with_corners(model, h0, h1, 801) if tau is None else tau
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    if np.any(tau < h0) or np.any(tau > h1):
        raise ProblemError(f"tau must lie in [{h0:g}, {h1:g}] km")
    lam = np.atleast_2d(sol(tau))
    return WeightingFunction(h1, tau, _weighting_values(model, sol, tau), lam, sol, model)


def _adjoint_run(model, h1: float, h0: float, extra: Callable, n_extra: int, rtol: float):
    """λ and ``n_extra`` accumulators integrated from h1 down to h0; returns the end state."""
    y0 = np.concatenate([_START, np.zeros(n_extra)])
    sol = integrate_pieces(
        model.pieces(h1, h0), lambda piece: _adjoint_rhs(piece, extra), y0,
        rtol=rtol, atol=DEFAULT_ATOL,
    )
    return sol.y_end


def adjoint_variance(model, h1, h0: float, rtol: float = 1e-11):
    """``σ²(h1) = ∫_{h0}^{h1} g(h1, τ)² dτ``, one adjoint run per h1.

    The integral is an extra ODE state ``q' = -g²`` run backwards with λ (as
    the report's multiplier and integrator did), so it is as accurate as the
    adjoint itself.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h1 : float or array_like
        Output altitude(s) (km), each ``>= h0``.
    h0 : float
        Start altitude (km).
    rtol : float

    Returns
    -------
    float or numpy.ndarray
    """
    h1_arr = np.atleast_1d(np.asarray(h1, dtype=float))
    _check_span(float(h0), float(h1_arr.min()), "h0", "h1")
    def square(tau, y, g):
        return [-g * g]  # run backwards, so q(h0) = ∫_{h0}^{h1} g² dτ

    out = np.array([_adjoint_run(model, h, float(h0), square, 1, rtol)[2] for h in h1_arr])
    return float(out[0]) if np.ndim(h1) == 0 else out


def _both_adjoints_rhs(piece) -> Callable:
    """Two adjoints side by side and ``q' = -g_a g_b``: state ``[λa, λb, q]``."""

    def rhs(tau, y):
        a0, a1, b_1, b_2 = _ab(piece, tau)
        la1, la2, lb1, lb2 = y[0], y[1], y[2], y[3]
        g_a = la1 * b_1 + la2 * b_2
        g_b = lb1 * b_1 + lb2 * b_2
        return [
            *_adjoint_derivative(a0, a1, la1, la2),
            *_adjoint_derivative(a0, a1, lb1, lb2),
            -g_a * g_b,
        ]

    return rhs


def adjoint_covariance(model, h1: float, h2: float, h0: float, rtol: float = 1e-11) -> float:
    """``R(h1, h2) = ∫_{h0}^{min(h1, h2)} g(h1, τ) g(h2, τ) dτ`` from two adjoints.

    The adjoint of the higher altitude runs alone down to the lower one,
    where the second adjoint starts; from there both run down to h0 with the
    product accumulated as an extra state.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h1, h2 : float
        Output altitudes (km), each ``>= h0``.
    h0 : float
        Start altitude (km).
    rtol : float

    Returns
    -------
    float
    """
    low, high, h0 = min(float(h1), float(h2)), max(float(h1), float(h2)), float(h0)
    _check_span(h0, low, "h0", "h1, h2")
    lam_high = integrate_pieces(
        model.pieces(high, low), _adjoint_rhs, _START, rtol=rtol, atol=DEFAULT_ATOL
    ).y_end
    y0 = np.concatenate([_START, lam_high, [0.0]])
    end = integrate_pieces(
        model.pieces(low, h0), _both_adjoints_rhs, y0, rtol=rtol, atol=DEFAULT_ATOL
    ).y_end
    return float(end[4])


def zadeh_from_weighting(model, h1: float, omega: float, h0: float, rtol: float = 1e-11) -> complex:
    """The system function (5) at h1: ``∫_{h0}^{h1} g(h1, τ) e^{-jω(h1-τ)} dτ``.

    Computed by the adjoint with the transform accumulated as two extra
    states.  It equals the zero-state solution of (28)-(29) at h1
    (:func:`analogsim.analysis.sysfun.solve_system_function` with
    ``init="zero"``), a route that shares no code with this one.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h1 : float
        Altitude (km), ``>= h0``.
    omega : float
        Frequency (rad/km).
    h0 : float
        Altitude (km) where the input is switched on.
    rtol : float

    Returns
    -------
    complex
    """
    h1, h0, omega = float(h1), float(h0), float(omega)
    _check_span(h0, h1, "h0", "h1")

    def transform(tau, y, g):
        phase = omega * (h1 - tau)
        return [-g * np.cos(phase), g * np.sin(phase)]  # backwards: minus e^{-jωΔ}·g

    end = _adjoint_run(model, h1, h0, transform, 2, rtol)
    return complex(end[2], end[3])


# ---------------------------------------------------------------------------
# Monte Carlo route
# ---------------------------------------------------------------------------


class MonteCarloVariance(NamedTuple):
    """Ensemble variance of ``y`` with a confidence band for the true σ².

    ``h`` (km); ``variance`` the sample variance (ddof = 1); ``lower``,
    ``upper`` the ``confidence`` band ``(n-1) s² / χ²``; ``discrete_variance``
    the exact variance of the discretized filter the ensemble samples (its
    difference from σ² is the discretization bias, separate from the
    sampling error); ``members``; ``dh`` the largest step (km).
    """

    h: np.ndarray
    variance: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    discrete_variance: np.ndarray
    members: int
    dh: float
    confidence: float


def _step_grid(model, h0: float, h_eval: np.ndarray, dh: float):
    """Step ends and the piece of each step; every corner and h_eval point is a step end."""
    ends, pieces = [h0], []
    for a, b, piece in model.pieces(h0, float(h_eval.max())):
        stops = np.unique(np.concatenate([[a, b], h_eval[(h_eval > a) & (h_eval < b)]]))
        for lo, hi in zip(stops[:-1], stops[1:]):
            n = max(1, int(np.ceil((hi - lo) / dh - 1e-9)))
            ends.extend(np.linspace(lo, hi, n + 1)[1:])
            pieces.extend([piece] * n)
    return np.array(ends), pieces


def _discretize(pieces, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-step transition Φ_k and noise covariance Q_k (Van Loan, midpoint-frozen coefficients).

    For frozen A, B over a step of length Δ,
    ``expm([[-A, B Bᵀ], [0, Aᵀ]] Δ) = [[·, Φ⁻¹ Q], [0, Φᵀ]]`` gives the exact
    discrete model; freezing at the step's midpoint leaves an O(Δ²) bias.
    """
    n = len(pieces)
    mids = 0.5 * (ends[:-1] + ends[1:])
    M = np.zeros((n, 4, 4))
    for k, (piece, h) in enumerate(zip(pieces, mids)):
        a0, a1, b_1, b_2 = _ab(piece, h)
        A = np.array([[0.0, 1.0], [-a0, -a1]])
        b = np.array([b_1, b_2])
        M[k, :2, :2], M[k, :2, 2:], M[k, 2:, 2:] = -A, np.outer(b, b), A.T
    E = expm(M * np.diff(ends)[:, None, None])
    Phi = np.transpose(E[:, 2:, 2:], (0, 2, 1))
    Q = Phi @ E[:, :2, 2:]
    return Phi, 0.5 * (Q + np.transpose(Q, (0, 2, 1)))


def _matrix_sqrt(Q: np.ndarray) -> np.ndarray:
    """``L`` with ``L Lᵀ = Q`` for a stack of PSD 2×2 matrices.

    An eigen-square-root rather than Cholesky: for small steps Q is nearly
    rank 1 (``B Bᵀ Δ``) and Cholesky can fail on its rounding.
    """
    w, V = np.linalg.eigh(Q)
    return V * np.sqrt(np.clip(w, 0.0, None))[:, None, :]


def monte_carlo_variance(
    model,
    h0: float,
    h_eval,
    members: int = 2000,
    seed: int = 0,
    dh: float = 0.01,
    confidence: float = 0.99,
) -> MonteCarloVariance:
    """Ensemble variance of the filter output from ``members`` independent white-noise runs.

    All members advance together (one state array of shape (2, members)).
    Each step uses the exact discrete-time model of the filter with its
    coefficients frozen at the step's midpoint: ``s ← Φ s + L z``,
    ``z ~ N(0, I)``, ``L Lᵀ = Q`` -- no Euler-Maruyama error from the noise.

    Parameters
    ----------
    model : WindModel or FunctionModel
    h0 : float
        Start altitude (km), zero state.
    h_eval : float or array_like
        Altitudes (km), each ``>= h0``.
    members : int
        Ensemble size (>= 2).
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    dh : float
        Largest step (km); steps end on every corner and every h_eval point.
    confidence : float
        Two-sided level of the chi-square band (default 99 %).

    Returns
    -------
    MonteCarloVariance
    """
    h0 = float(h0)
    h_eval = np.atleast_1d(np.asarray(h_eval, dtype=float))
    _check_span(h0, float(h_eval.min()), "h0", "h_eval")
    if members < 2:
        raise ProblemError(f"members must be >= 2, got {members}")
    if not dh > 0:
        raise ProblemError(f"dh must be > 0, got {dh}")
    if not 0 < confidence < 1:
        raise ProblemError(f"confidence must lie in (0, 1), got {confidence}")
    ends, pieces = _step_grid(model, h0, h_eval, dh)
    Phi, Q = _discretize(pieces, ends)
    L = _matrix_sqrt(Q)
    # Which h_eval points each step ends on (every one is a step end by construction).
    step_of = np.searchsorted(ends, h_eval - 1e-12)
    samples = np.zeros((h_eval.size, members))  # rows for h_eval == h0 stay zero
    discrete = np.zeros(h_eval.size)
    rng = np.random.default_rng(seed)
    s, P = np.zeros((2, members)), np.zeros((2, 2))
    for k in range(len(pieces)):
        s = Phi[k] @ s + L[k] @ rng.standard_normal((2, members))
        P = Phi[k] @ P @ Phi[k].T + Q[k]
        for i in np.flatnonzero(step_of == k + 1):
            samples[i], discrete[i] = s[0], P[0, 0]
    variance = samples.var(axis=1, ddof=1)
    dof = members - 1
    alpha = 1.0 - confidence
    lower = dof * variance / chi2.ppf(1.0 - alpha / 2, dof)
    upper = dof * variance / chi2.ppf(alpha / 2, dof)
    return MonteCarloVariance(h_eval, variance, lower, upper, discrete, members, dh, confidence)
