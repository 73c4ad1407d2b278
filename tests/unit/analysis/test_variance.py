"""Nonstationary variance of the wind filter: Lyapunov, adjoint and Monte Carlo agree."""

from __future__ import annotations

import numpy as np
import pytest

from analogsim.analysis.coefficients import FunctionModel
from analogsim.analysis.sysfun import solve_system_function
from analogsim.analysis.variance import (
    adjoint_covariance,
    adjoint_variance,
    lyapunov_covariance,
    lyapunov_variance,
    monte_carlo_variance,
    state_space,
    weighting_function,
    zadeh_from_weighting,
)
from analogsim.errors import ProblemError
from analogsim.record.wind_model import WindModel

H0 = 2.0
H1S = [5.0, 7.0, 9.0]

# A well-damped constant filter: converges to its stationary variance in ~60 km.
CA0, CA1, CB0, CB1 = 0.04, 0.5, 0.003, 0.01
CONSTANT = FunctionModel(CA0, CA1, CB0, CB1)


@pytest.fixture(scope="module")
def model():
    return WindModel.interim()


def impulse_response(lag: np.ndarray) -> np.ndarray:
    """Closed-form impulse response of (b1 s + b0)/(s² + a1 s + a0) by partial fractions."""
    r = np.roots([1.0, CA1, CA0])
    c = [(CB1 * r[0] + CB0) / (r[0] - r[1]), (CB1 * r[1] + CB0) / (r[1] - r[0])]
    return np.real(sum(ci * np.exp(ri * lag) for ci, ri in zip(c, r)))


def test_state_space_matrices(model):
    A, B = state_space(model)
    h = 4.5
    a0, a1, b0, b1 = model.coefficients(h)
    np.testing.assert_array_equal(A(h), [[0.0, 1.0], [-a0, -a1]])
    slope = (model.b1(5.0) - model.b1(4.0)) / 1.0
    np.testing.assert_allclose(B(h), [b1, b0 - slope - a1 * b1], rtol=1e-12)


def test_stationary_variance_of_a_constant_filter():
    # σ²∞ = (b1² a0 + b0²) / (2 a0 a1) for (b1 s + b0)/(s² + a1 s + a0) and unit white noise.
    want = (CB1**2 * CA0 + CB0**2) / (2 * CA0 * CA1)
    assert lyapunov_variance(CONSTANT, 0.0, 400.0).variance[0] == pytest.approx(want, rel=1e-9)
    assert adjoint_variance(CONSTANT, 400.0, 0.0) == pytest.approx(want, rel=1e-9)


def test_weighting_function_of_a_constant_filter_is_its_impulse_response():
    wf = weighting_function(CONSTANT, 30.0, 0.0)
    np.testing.assert_allclose(wf.g, impulse_response(30.0 - wf.tau), rtol=1e-8, atol=1e-13)
    assert wf(25.0) == pytest.approx(float(impulse_response(np.array(5.0))), rel=1e-8)
    assert wf.g[-1] == pytest.approx(CB1, rel=1e-12)  # g(h1, h1) = b1


def test_lyapunov_and_adjoint_variances_agree(model):
    lyap = lyapunov_variance(model, H0, H1S).variance
    adj = adjoint_variance(model, H1S, H0)
    np.testing.assert_allclose(adj, lyap, rtol=1e-9)
    assert np.all(np.diff(lyap) > 0)


def test_variance_is_the_quadrature_of_the_squared_weighting_function(model):
    # g jumps at the corners (B holds b1'), so integrate segment by segment with
    # Gauss-Legendre nodes, which never sit on a corner.
    wf = weighting_function(model, 9.0, H0)
    x, w = np.polynomial.legendre.leggauss(30)
    total = 0.0
    for lo, hi in zip(model.corners[:-1], model.corners[1:]):
        total += 0.5 * (hi - lo) * np.sum(w * wf(0.5 * (hi - lo) * x + 0.5 * (hi + lo)) ** 2)
    assert total == pytest.approx(adjoint_variance(model, 9.0, H0), rel=1e-10)


@pytest.mark.parametrize("h1, h2", [(5.0, 7.0), (5.0, 9.0), (7.0, 9.0), (9.0, 5.0), (6.0, 6.0)])
def test_lyapunov_and_adjoint_covariances_agree(model, h1, h2):
    want = adjoint_covariance(model, h1, h2, H0)
    assert lyapunov_covariance(model, h1, h2, H0) == pytest.approx(want, rel=1e-9)


def test_covariance_on_the_diagonal_is_the_variance(model):
    variance = adjoint_variance(model, 7.0, H0)
    assert adjoint_covariance(model, 7.0, 7.0, H0) == pytest.approx(variance, rel=1e-12)
    row = lyapunov_covariance(model, 5.0, np.array([5.0, 7.0, 9.0, 3.0]), H0)
    assert row[0] == pytest.approx(lyapunov_variance(model, H0, 5.0).variance[0], rel=1e-12)
    assert row[3] == pytest.approx(lyapunov_covariance(model, 3.0, 5.0, H0), rel=1e-12)


def test_monte_carlo_agrees_within_its_band(model):
    h = np.linspace(2.25, 9.0, 28)
    mc = monte_carlo_variance(model, H0, h, members=2000, seed=0)
    lyap = lyapunov_variance(model, H0, h).variance
    inside = (mc.lower <= lyap) & (lyap <= mc.upper)
    assert inside.mean() >= 0.9
    # The discretized filter itself is exact to O(dh²): its bias is far below the sampling error.
    np.testing.assert_allclose(mc.discrete_variance, lyap, rtol=1e-5)
    assert np.all(mc.upper / mc.lower < 1.3)  # 2000 members: a band of about ±8 %


def test_monte_carlo_is_reproducible_and_zero_at_the_start(model):
    a = monte_carlo_variance(model, H0, [H0, 5.0], members=50, seed=3)
    b = monte_carlo_variance(model, H0, [H0, 5.0], members=50, seed=3)
    np.testing.assert_array_equal(a.variance, b.variance)
    assert a.variance[0] == 0.0


@pytest.mark.parametrize("h1", H1S)
@pytest.mark.parametrize("omega", [0.1, 0.01])
def test_zadeh_transform_of_weighting_function_is_zero_state_system_function(model, h1, omega):
    z = zadeh_from_weighting(model, h1, omega, H0)
    sol = solve_system_function(model, omega, H0, h1, init="zero", h_eval=[h1])
    assert abs(z - sol.H[0]) <= 1e-8 * abs(sol.H[0])


def test_zadeh_check_covers_a_sloping_b1():
    # b1' enters B; the second-order equations (28)-(29) know nothing of it.
    m = FunctionModel(0.03, 0.06, 0.001, lambda h: 0.003 + 0.0004 * h, b1_slope=0.0004)
    z = zadeh_from_weighting(m, 12.0, 0.1, 0.0)
    sol = solve_system_function(m, 0.1, 0.0, 12.0, h_eval=[12.0])
    assert abs(z - sol.H[0]) <= 1e-8 * abs(sol.H[0])


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda m: lyapunov_variance(m, 5.0, [4.0, 6.0]), "need h_eval >= h0"),
        (lambda m: adjoint_variance(m, 1.0, 2.0), "need h1 >= h0"),
        (lambda m: weighting_function(m, 5.0, 2.0, tau=[6.0]), r"tau must lie in \[2, 5\]"),
        (lambda m: monte_carlo_variance(m, 2.0, 5.0, members=1), "members must be >= 2"),
        (lambda m: monte_carlo_variance(m, 2.0, 5.0, dh=0.0), "dh must be > 0"),
    ],
)
def test_bad_arguments_are_refused(model, call, match):
    with pytest.raises(ProblemError, match=match):
        call(model)
