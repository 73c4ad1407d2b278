"""The adjoint generator: linear analysis, the adjoint problem and board against
closed forms, the shipped wind-filter boards, and the command line."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from scipy.linalg import expm

from analogsim.analysis.adjoint import adjoint_problem, hinge_terms, linear_system
from analogsim.analysis.variance import lyapunov_covariance, weighting_function
from analogsim.record.wind_model import WindModel
from analogsim.verify.compare import check_board
from analogsim.errors import ProblemError
from analogsim.netlist import load_board
from analogsim.problem import load_problem, parse_problem
from analogsim.record import wind_filter
from analogsim.scaling.adjoint_board import adjoint_board, with_playback, with_transform

from tests.support import BOARDS


def _generate(tmp_path, text: str, input="x", output="y", **kw):
    """Write the forward problem, generate the adjoint problem and board beside it, load the board."""
    forward = tmp_path / "forward.problem"
    forward.write_text(text)
    adj = adjoint_problem(load_problem(forward), input, output, path=str(tmp_path / "adj.problem"), **kw)
    (tmp_path / "adj.problem").write_text(adj.text)
    patched = adjoint_board(adj, problem_ref="adj.problem")
    (tmp_path / "adj.board").write_text(patched.text)
    return adj, load_board(tmp_path / "adj.board")


FIRST_ORDER = """
independent t unit=s from=0 to=4
param a = 0.8
param b = 0.5
table x
  0 0
  4 0
end
var y
eq y' = -a*y + b*x(t)
"""


def test_first_order_variance_matches_the_closed_form(tmp_path):
    adj, board = _generate(tmp_path, FIRST_ORDER)
    a, b = 0.8, 0.5
    for t1 in (1.0, 2.5, 4.0):
        result = board.run(params={"t1": t1})
        expected = b * b * (1 - np.exp(-2 * a * t1)) / (2 * a)
        assert result.problem_traces()["sigma2"][-1] == pytest.approx(expected, rel=1e-7)
        assert adj.variance(t1) == pytest.approx(expected, rel=1e-9)
        assert not result.overloads
    report = check_board(board, params={"t1": 2.5})
    assert report.passed and report.worst_pct_fs < 1e-4, report.to_text()
    # the weighting function: g = b exp(-a (t1 - tau)) at T = t1 - tau, the adjoint problem's output
    assert "g" in report.variables and not any("not compared" in n for n in report.notes)
    g = board.run(params={"t1": 2.5})
    np.testing.assert_allclose(g["g"], b * np.exp(-a * g.problem_t), rtol=0, atol=1e-7)


def test_intensity_scales_the_variance(tmp_path):
    adj, board = _generate(tmp_path, FIRST_ORDER, intensity=3.0)
    expected = 3.0 * 0.25 * (1 - np.exp(-1.6 * 4.0)) / 1.6
    assert board.run().problem_traces()["sigma2"][-1] == pytest.approx(expected, rel=1e-7)


def test_time_varying_coefficient_from_a_function_euler_equation(tmp_path):
    # Y' + Y/(a + t) = X (docs/system-functions.md, the Euler equation): g(t1, τ) = (a + τ)/(a + t1), so
    # σ²(t1) = ((a + t1)³ - (a + t0)³) / (3 (a + t1)²)
    text = """
independent t from=0.5 to=4
param a = 1
function c(t) = 1/(a + t)
function x(t) = 0
var y
eq y' = -c(t)*y + x(t)
"""
    adj, board = _generate(tmp_path, text)
    assert "function c_r(T) = 1 / (a + (t1 - T))" in adj.text
    a, t0 = 1.0, 0.5
    for t1 in (2.0, 4.0):
        expected = ((a + t1) ** 3 - (a + t0) ** 3) / (3 * (a + t1) ** 2)
        assert adj.variance(t1) == pytest.approx(expected, rel=1e-9)
        # the board's function generator holds c on 401 straight segments
        assert board.run(params={"t1": t1}).problem_traces()["sigma2"][-1] == pytest.approx(expected, rel=1e-4)
    tau, g = adj.weighting(4.0, 11)
    assert g == pytest.approx((a + tau) / (a + 4.0), rel=1e-9)


SECOND_ORDER = """
independent t from=0 to=6
param z = 0.3
param w = 1.5
function x(t) = 0
var y
eq y'' = -2*z*w*y' - w**2*y + 0.7*x(t)
"""


def _van_loan(T: float) -> np.ndarray:
    """P(T) = ∫_0^T e^{As} B Bᵀ e^{Aᵀs} ds for the constant second-order system (closed form)."""
    z, w, b = 0.3, 1.5, 0.7
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [b]])
    M = np.block([[-A, B @ B.T], [np.zeros((2, 2)), A.T]])
    F = expm(M * T)
    return F[2:, 2:].T @ F[:2, 2:]


@pytest.mark.parametrize(("output", "index"), [("y", 0), ("y'", 1)])
def test_second_order_chain_matches_van_loan(tmp_path, output, index):
    adj, board = _generate(tmp_path, SECOND_ORDER, output=output)
    for t1 in (1.5, 6.0):
        expected = _van_loan(t1)[index, index]
        assert adj.variance(t1) == pytest.approx(expected, rel=1e-8)
        assert board.run(params={"t1": t1}).problem_traces()["sigma2"][-1] == pytest.approx(expected, rel=1e-6)
    assert check_board(board).passed


def test_wind_filter_terms_are_the_state_space_realization():
    system = linear_system(load_problem(BOARDS / wind_filter.FORWARD_PROBLEM), "x", "y")
    assert system.names == ("y", "s2") and system.output == "y" and system.output_state == 0
    # dλ_y/dT = -a0 λ_s2; dλ_s2/dT = λ_y - a1 λ_s2  (Aᵀ of A = [[0, 1], [-a0, -a1]])
    assert [(t.coefficient, t.factors, t.state) for t in system.adjoint_terms(0)] == [(-1.0, ("a0__call",), 1)]
    assert sorted((t.coefficient, t.factors, t.state) for t in system.adjoint_terms(1)) == [(-1.0, ("a1__call",), 1), (1.0, (), 0)]
    # g = b1 λ_y + (b0 - b1' - a1 b1) λ_s2
    terms = sorted((t.coefficient, t.factors, t.state) for t in system.weighting_terms())
    assert terms == [(-1.0, ("a1__call", "b1__call"), 1), (-1.0, ("db1__call",), 1), (1.0, ("b0__call",), 1), (1.0, ("b1__call",), 0)]


def test_hinges_are_the_table_itself():
    rng = np.random.default_rng(1)
    xs = np.sort(rng.uniform(-3, 5, 9))
    ys = rng.normal(size=9)
    c, hinges = hinge_terms(xs, ys)
    u = np.linspace(-6, 8, 501)
    value = c + sum(d * np.abs(u - x) for d, x in hinges)
    assert value == pytest.approx(np.interp(u, xs, ys), abs=1e-12)


def test_a_long_table_is_split_into_several_functions(tmp_path):
    xs = np.linspace(0, 4, 61)
    rows = "\n".join(f"  {float(x)!r} {float(0.5 + 0.3 * np.sin(3 * x))!r}" for x in xs)
    text = f"independent t from=0 to=4\ntable k\n{rows}\nend\nfunction x(t) = 0\nvar y\neq y' = -k(t)*y + x(t)\n"
    adj, board = _generate(tmp_path, text)
    assert "function k_r_3(T)" in adj.text
    problem = adj.at(4.0)
    T = np.linspace(0, 4, 37)
    assert problem.coefficient("k_r", T) == pytest.approx(np.interp(4.0 - T, xs, 0.5 + 0.3 * np.sin(3 * xs)), abs=1e-12)
    assert check_board(board).passed


@pytest.mark.parametrize(
    ("eq", "kwargs", "message"),
    [
        ("eq y' = -y + x(t)", {"input": "y"}, r"--input y: a variable; the white-noise input must be a table or function of t \(there are: x\)"),
        ("eq y' = -y + x(t)", {"output": "z"}, r"--output z: not a state of the problem \(the state is y\)"),
        ("eq y' = -y*y + x(t)", {}, r"forward.problem:7:9: error: eq y': the term -1 y y is not linear in the state and the input x"),
        ("eq y' = -y + y*x(t)", {}, "the term 1 x\\(t\\) y is not linear in the state and the input x"),
        ("eq y' = -y", {}, "the input x enters no equation of the problem"),
        ("eq y' = -y + x(t)", {"intensity": -1.0}, r"--intensity -1.0: expected a positive number"),
        ("eq y' = -y + x(t)/y", {}, "division by a variable"),
    ],
)
def test_problems_the_adjoint_cannot_take_are_refused(tmp_path, eq, kwargs, message):
    forward = tmp_path / "forward.problem"
    forward.write_text(f"independent t from=0 to=2\ntable x\n  0 0\n  2 0\nend\nvar y\n{eq}\n".replace("var y\n", "var y\n", 1))
    options = {"input": "x", "output": "y", **kwargs}
    with pytest.raises(ProblemError, match=message):
        adjoint_problem(load_problem(forward), options.pop("input"), options.pop("output"), **options)


def test_a_function_of_the_input_is_refused_and_a_forcing_is_left_out():
    text = "independent t from=0 to=2\nfunction x(t) = 0\nfunction u(t) = 2*x(t)\nvar y\neq y' = -y + u(t)\n"
    with pytest.raises(ProblemError, match=r"<string>:3:1: error: function u uses the input x"):
        linear_system(parse_problem(text), "x", "y")
    system = linear_system(parse_problem("independent t from=0 to=2\nfunction x(t) = 0\nvar y\neq y' = -y + x(t) + 3\n"), "x", "y")
    assert any("the term 3 1 holds neither a state nor the input" in w and "left out" in w for w in system.warnings)


def test_shipped_adjoint_board_and_problem_are_what_the_generator_writes():
    forward = load_problem(BOARDS / wind_filter.FORWARD_PROBLEM)
    adj = adjoint_problem(forward, "x", "y")
    assert adj.text == (BOARDS / wind_filter.ADJOINT_PROBLEM).read_text()
    patched = adjoint_board(adj, problem_ref=wind_filter.ADJOINT_PROBLEM)
    assert patched.text == (BOARDS / wind_filter.ADJOINT_BOARD).read_text()
    assert patched.time_scale == 1.0 and not patched.warnings


def test_shipped_data_files_are_what_the_module_writes(tmp_path):
    for name in ("wind_coefficients.csv",):
        shutil.copy(BOARDS / name, tmp_path / name)
    for path in wind_filter.write_data_files(tmp_path):
        assert path.read_text() == (BOARDS / path.name).read_text(), path.name
    slope = dict(wind_filter.slope_rows(WindModel.interim()))
    model = WindModel.interim()
    for h in (2.0, 2.5, 3.0, 4.5, 8.99):
        assert slope.get(h, np.interp(h, *zip(*sorted(slope.items())))) == pytest.approx(model.b1_slope(h), abs=1e-15)


@pytest.mark.parametrize("name", [wind_filter.FORWARD_BOARD, wind_filter.ADJOINT_BOARD])
def test_check_passes_on_both_wind_filter_boards(name):
    board = load_board(BOARDS / name)
    assert not [d for d in board.lint() if d.severity == "error"]
    report = check_board(board)
    assert report.passed and report.worst_pct_fs < 1e-6, report.to_text()


def test_forward_board_noise_is_the_problems_input_record():
    board = load_board(BOARDS / wind_filter.FORWARD_BOARD)
    n1 = board.element("N1")
    source = wind_filter.noise_source()
    assert (float(n1.param("q")), float(n1.param("dt"))) == (source.q, source.dt)
    result = board.run(until=1.0, samples=101)
    h, x = np.array(wind_filter.noise_rows(1.0)).T
    assert np.interp(h, result.problem_t, result.problem_traces()["x"]) == pytest.approx(x, abs=1e-12)


def test_recorded_weighting_function_is_the_digital_one():
    board = load_board(BOARDS / wind_filter.ADJOINT_BOARD)
    model = WindModel.interim()
    tr = board.run(params={"h1": 8.0}, samples=1401).problem_traces()
    tau, g = tr["tau"], tr["g"]
    away = np.min(np.abs(tau[:, None] - model.corners[None, :]), axis=1) > 1e-3  # g jumps at the corners
    digital = weighting_function(model, 8.0, 2.0, tau=np.clip(tau[away], 2.0, 8.0)).g
    assert np.max(np.abs(g[away] - digital)) < 1e-6 * np.max(np.abs(digital))


def test_covariance_from_two_runs_and_the_transform_circuit():
    board = load_board(BOARDS / wind_filter.ADJOINT_BOARD)
    model = WindModel.interim()
    first = board.run(params={"h1": 8.0}, samples=2001).problem_traces()
    second = with_playback(board, first["tau"], first["g"]).run(params={"h1": 4.5})
    assert second.problem_traces()["R"][-1] == pytest.approx(lyapunov_covariance(model, 8.0, 4.5, 2.0), rel=1e-4)
    from analogsim.analysis.sysfun import solve_system_function

    H = solve_system_function(model, 0.1, 2.0, 6.0, init="zero", h_eval=[6.0]).H[0]
    tr = with_transform(board, 0.1, 0.05).run(params={"h1": 6.0}).problem_traces()
    assert complex(tr["Hr"][-1], tr["Hi"][-1]) == pytest.approx(H, abs=1e-7)
    with pytest.raises(ProblemError, match="the board has no channel 'g': not an adjoint board"):
        with_transform(load_board(BOARDS / "harmonic_oscillator.board"), 0.1, 0.05)


def test_adjoint_command_writes_board_and_problem(cli, tmp_path):
    for name in (wind_filter.FORWARD_PROBLEM, "wind_coefficients.csv", wind_filter.SLOPE_FILE, wind_filter.NOISE_FILE):
        shutil.copy(BOARDS / name, tmp_path / name)
    out = tmp_path / "adj.board"
    status, stdout, err = cli("adjoint", tmp_path / wind_filter.FORWARD_PROBLEM, "--input", "x", "--output", "y", "-o", out)
    assert status == 0, err
    assert "--set h1=VALUE, default 9" in stdout
    assert (tmp_path / "adj.problem").is_file()
    status, stdout, _ = cli("run", out, "--set", "h1=5", "--json")
    assert status == 0 and '"sigma2":' in stdout
    status, stdout, _ = cli("check", out, "--set", "h1=5")
    assert status == 0 and "PASSED" in stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--input", "x", "--output", "y", "-o", "adj.txt"], "-o {dir}/adj.txt: a board file ends in .board"),
        (["--input", "x", "--output", "y", "-o", "forward.board"], "the adjoint problem would overwrite the forward problem"),
        (["--input", "q", "--output", "y", "-o", "adj.board"], "--input q: not a table or function of the problem"),
        (["--input", "x", "--output", "y", "-o", "adj.board", "--time-scale", "100"], "time scale 100 makes a coefficient of"),
    ],
)
def test_adjoint_command_errors_are_one_line(cli, tmp_path, args, message):
    (tmp_path / "forward.problem").write_text(FIRST_ORDER)
    args = [a if not a.endswith((".board", ".txt")) else str(tmp_path / a) for a in args]
    status, stdout, err = cli("adjoint", tmp_path / "forward.problem", *args)
    assert status == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and message.format(dir=tmp_path) in err
