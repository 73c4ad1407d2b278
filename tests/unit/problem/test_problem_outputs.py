"""The `output NAME = EXPR [unit=U] [max=M]` statement: grammar, exact traces, the scaler's summer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analogsim.verify.compare import check_board
from analogsim.errors import AnalogsimError, ExpressionError, ParseError, ProblemError
from analogsim.netlist import load_board
from analogsim.problem import load_problem, parse_problem, solve_exact
from analogsim.problem.writer import format_problem
from analogsim.scaling.scaler import scale_problem

# x'' = -w^2 x from x(0) = 1: x = cos(w t); the energy E = (x'^2 + w^2 x^2)/2 = w^2/2 for all t
BASE = """title Oscillator with outputs
independent t unit=s from=0 to=4
param w = 2
table k
  0 1
  2 3
  4 2
end
var x unit=m max=1
max x' = 2.5
init x = 1
eq x'' = -w**2*x
"""


def problem(extra: str, path: str = "o.problem"):
    return parse_problem(BASE + extra, path)


def test_output_is_parsed_with_its_options():
    p = problem("output E = 0.5*x'**2 + 0.5*w**2*x**2 unit=J max=5\noutput P = k(t)*x\n")
    assert list(p.outputs) == ["E", "P"]
    assert p.outputs["E"].unit == "J" and p.outputs["E"].max == 5.0
    assert p.outputs["P"].max is None and p.outputs["P"].formula.text == "k(t)*x"
    assert p.units()["E"] == "J"
    assert "E" not in p.state_names()


def test_exact_solver_traces_outputs():
    p = problem("output E = 0.5*x'**2 + 0.5*w**2*x**2 unit=J\noutput P = k(t)*x - t\n")
    t = np.linspace(0.0, 4.0, 41)
    s = solve_exact(p, t_eval=t)
    np.testing.assert_allclose(s.traces["E"], 2.0, rtol=1e-9)  # w^2/2, the energy is conserved
    k = np.interp(t, [0, 2, 4], [1, 3, 2])
    np.testing.assert_allclose(s.traces["P"], k * np.cos(2.0 * t) - t, atol=1e-8)
    np.testing.assert_allclose(p.output_values(1.0, [math.cos(2.0), -2 * math.sin(2.0)])["E"], 2.0, rtol=1e-12)


def test_writer_round_trip_keeps_outputs():
    p = problem("output E = 0.5*x'**2 unit=J max=2*w\n")
    text = format_problem(p)
    assert "output E = 0.5*x'**2 unit=J max=2*w" in text
    again = parse_problem(text, "o.problem")
    assert again.outputs["E"].max == 4.0 and again.outputs["E"].unit == "J"


@pytest.mark.parametrize(
    "line, error, message",
    [
        ("output E = x'' unit=J", ProblemError, r"x'' on the right of output E"),
        ("output E = F + x", ExpressionError, r"unknown name 'F' in output E"),
        ("output x = 1", ProblemError, r"'x' is already declared as a variable"),
        ("output E = x unit=J unit=m", ParseError, r"option unit= given twice"),
        ("output E = x foo=1", ParseError, r"unknown option foo= for output"),
        ("output E =  unit=J", ParseError, r"expected an expression after '='"),
        ("output E = x max=-1", ProblemError, r"max= of output 'E' is -1.0: expected a positive number"),
        ("output E = k(x)", ExpressionError, r"tables and functions take only the independent variable"),
        ("output E = x\nvar y\neq y' = E", ExpressionError, r"E \(an output\) cannot be used in eq y'"),
        ("output E = x\noutput G = E", ExpressionError, r"E \(an output\) cannot be used in output G"),
    ],
)
def test_output_errors_name_the_place(line, error, message):
    with pytest.raises(error, match=message) as info:
        problem(line + "\n")
    assert isinstance(info.value, AnalogsimError)
    assert str(info.value).startswith("o.problem:")


def test_scaler_forms_outputs_with_a_summer_and_check_passes(tmp_path):
    (tmp_path / "o.problem").write_text(
        BASE + "output E = 0.5*x'**2 + 0.5*w**2*x**2 unit=J max=5\noutput P = k(t)*x - t\n", encoding="utf-8")
    scaled = scale_problem(load_problem(tmp_path / "o.problem"), problem_ref="o.problem")
    board = scaled.board
    sums = [el for el in board.elements if el.kind == "sum"]
    assert sorted(el.output.lstrip("-") for el in sums) == ["E", "P"]
    channels = {ch.name: ch for ch in board.channels}
    assert abs(channels["E"].scale) == 5.0 and channels["E"].unit == "J"
    # |P| = |k(t) cos 2t - t| peaks near 4.3 (t about 1.75); 1.25 times that, rounded up to 1, 2, 2.5, 5 x 10^n, is 10
    t = np.linspace(0.0, 4.0, 4001)
    peak = np.max(np.abs(np.interp(t, [0, 2, 4], [1, 3, 2]) * np.cos(2 * t) - t))
    assert peak >= 4 - 2 * math.cos(8.0) and 5 < 1.25 * peak <= 10
    assert abs(channels["P"].scale) == 10.0
    assert any("maximum of output P estimated" in w for w in scaled.warnings)
    (tmp_path / "o.board").write_text(scaled.text, encoding="utf-8")
    report = check_board(load_board(tmp_path / "o.board"))
    assert report.passed and {"E", "P"} <= set(report.variables)
    assert report.variables["E"].error_pct_fs < 1e-4


def test_scaler_refuses_an_output_whose_maximum_is_too_small(tmp_path):
    (tmp_path / "o.problem").write_text(BASE + "output E = 100*x unit=J max=1\n", encoding="utf-8")
    with pytest.raises(ProblemError, match=r"output E: the term 100 x needs the coefficient 100 .*at least 10"):
        scale_problem(load_problem(tmp_path / "o.problem"))
