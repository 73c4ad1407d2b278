"""System functions of any linear time-varying problem (analogsim.analysis.zadeh).

References: closed forms (constant coefficients by partial fractions, the Euler
equation's Green's function), the hand-written (28)-(29) problem, and the wind
model's own digital routes in analysis.sysfun and analysis.variance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from analogsim.analysis import sysfun, variance
from analogsim.analysis import zadeh
from analogsim.record.wind_model import WindModel
from analogsim.errors import ProblemError
from analogsim.problem import load_problem, parse_problem

from tests.support import BOARDS

WIND = BOARDS / "wind_shaping_filter.problem"
EULER = BOARDS / "euler_equation.problem"
B1_AT_2KM = 0.003912515100054776  # wind_coefficients.csv, b1 at 2 km


def wind():
    return zadeh.linear_system(load_problem(WIND))


def euler():
    return zadeh.linear_system(load_problem(EULER), input="X")


def euler_zero_state(omega, t, a=1.0):
    """∫_0^t (a + τ)/(a + t) e^{-jω(t-τ)} dτ, worked out: (24) minus its value at 0 carried by e^{-jωt} a/(a + t)."""
    closed = lambda s: 1.0 / ((a + s) * omega**2) - 1j / omega  # noqa: E731  (24)
    return closed(t) - a * closed(0.0) * np.exp(-1j * omega * t) / (a + t)


def constant_zero_state(alpha, beta, omega, T):
    """Zero-state H after T for constant coefficients: W(λ) = Σ c_i e^{r_i λ}, c_i = B(r_i)/A'(r_i)."""
    A = np.polynomial.Polynomial(alpha)
    B = np.polynomial.Polynomial(beta)
    roots = A.roots()
    jw = 1j * omega
    return sum(B(r) / A.deriv()(r) * (np.exp((r - jw) * T) - 1.0) / (r - jw) for r in roots)


def constant_problem(alpha, beta, stop=30.0):
    """y^(n) = -Σ α_k y^(k) + Σ β_k x^(k), x a variable of order len(beta)."""
    n, m = len(alpha) - 1, len(beta) - 1
    y_terms = " ".join(f"- {a!r}*y{chr(39) * k}" for k, a in enumerate(alpha[:-1]))
    x_terms = " ".join(f"+ {b!r}*x{chr(39) * k}" for k, b in enumerate(beta))
    return parse_problem(
        f"independent t from=0 to={stop}\nvar y\nvar x\n"
        f"eq y{chr(39) * n} = {y_terms} {x_terms}\neq x{chr(39) * (m + 1)} = -x\n"
    )


# --- reading A and B ------------------------------------------------------------


def test_wind_operators_are_read_off_the_filter():
    system = wind()
    assert (system.output, system.input, system.n, system.m) == ("y", "x", 2, 1)
    assert [c.text for c in system.alpha] == ["a0(h)", "a1(h)", "1"]
    assert [c.text for c in system.beta] == ["b0(h)", "b1(h)"]
    h = np.array([2.0, 4.5, 9.0])
    model = WindModel.interim()
    np.testing.assert_allclose(system.alpha_value(0, h), model.a0(h), rtol=1e-15)
    np.testing.assert_allclose(system.beta_value(1, h), model.b1(h), rtol=1e-15)


def test_coefficients_are_expressions_of_the_independent_variable():
    problem = parse_problem(
        "independent t from=0 to=5\nparam k = 2\nfunction u(t) = sin(t)\nvar y\n"
        "eq y'' = -(3 + t)*y' + k*u(t)/2 - y/(1 + t**2) - 2*(k*y')\n"
    )
    system = zadeh.linear_system(problem, input="u")
    t = np.array([0.0, 1.0, 3.0])
    np.testing.assert_allclose(system.alpha_value(1, t), 3 + t + 4, rtol=1e-15)
    np.testing.assert_allclose(system.alpha_value(0, t), 1 / (1 + t**2), rtol=1e-15)
    np.testing.assert_allclose(system.beta_value(0, t), 1.0, rtol=1e-15)
    assert system.m == 0 and not system.input_is_variable


def test_the_generated_equations_are_28_and_29():
    # the hand-written (28)-(29) problem of the Figure 25 board is the reference
    hand = load_problem(BOARDS / "system_function_w0p1.problem")
    made = zadeh.system_function_problem(wind(), 0.1).problem
    assert made.state_names() == hand.state_names() == ["Hr", "Hr'", "Hi", "Hi'"]
    rng = np.random.default_rng(6)
    h = rng.uniform(2.0, 20.0, 50)
    y = rng.uniform(-0.3, 0.3, (4, 50))
    np.testing.assert_allclose(made.rhs(h, y), hand.rhs(h, y), rtol=1e-13, atol=1e-17)


def test_frozen_system_function_is_30_at_any_order():
    np.testing.assert_allclose(
        zadeh.frozen_system_function(wind(), np.linspace(2, 9, 15), 0.1),
        sysfun.frozen_system_function(WindModel.interim(), np.linspace(2, 9, 15), 0.1),
        rtol=1e-14,
    )
    alpha, beta = [2.0, 3.5, 2.5, 1.0], [0.5, 0.2, 1.5]
    system = zadeh.linear_system(constant_problem(alpha, beta))
    s = 1j * 0.7
    want = np.polyval(beta[::-1], s) / np.polyval(alpha[::-1], s)
    assert zadeh.frozen_system_function(system, 3.0, 0.7) == pytest.approx(want, rel=1e-14)


# --- the zero-state start and the (26) route -------------------------------------


def test_zero_state_start_of_the_wind_filter_is_b1():
    np.testing.assert_array_equal(zadeh.zero_state_start(wind(), 0.1), [0.0, B1_AT_2KM])


def test_wind_solution_matches_the_wind_models_own_solver():
    h = np.linspace(2.0, 20.0, 37)
    mine = zadeh.solve_system_function(wind(), 0.01, t_eval=h)
    ref = sysfun.solve_system_function(WindModel.interim(), 0.01, 2.0, 20.0, init="zero", h_eval=h)
    assert np.max(np.abs(mine.H - ref.H)) <= 1e-9 * np.max(np.abs(ref.H))
    assert np.max(np.abs(mine.derivatives[1] - (ref.dHr + 1j * ref.dHi))) <= 1e-9 * np.max(np.abs(ref.dHr))


@pytest.mark.parametrize("omega", [0.1, 1.0, 10.0])
def test_euler_zero_state_by_both_routes(omega):
    t = np.linspace(0.0, 10.0, 21)
    want = euler_zero_state(omega, t)
    by26 = zadeh.solve_system_function(euler(), omega, t_eval=t).H
    assert np.max(np.abs(by26 - want)) <= 1e-9 * np.max(np.abs(want))
    some = [1, 6, 20]  # the adjoint route is one run per output instant
    by5 = zadeh.system_function_from_weighting(euler(), t[some], omega)
    assert np.max(np.abs(by5 - want[some])) <= 1e-9 * np.max(np.abs(want))


def test_euler_started_on_24_stays_on_it():
    omega, t = 2.0, np.linspace(0.0, 10.0, 11)
    closed = 1 / ((1 + t) * omega**2) - 1j / omega
    run = zadeh.solve_system_function(euler(), omega, init={"Hr": closed[0].real, "Hi": closed[0].imag}, t_eval=t)
    assert np.max(np.abs(run.H - closed)) <= 1e-9 * np.max(np.abs(closed))


@pytest.mark.parametrize(
    "alpha, beta",
    [([2.0, 3.5, 2.5, 1.0], [0.5, 0.2, 1.5]), ([0.9, 2.4, 3.1, 2.2, 1.0], [1.0, -0.4, 0.3, 0.8])],
)
@pytest.mark.parametrize("omega", [0.4, 3.0])
def test_constant_coefficients_of_order_3_and_4_against_partial_fractions(alpha, beta, omega):
    system = zadeh.linear_system(constant_problem(alpha, beta))
    t = np.linspace(0.0, 30.0, 31)
    want = constant_zero_state(alpha, beta, omega, t)
    by26 = zadeh.solve_system_function(system, omega, t_eval=t)
    assert np.max(np.abs(by26.H - want)) <= 1e-9 * np.max(np.abs(want))
    by5 = zadeh.system_function_from_weighting(system, t[[5, 30]], omega)
    assert np.max(np.abs(by5 - want[[5, 30]])) <= 1e-9 * np.max(np.abs(want))
    # a frozen start sits on H_f for ever
    frozen = zadeh.solve_system_function(system, omega, start="frozen", t_eval=t).H
    np.testing.assert_allclose(frozen, zadeh.frozen_system_function(system, 0.0, omega), rtol=1e-9)


THIRD = """
independent t from=0 to=12
function a2(t) = 1.2 + 0.3*sin(0.3*t)
function b2(t) = 0.5 + 0.2*cos(0.7*t)
var y
var x
init x' = 1
eq y''' = -a2(t)*y'' - (2 + 0.5*t/(1+t))*y' - (1.5 + 0.2*sin(t))*y + b2(t)*x'' + (0.3*t)*x' + 0.7*x
eq x''' = -x'
"""
FOURTH = """
independent t from=1 to=9
function k(t) = 2 + 0.5*tanh(t - 4)
var y
var u
eq y'''' = -2.6*y''' - k(t)*y'' - (1.8 + 0.1*t)*y' - 0.6*exp(-0.1*t)*y + (0.4 + 0.1*sin(t))*u''' - 0.2*t*u'' + u' + 0.3*u
eq u'''' = 0
"""


@pytest.mark.parametrize("text", [THIRD, FOURTH], ids=["third order", "fourth order"])
def test_time_varying_zero_start_equals_the_transform_of_the_weighting_function(text):
    # The (26) run from the derived zero-state start and (5) by the adjoint share only the coefficients.
    system = zadeh.linear_system(parse_problem(text))
    assert system.n == len(system.alpha) - 1 and system.m == system.n - 1
    t = np.linspace(*system.span, 5)[1:]
    by26 = zadeh.solve_system_function(system, 0.8, t_eval=t).H
    by5 = zadeh.system_function_from_weighting(system, t, 0.8)
    assert np.max(np.abs(by26 - by5)) <= 1e-9 * np.max(np.abs(by5))


# --- the weighting function --------------------------------------------------------


def test_weighting_function_matches_the_wind_models_adjoint():
    tau = np.concatenate([np.arange(2.0, 10.0), np.linspace(2.05, 11.5, 13)])  # corners and between
    mine = zadeh.weighting_function(wind(), 12.0, tau)
    ref = variance.weighting_function(WindModel.interim(), 12.0, 2.0)(tau)
    assert np.max(np.abs(mine - ref)) <= 1e-10 * np.max(np.abs(ref))
    for t1 in (3.0, 12.0, 20.0):
        assert zadeh.system_function_from_weighting(wind(), t1, 0.1) == pytest.approx(
            variance.zadeh_from_weighting(WindModel.interim(), t1, 0.1, 2.0), rel=1e-9)


def test_weighting_function_of_euler_is_its_greens_function():
    tau = np.linspace(0.0, 6.0, 13)
    np.testing.assert_allclose(zadeh.weighting_function(euler(), 6.0, tau), (1 + tau) / 7.0, rtol=1e-10)


def test_transform_of_a_sampled_weighting_function():
    t1, omega = 6.0, 1.5
    tau = np.linspace(6.0, 0.0, 1201)  # a count-down, as an adjoint run records it
    H = zadeh.system_function_from_samples(tau, (1 + tau) / (1 + t1), t1, omega)
    assert H == pytest.approx(complex(euler_zero_state(omega, t1)), rel=1e-9)


def test_weighting_function_agrees_with_the_state_space_adjoint():
    adjoint = pytest.importorskip("analogsim.analysis.adjoint", reason="the state-space adjoint is not installed")
    problem = parse_problem(
        "independent t from=0 to=10\nparam a = 1\nfunction X(t) = 1\nfunction d(t) = 1/(a + t)\n"
        "var Y\neq Y' = X(t) - d(t)*Y\n"
    )
    tau, g = adjoint.adjoint_problem(problem, "X", "Y").weighting(7.0)
    system = zadeh.linear_system(problem, input="X")
    np.testing.assert_allclose(zadeh.weighting_function(system, 7.0, tau), g, rtol=1e-9, atol=1e-12)


def test_second_derivatives_of_tables_are_refused_by_the_weighting_route():
    problem = parse_problem(
        "independent t from=0 to=5\ntable c\n0 1\n2 2\n5 2\nend\nvar y\nvar x\n"
        "eq y''' = -y'' - c(t)*y'' - 2*y' - y + x\neq x' = -x\n"
    )
    with pytest.raises(ProblemError, match=r"derivatives up to order 2 of 1 \+ c\(t\), which has table corners at 2"):
        zadeh.system_function_from_weighting(zadeh.linear_system(problem), 4.0, 1.0)


# --- successive approximations (32)-(33) ---------------------------------------------

SLOW = """
independent t from=-1200 to=320
param L = 80
function a0(t) = 0.03 + 0.01*tanh(t/L)
function a1(t) = 0.08 + 0.02*tanh(t/L)
function b0(t) = 0.002 + 0.0005*tanh(t/L)
function b1(t) = 0.003 + 0.001*tanh(t/L)
var y
var x
eq y'' = -a1(t)*y' - a0(t)*y + b1(t)*x' + b0(t)*x
eq x'' = -x
"""


def series_errors(text, omega, span, window, order=3):
    system = zadeh.linear_system(parse_problem(text))
    series = zadeh.successive_approximations(system, omega, order=order, span=span)
    t = np.linspace(*window, 201)
    # exact: started far upstream on H_f, where the coefficients are constant to e^-30
    exact = zadeh.solve_system_function(system, omega, start="frozen", t_eval=t).H
    scale = np.max(np.abs(exact))
    return [np.max(np.abs(series.partial_sum(n, t) - exact)) / scale for n in range(order + 1)]


def test_series_converges_where_the_coefficients_vary_slowly():
    errors = series_errors(SLOW, 0.01, (-240.0, 320.0), (-160.0, 240.0))
    assert errors[0] > 1e-3  # the frozen system function alone is visibly off
    for before, after in zip(errors, errors[1:]):
        assert after < 0.3 * before
    assert errors[-1] < 1e-5


def test_series_converges_for_a_slowly_varying_third_order_problem():
    text = """
independent t from=-600 to=160
param L = 40
function k(t) = 1 + 0.3*tanh(t/L)
var y
var x
eq y''' = -1.5*y'' - 1.2*k(t)*y' - 0.5*k(t)*y + 0.4*x' + k(t)*x
eq x'' = -x
"""
    errors = series_errors(text, 0.3, (-120.0, 160.0), (-80.0, 120.0))
    for before, after in zip(errors, errors[1:]):
        assert after < 0.3 * before


def test_series_refuses_table_corners():
    with pytest.raises(ProblemError, match="table corners at 3, 4, 5, 7, 8, 9 inside"):
        zadeh.successive_approximations(wind(), 0.1)


# --- names, starts and refusals -------------------------------------------------------


def test_names_the_source_already_uses_are_avoided():
    problem = parse_problem(
        "independent t from=0 to=4\nparam a = 1\nparam omega = 3\nparam Hr = 2\nfunction alpha0(t) = t\n"
        "function X(t) = 1\nvar Y\neq Y' = X(t) - Y/(a + t)\n"
    )
    sfp = zadeh.system_function_problem(zadeh.linear_system(problem, input="X"), 1.0)
    assert (sfp.real, sfp.imag, sfp.omega_param) == ("Hr_1", "Hi", "omega_1")
    assert dict(sfp.wrapped) == {"alpha0_1": "1 / (a + t)"}
    t = np.linspace(0.0, 4.0, 9)
    run = zadeh.solve_system_function(zadeh.linear_system(problem, input="X"), 1.0, t_eval=t)
    np.testing.assert_allclose(run.H, euler_zero_state(1.0, t), rtol=1e-9, atol=1e-12)


def test_a_frozen_start_at_a_pole_is_refused():
    problem = parse_problem("independent t from=0 to=4\nvar y\nvar x\neq y' = x\neq x' = -x\n")
    with pytest.raises(ProblemError, match="frozen system function is not finite"):
        zadeh.system_function_problem(zadeh.linear_system(problem), 0.0, start="frozen")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(start="hot"), "start must be 'zero' or 'frozen'"),
        (dict(init={"Hq": 1.0}), "init Hq: expected one of Hr, Hr', Hi, Hi'"),
        (dict(init={"Hr": float("nan")}), "init Hr must be finite"),
        (dict(omega=float("inf")), "omega must be finite"),
    ],
)
def test_bad_arguments_are_refused(kwargs, match):
    args = dict(omega=0.1) | kwargs
    with pytest.raises(ProblemError, match=match):
        zadeh.system_function_problem(wind(), args.pop("omega"), **args)


HEAD = "independent t from=0 to=5\nfunction u(t) = sin(t)\nvar y\nvar x\nvar z\neq x'' = -x\neq z' = -z\n"


@pytest.mark.parametrize(
    "eq, options, match",
    [
        ("y'' = -y' - y*y + x", {}, r"not linear in 'y' and the input 'x': y \* y \(a product of two signals\)"),
        ("y'' = -y' - sin(y) + x", {}, r"sin\(\) of a signal"),
        ("y'' = -y' + x/y", {}, "division by a signal"),
        ("y'' = -y'**2 + x", {}, "a power of a signal"),
        ("y'' = -y' - y + x + 1", {}, "the term 1 with neither 'y' nor the input 'x'"),
        ("y'' = -y' - y + x + u(t)", {"input": "x"}, r"the term u\(t\) with neither"),
        ("y'' = -y' - y + x + z", {"input": "x"}, "uses z, a variable that is neither the output 'y' nor the input 'x'"),
        ("y'' = -y' - y + x + z", {}, "uses the variables x, z: name the input"),
        ("y'' = -y' - y", {"input": "x"}, "does not use the input 'x'"),
        ("y'' = -y' - y + u(t)", {}, "uses no other variable: name the input"),
        ("y' = -y + x'", {}, r"uses x': the input's derivatives must stay below the order 1"),
        ("y'' = -y' - y + x", {"input": "q"}, "no variable, table or function 'q' to take as the input"),
        ("y'' = -y' - y + x", {"output": "w"}, "no variable 'w' to take as the output"),
    ],
)
def test_problems_that_are_not_A_y_equals_B_x_are_refused(eq, options, match):
    problem = parse_problem(HEAD + f"eq {eq}\n", "src.problem")
    with pytest.raises(ProblemError, match=match) as info:
        zadeh.linear_system(problem, output=options.get("output", "y"), input=options.get("input"))
    assert str(info.value).startswith("src.problem:")
    if options.get("output") is None and options.get("input") != "q":
        assert str(info.value).startswith("src.problem:8:")  # the line of eq y


def test_an_input_that_depends_on_the_output_is_refused():
    problem = parse_problem("independent t from=0 to=5\nvar y\nvar x\neq y' = -y + x\neq x' = -x + y\n", "fb.problem")
    with pytest.raises(ProblemError, match="the input 'x' depends on the output 'y'") as info:
        zadeh.linear_system(problem, output="y")
    assert str(info.value).startswith("fb.problem:5:")


def test_the_zero_start_formula_reduces_to_the_known_cases():
    # first order: H(t0) = 0; second order with B = b1 p + b0: H' = b1 (docs/system-functions.md, the start)
    np.testing.assert_array_equal(zadeh.zero_state_start(euler(), 3.0), [0.0])
    alpha, beta = [2.0, 3.5, 2.5, 1.0], [0.5, 0.2, 1.5]
    start = zadeh.zero_state_start(zadeh.linear_system(constant_problem(alpha, beta)), 0.7)
    # constant coefficients: H^(k)(0) = d^k/dT^k of the partial-fraction form at T = 0
    A, B = np.polynomial.Polynomial(alpha), np.polynomial.Polynomial(beta)
    jw = 0.7j
    for k in range(3):
        want = sum(B(r) / A.deriv()(r) * (r - jw) ** (k - 1) for r in A.roots()) if k else 0.0
        assert start[k] == pytest.approx(want, abs=1e-12)
    assert math.isclose(abs(start[1]), 1.5, rel_tol=1e-12)  # β_2 / α_3
