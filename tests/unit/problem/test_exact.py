"""The exact digital solver against closed forms.

Every reference value here is a closed-form solution worked out by hand;
none comes from the code under test.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import analogsim.problem.exact as exact_module
from analogsim.errors import ProblemError
from analogsim.problem import load_problem, parse_problem, solve_exact

BOARDS = Path(__file__).resolve().parents[3] / "patchboards"
REL = 1e-9


def rel_err(numeric, closed) -> float:
    """Largest deviation relative to the largest magnitude of the closed form."""
    return float(np.max(np.abs(numeric - closed)) / np.max(np.abs(closed)))


# -- shipped problems ----------------------------------------------------------


def test_harmonic_oscillator_ten_periods():
    p = load_problem(BOARDS / "harmonic_oscillator.problem")
    t = np.linspace(0.0, 20 * math.pi, 4001)
    sol = solve_exact(p, t_eval=t)
    assert rel_err(sol.traces["x"], 0.5 * np.cos(t)) <= REL
    assert rel_err(sol.traces["x'"], -0.5 * np.sin(t)) <= REL
    assert rel_err(sol.traces["x''"], -0.5 * np.cos(t)) <= REL
    assert sol.units == {"t": "s", "x": "m", "x'": "m/s", "x''": "m/s^2"}
    assert sol.segments == ((0.0, p.independent.stop),)
    np.testing.assert_array_equal(sol.t, t)


def _damped(t, x0=0.5, m=1.0, c=0.4, k=4.0):
    w = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    s, wd = zeta * w, w * math.sqrt(1 - zeta**2)
    decay = np.exp(-s * t)
    x = x0 * decay * (np.cos(wd * t) + s / wd * np.sin(wd * t))
    xd = -x0 * w**2 / wd * decay * np.sin(wd * t)
    xdd = -x0 * w**2 / wd * decay * (wd * np.cos(wd * t) - s * np.sin(wd * t))
    return x, xd, xdd


def test_damped_oscillator_underdamped_closed_form():
    p = load_problem(BOARDS / "damped_oscillator.problem")
    sol = solve_exact(p)  # at the solver's own steps
    x, xd, xdd = _damped(sol.t)
    assert rel_err(sol.traces["x"], x) <= REL
    assert rel_err(sol.traces["x'"], xd) <= REL
    assert rel_err(sol.traces["x''"], xdd) <= REL
    assert sol.t[0] == 0.0 and sol.t[-1] == 20.0 and np.all(np.diff(sol.t) > 0)
    # the maxima in the file bound the solution
    assert np.max(np.abs(x)) <= 1 and np.max(np.abs(xd)) <= 1 and np.max(np.abs(xdd)) <= 2


def test_params_override_in_the_solver():
    p = load_problem(BOARDS / "damped_oscillator.problem")
    t = np.linspace(0, 20, 501)
    sol = solve_exact(p, t_eval=t, params={"k": 9.0, "c": 0.6})
    assert sol.problem.params["k"] == 9.0
    assert rel_err(sol.traces["x"], _damped(t, k=9.0, c=0.6)[0]) <= REL


def test_dense_output_between_steps():
    p = load_problem(BOARDS / "damped_oscillator.problem")
    sol = solve_exact(p)
    t = np.array([0.123, 7.77, 19.999])
    at = sol(t)
    x, xd, _ = _damped(t)
    assert np.max(np.abs(at["x"] - x)) <= REL * 0.5
    assert np.max(np.abs(at["x'"] - xd)) <= REL
    assert sol(3.0)["x"].shape == ()
    with pytest.raises(ProblemError, match=r"t_eval from 21\.0 to 21\.0 leaves the range 0\.0 \.\. 20\.0 of 't'"):
        sol(21.0)


# -- a first-order equation with a table coefficient ---------------------------

XS = [0.0, 1.0, 2.0, 3.0]
YS = [1.0, 3.0, 0.5, 0.5]
TABLE_PROBLEM = """
independent t from=-1 to=4
table a
  0 1
  1 3
  2 0.5
  3 0.5
end
var y max=1
init y = 1
eq y' = -a(t)*y
"""


def _integral_of_table(t: float) -> float:
    """Integral of the piecewise-linear a from -1 to t, segment by segment (constant beyond the ends)."""
    total = 1.0 * (min(t, 0.0) + 1.0)  # a = 1 before x = 0
    for x0, x1, y0, y1 in zip(XS, XS[1:], YS, YS[1:]):
        if t <= x0:
            return total
        h = min(t, x1) - x0
        total += y0 * h + (y1 - y0) / (x1 - x0) * h * h / 2
    return total + YS[-1] * max(t - XS[-1], 0.0)


def test_table_coefficient_closed_form_per_segment():
    p = parse_problem(TABLE_PROBLEM)
    t = np.linspace(-1, 4, 1001)
    sol = solve_exact(p, t_eval=t)
    closed = np.exp(-np.array([_integral_of_table(s) for s in t]))
    assert rel_err(sol.traces["y"], closed) <= REL
    a = np.interp(t, XS, YS)
    assert rel_err(sol.traces["y'"], -a * closed) <= REL
    assert sol.segments == ((-1.0, 0.0), (0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 4.0))


def test_segments_are_the_table_corners_and_no_step_straddles_one(monkeypatch):
    p = parse_problem(TABLE_PROBLEM)
    spans, outside = [], []
    real = exact_module.solve_ivp

    def spy(fun, t_span, y0, **kw):
        spans.append(tuple(t_span))

        def watched(t, y):
            if not t_span[0] <= t <= t_span[1]:
                outside.append((t, t_span))
            return fun(t, y)

        return real(watched, t_span, y0, **kw)

    monkeypatch.setattr(exact_module, "solve_ivp", spy)
    sol = solve_exact(p)
    assert spans == [(-1.0, 0.0), (0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 4.0)]
    assert outside == []
    # the corners are among the reported points, each once
    for corner in (0.0, 1.0, 2.0, 3.0):
        assert np.count_nonzero(sol.t == corner) == 1
    closed = np.exp(-np.array([_integral_of_table(s) for s in sol.t]))
    assert rel_err(sol.traces["y"], closed) <= REL


def test_corners_outside_the_range_are_not_segments():
    p = parse_problem(TABLE_PROBLEM.replace("from=-1 to=4", "from=0.5 to=1.5"))
    sol = solve_exact(p, t_eval=[0.5, 1.0, 1.5])
    assert sol.segments == ((0.5, 1.0), (1.0, 1.5))


# -- a forced equation with a function coefficient -----------------------------


def test_forced_oscillator_with_function():
    # x'' + x = sin(2t), x(0) = x'(0) = 0:  x = (2/3) sin t - (1/3) sin 2t
    p = parse_problem(
        "independent t unit=s from=0 to=15\n"
        "function u(t) = sin(2*t)\n"
        "var x unit=m max=1\nmax x' = 1.5\n"
        "eq x'' = -x + u(t)\n"
    )
    t = np.linspace(0, 15, 1501)
    sol = solve_exact(p, t_eval=t)
    assert rel_err(sol.traces["x"], 2 / 3 * np.sin(t) - 1 / 3 * np.sin(2 * t)) <= REL
    assert rel_err(sol.traces["x'"], 2 / 3 * np.cos(t) - 2 / 3 * np.cos(2 * t)) <= REL
    assert rel_err(sol.traces["x''"], -2 / 3 * np.sin(t) + 4 / 3 * np.sin(2 * t)) <= REL


def test_time_varying_first_order_euler_equation():
    # y' + y/(a + t) = 1, y(0) = 0:  y = ((a + t)^2 - a^2) / (2 (a + t))   (docs/system-functions.md, the Euler equation)
    p = parse_problem("independent t from=0 to=10\nparam a = 1\nvar y max=6\neq y' = 1 - y/(a + t)\n")
    t = np.linspace(0, 10, 201)
    sol = solve_exact(p, t_eval=t)
    assert rel_err(sol.traces["y"], ((1 + t) ** 2 - 1) / (2 * (1 + t))) <= REL


def test_two_first_order_variables():
    # x' = y, y' = -x: the harmonic oscillator as two variables
    p = parse_problem("independent t from=0 to=10\nvar x max=1\nvar y max=1\ninit x = 1\neq x' = y\neq y' = -x\n")
    t = np.linspace(0, 10, 101)
    sol = solve_exact(p, t_eval=t)
    assert rel_err(sol.traces["x"], np.cos(t)) <= REL
    assert rel_err(sol.traces["y"], -np.sin(t)) <= REL
    assert set(sol.traces) == {"x", "x'", "y", "y'"}


def test_radau_for_a_stiff_problem():
    # y' = -L (y - cos t), y(0) = 0:
    # y = L/(L^2+1) (L cos t + sin t) - L^2/(L^2+1) exp(-L t)
    lam = 1000.0
    p = parse_problem(f"independent t from=0 to=1\nparam L = {lam}\nvar y max=1\neq y' = -L*(y - cos(t))\n")
    t = np.linspace(0, 1, 201)
    sol = solve_exact(p, t_eval=t, method="Radau", rtol=1e-10)
    closed = lam / (lam**2 + 1) * (lam * np.cos(t) + np.sin(t)) - lam**2 / (lam**2 + 1) * np.exp(-lam * t)
    assert rel_err(sol.traces["y"], closed) <= REL
    assert sol.method == "Radau"


# -- tolerances and failures ------------------------------------------------------


def test_default_atol_follows_the_maxima():
    p = load_problem(BOARDS / "damped_oscillator.problem")
    sol = solve_exact(p, t_eval=[0.0, 1.0])
    assert sol.atol.tolist() == [1e-13, 1e-13] and sol.rtol == 1e-11
    q = parse_problem("independent t from=0 to=1\nvar x\ninit x = 5\ninit x' = 2\neq x'' = -x\n")
    assert solve_exact(q, t_eval=[1.0]).atol.tolist() == [5e-13, 5e-13]  # no maxima: initial magnitudes
    assert solve_exact(q, t_eval=[1.0], atol=[1e-12, 1e-14]).atol.tolist() == [1e-12, 1e-14]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rtol": 1e-6}, r"rtol=1e-06 is looser than 1e-10: the exact solver is the reference for analog runs"),
        ({"rtol": 2e-10}, r"rtol=2e-10 is looser than 1e-10"),
        ({"rtol": float("nan")}, r"rtol=nan is looser than 1e-10"),
        ({"rtol": "tight"}, r"rtol='tight': expected a number"),
        ({"rtol": 1e-17}, r"rtol=1e-17 is below 2\.22e-14 \(100 machine epsilons\)"),
        ({"atol": -1.0}, r"atol=-1\.0: expected a positive number, or 2 of them for x, x'"),
        ({"atol": [1e-12]}, r"atol=\[1e-12\]: expected a positive number, or 2 of them"),
        ({"method": "RK23"}, r"unknown method 'RK23': expected one of DOP853, Radau"),
        ({"t_eval": [0.0, 25.0]}, r"t_eval from 0\.0 to 25\.0 leaves the range 0\.0 \.\. 20\.0 of 't'"),
        ({"t_eval": [2.0, 1.0]}, r"t_eval must be nondecreasing"),
        ({"t_eval": [[1.0]]}, r"t_eval of shape \(1, 1\): expected a one-dimensional array"),
        ({"t_eval": [float("nan")]}, r"t_eval holds NaN or infinite values"),
        ({"params": {"q": 1.0}}, r"cannot override 'q': it is not a param"),
    ],
)
def test_refused_arguments(kwargs, match):
    p = load_problem(BOARDS / "damped_oscillator.problem")
    with pytest.raises(ProblemError, match=match):
        solve_exact(p, **kwargs)


def test_not_a_problem():
    with pytest.raises(ProblemError, match=r"solve_exact needs a Problem, got str"):
        solve_exact("damped_oscillator.problem")


def test_solver_failure_names_what_it_was_doing():
    # y' = y^2, y(0) = 1 blows up at t = 1
    p = parse_problem("independent t from=0 to=2\nvar y\ninit y = 1\neq y' = y**2\n", "blow.problem")
    with pytest.raises(ProblemError, match=r"the exact solver \(DOP853\) integrating t from 0\.0 to 2\.0: stopped at t = 1\.0") as info:
        solve_exact(p)
    assert str(info.value).startswith("blow.problem: error: ")


def test_evaluation_limit():
    p = parse_problem("independent t from=0 to=1\nvar y max=1\neq y' = -1000*(y - cos(t))\n")
    with pytest.raises(ProblemError, match=r"gave up after 300 evaluations of the right-hand side; the problem may be stiff: try method='Radau'"):
        solve_exact(p, max_evaluations=300)


def test_nan_right_side_is_a_failure():
    # sqrt of a negative number is NaN at once: no step can be taken
    p = parse_problem("independent t from=0 to=1\nvar y\ninit y = -1\neq y' = sqrt(y)\n")
    with pytest.raises(
        ProblemError,
        match=r"the exact solver \(DOP853\) integrating t from 0\.0 to 1\.0: the right-hand side is not finite "
        r"\(NaN or infinite\) at t = 0, y = -1; check the equations for square roots",
    ):
        solve_exact(p)


def test_right_side_leaving_its_domain_mid_run_is_a_failure():
    # sqrt(0.5 - t) is NaN past t = 0.5: the solver cannot get through
    p = parse_problem("independent t from=0 to=1\nvar x max=1\neq x' = sqrt(0.5 - t)\n")
    with pytest.raises(ProblemError, match=r"integrating t from 0\.0 to 1\.0: (stopped at t = 0\.4999|the right-hand side is not finite)"):
        solve_exact(p)
