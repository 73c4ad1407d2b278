"""Zadeh system function: frozen (30), exact (28)-(29), series (32)-(33), Euler (24)."""

from __future__ import annotations

import numpy as np
import pytest

from analogsim.analysis.sysfun import frozen_system_function, solve_system_function, successive_approximations
from analogsim.analysis.coefficients import FunctionModel
from analogsim.record.euler_model import euler_system_function, solve_euler_system_function
from analogsim.record.wind_model import WindModel, recover_coefficients
from analogsim.errors import ProblemError

# The 5 km row of the interim model, rounded: a stable, lightly damped filter.
A0, A1, B0, B1 = 0.0231, 0.0604, 0.00083, 0.00344
CONSTANT = FunctionModel(A0, A1, B0, B1)


def constant_zero_state(omega: float, T: np.ndarray, derivative: bool = False) -> np.ndarray:
    """Closed form of (5) for constant coefficients, input switched on T km earlier.

    g(λ) = Σ_i c_i e^{r_i λ} (partial fractions of (b1 s + b0)/(s² + a1 s + a0)),
    so H = Σ_i c_i (e^{(r_i - jω) T} - 1)/(r_i - jω) and dH/dT = Σ_i c_i e^{(r_i - jω) T}.
    """
    r = np.roots([1.0, A1, A0])
    c = [(B1 * r[0] + B0) / (r[0] - r[1]), (B1 * r[1] + B0) / (r[1] - r[0])]
    jw = 1j * omega
    if derivative:
        return sum(ci * np.exp((ri - jw) * T) for ci, ri in zip(c, r))
    return sum(ci * (np.exp((ri - jw) * T) - 1) / (ri - jw) for ci, ri in zip(c, r))


def test_frozen_system_function_is_table1_at_the_corners():
    model = WindModel.interim()
    rows = {r.altitude_km: r for r in recover_coefficients() if r.usable}
    for h, row in rows.items():
        for omega in (0.1, 0.01):
            jw = 1j * omega
            want = (row.b0 + jw * row.b1) / (row.a0 - omega**2 + jw * row.a1)
            assert frozen_system_function(model, h, omega) == pytest.approx(want, rel=1e-12)


def test_frozen_system_function_is_vectorized():
    h = np.linspace(2, 9, 8)
    values = frozen_system_function(WindModel.interim(), h, 0.1)
    assert values.shape == (8,) and values.dtype == complex


@pytest.mark.parametrize("omega", [0.1, 0.01])
def test_zero_state_solution_matches_the_constant_coefficient_closed_form(omega):
    sol = solve_system_function(CONSTANT, omega, 0.0, 150.0, init="zero")
    want = constant_zero_state(omega, sol.h)
    assert np.max(np.abs(sol.H - want)) <= 1e-9 * np.max(np.abs(want))
    dH = constant_zero_state(omega, sol.h, derivative=True)
    assert np.max(np.abs(sol.dHr + 1j * sol.dHi - dH)) <= 1e-9 * np.max(np.abs(dH))


def test_zero_state_starts_with_b1():
    sol = solve_system_function(WindModel.interim(), 0.1, 2.0, 3.0, h_eval=[2.0])
    assert (sol.Hr[0], sol.Hi[0], sol.dHi[0]) == (0.0, 0.0, 0.0)
    assert sol.dHr[0] == WindModel.interim().b1(2.0)


@pytest.mark.parametrize("omega", [0.1, 0.01])
def test_frozen_start_with_frozen_coefficients_stays_on_the_frozen_value(omega):
    # The report's set-up check: freeze the function generators, the run sits on H_f.
    jw = 1j * omega
    hf = (B0 + jw * B1) / (A0 - omega**2 + jw * A1)
    sol = solve_system_function(CONSTANT, omega, 2.0, 60.0, init="frozen")
    assert np.max(np.abs(sol.H - hf)) <= 1e-11 * abs(hf)


def test_explicit_initial_state_and_sampling():
    sol = solve_system_function(
        CONSTANT, 0.1, 0.0, 10.0, init=(0.1, -0.1, 0.0, 0.0), h_eval=[0, 5, 10]
    )
    np.testing.assert_array_equal(sol.h, [0, 5, 10])
    assert (sol.Hr[0], sol.Hi[0]) == (0.1, -0.1)


def test_default_grid_contains_the_corners():
    sol = solve_system_function(WindModel.interim(), 0.1, 2.0, 9.0)
    assert set(WindModel.interim().corners) <= set(sol.h)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(h0=5.0, h1=5.0), "h1 > h0"),
        (dict(init="hot"), "init must be"),
        (dict(init=(1.0, 2.0)), "4 finite numbers"),
        (dict(h_eval=[1.0]), r"h_eval must lie in \[2, 9\]"),
        (dict(omega=float("nan")), "omega must be finite"),
    ],
)
def test_bad_arguments_are_refused(kwargs, match):
    args = dict(model=WindModel.interim(), omega=0.1, h0=2.0, h1=9.0) | kwargs
    with pytest.raises(ProblemError, match=match):
        solve_system_function(**args)


# --- successive approximations ----------------------------------------------


def test_series_for_constant_coefficients_is_the_frozen_value():
    series = successive_approximations([A0, A1, 1.0], [B0, B1], 0.1, (0.0, 10.0), order=2)
    t = np.linspace(0, 10, 11)
    jw = 0.1j
    frozen = (B0 + jw * B1) / (A0 + jw**2 + jw * A1)
    np.testing.assert_allclose(series.term(0, t), frozen, rtol=1e-13)
    assert np.max(np.abs(series.term(1, t))) < 1e-14 and np.max(np.abs(series.term(2, t))) < 1e-14


def test_series_converges_to_the_euler_closed_form():
    # First order: A = p + 1/(1 + t), B = 1; the series is one in powers of 1/(ω(1 + t)).
    # The series is asymptotic: its terms shrink like 1/(ω(1 + t)) only while that is small.
    t = np.linspace(30.0, 100.0, 101)
    series = successive_approximations(
        [lambda s: 1 / (1 + s), 1.0], [1.0], 1.0, (30.0, 100.0), order=2
    )
    exact = euler_system_function(1.0, t)
    errors = [np.max(np.abs(series.partial_sum(n, t) - exact)) for n in range(3)]
    assert errors[1] < 0.2 * errors[0] and errors[2] < 0.2 * errors[1]
    assert errors[0] == pytest.approx(1 / 31**2, rel=0.1)  # H_0's error is ~ (1/(a + t))²/ω³
    assert errors[2] < 1e-5


@pytest.mark.parametrize("omega, L", [(0.01, 80.0), (0.1, 160.0)])
def test_series_error_shrinks_with_order_for_slow_coefficients(omega, L):
    def ramp(base, step):
        return lambda t: base + step * np.tanh(np.asarray(t) / L)

    a0, a1, b0, b1 = ramp(0.03, 0.01), ramp(0.08, 0.02), ramp(0.002, 0.0005), ramp(0.003, 0.001)
    series = successive_approximations([a0, a1, 1.0], [b0, b1], omega, (-3 * L, 4 * L), order=2)
    # Exact reference: start far upstream, where the coefficients are constant to
    # e^{-30} and every correction term vanishes, on the series value H_f there.
    t = np.linspace(-2 * L, 3 * L, 201)
    exact = solve_system_function(
        FunctionModel(a0, a1, b0, b1), omega, -15 * L, 4 * L, init="frozen", h_eval=t
    ).H
    errors = [np.max(np.abs(series.partial_sum(n, t) - exact)) for n in range(3)]
    assert errors[1] < 0.2 * errors[0] and errors[2] < 0.3 * errors[1]


def test_unresolved_coefficients_are_refused():
    sharp = lambda t: 0.03 + 0.01 * np.tanh(np.asarray(t) / 0.01)  # noqa: E731
    with pytest.raises(ProblemError, match="H_0 is not resolved by a degree-96"):
        successive_approximations([sharp, 0.06, 1.0], [0.001, 0.003], 0.1, (-10.0, 10.0))


def test_series_arguments_are_checked():
    with pytest.raises(ProblemError, match="order must be >= 0"):
        successive_approximations([A0, A1, 1.0], [B0], 0.1, (0.0, 1.0), order=-1)
    with pytest.raises(ProblemError, match="span must be increasing"):
        successive_approximations([A0, A1, 1.0], [B0], 0.1, (1.0, 0.0))


# --- the Euler equation (24) -------------------------------------------------


@pytest.mark.parametrize("omega", [0.5, 1.0, 3.0])
def test_euler_closed_form_satisfies_its_differential_equation(omega):
    t, H = solve_euler_system_function(omega, 0.0, 20.0)
    exact = 1 / ((1 + t) * omega**2) - 1j / omega  # (24), written out
    assert np.max(np.abs(H - exact)) <= 1e-9 * np.max(np.abs(exact))
    np.testing.assert_allclose(euler_system_function(omega, t), exact, rtol=1e-15)


def test_euler_start_error_decays_like_one_over_a_plus_t():
    # The homogeneous solution is C e^{-jωt}/(a + t): the error times (a + t) keeps its size.
    a, omega = 2.0, 1.0
    start = euler_system_function(omega, 0.0, a) + 0.1
    t, H = solve_euler_system_function(omega, 0.0, 30.0, a=a, H0=start)
    scaled = np.abs(H - euler_system_function(omega, t, a)) * (a + t)
    np.testing.assert_allclose(scaled, 0.1 * a, rtol=1e-8)


def test_euler_arguments_are_checked():
    with pytest.raises(ProblemError, match="double pole at omega = 0"):
        euler_system_function(0.0, 1.0)
    with pytest.raises(ProblemError, match="a \\+ t > 0"):
        euler_system_function(1.0, -2.0)
