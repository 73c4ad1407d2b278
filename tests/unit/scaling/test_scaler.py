"""The automatic scaler: worked example, generated boards, and a property test
(scale -> run -> check) on random stable linear problems."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import analogsim
from analogsim.verify.compare import check_board
from analogsim.errors import ProblemError
from analogsim.netlist import load_board
from analogsim.problem import load_problem, parse_problem
from analogsim.scaling import scaling_table
from analogsim.analysis.maxima import nice_ceiling, nice_floor
from analogsim.scaling.scaler import scale_problem

from tests.support import BOARDS, ROOT


def test_nice_numbers():
    assert [nice_ceiling(x) for x in (0.84, 1.0, 1.2, 2.1, 3, 6, 0.011)] == [1, 1, 2, 2.5, 5, 10, 0.02]
    assert [nice_floor(x) for x in (0.84, 1.0, 3, 0.5, 0.049)] == [0.5, 1, 2.5, 0.5, 0.025]


def test_worked_example_reproduces_the_table_in_the_docs(tmp_path, cli):
    out = tmp_path / "msd.board"
    (tmp_path / "mass_spring_damper.problem").write_text((BOARDS / "mass_spring_damper.problem").read_text())
    status, _, err = cli("scale", tmp_path / "mass_spring_damper.problem", "-o", out)
    assert status == 0, err
    doc = (ROOT / "docs" / "scaling.md").read_text()
    shown = doc.split("<!-- worked example table -->", 1)[1].split("<!-- end of worked example table -->", 1)[0].strip()
    assert scaling_table(load_board(out)).to_markdown().strip().replace("msd", "mass_spring_damper") == shown


def test_worked_example_uses_gain_ten_and_a_slower_time_scale():
    scaled = scale_problem(load_problem(BOARDS / "mass_spring_damper.problem"), problem_ref="mass_spring_damper.problem")
    assert scaled.time_scale == 0.5  # by hand: 10 / 20
    gains = {i.gain for el in scaled.board.elements for i in el.inputs}
    assert 10.0 in gains
    pots = {el.param("k") for el in scaled.board.elements if el.kind == "pot"}
    assert pots == {"0.2"}  # c/m = 4, halved to 2, on a gain-10 input


def test_shipped_generated_board_is_what_the_scaler_writes():
    problem = load_problem(BOARDS / "mass_spring_damper.problem")
    scaled = scale_problem(problem, problem_ref="mass_spring_damper.problem")
    assert analogsim.loads(scaled.text) == load_board(BOARDS / "mass_spring_damper.board")


@pytest.mark.parametrize("name", ["mass_spring_damper", "harmonic_oscillator", "damped_oscillator"])
def test_generated_boards_pass_at_a_hundredth_of_a_percent(name, tmp_path):
    (tmp_path / f"{name}.problem").write_text((BOARDS / f"{name}.problem").read_text())
    scaled = scale_problem(load_problem(tmp_path / f"{name}.problem"), problem_ref=f"{name}.problem")
    path = tmp_path / "g.board"
    path.write_text(scaled.text)
    report = check_board(load_board(path), tolerance_pct=0.01)
    assert report.passed, report.to_text()
    assert not [d for d in load_board(path).lint() if d.severity == "error"]


def test_missing_maxima_come_from_an_estimate_run_with_a_warning():
    text = "independent t from=0 to=10\nvar x\ninit x = 0.3\neq x' = -0.5*x\n"
    scaled = scale_problem(parse_problem(text))
    assert scaled.maxima["x"] == 0.5  # 0.3 * 1.25 = 0.375 -> 0.5
    assert any("estimated from a digital run" in w and "1.25" in w for w in scaled.warnings)


def test_stated_maximum_exceeded_by_the_estimate_run_warns():
    text = "independent t from=0 to=3\nvar x max=1\ninit x = 0.5\neq x' = 0.5*x\n"
    scaled = scale_problem(parse_problem(text))
    assert any("above its stated maximum 1" in w for w in scaled.warnings)


def test_small_pot_setting_warns():
    text = "independent t from=0 to=10\nvar x max=1\nmax x' = 1\ninit x = 0.5\neq x'' = -x - 0.01*x'\n"
    scaled = scale_problem(parse_problem(text))
    assert any("below 0.05" in w for w in scaled.warnings)


def test_time_scale_too_fast_is_refused():
    text = "independent t from=0 to=1\nvar x max=1\ninit x = 0.5\neq x' = -5*x\n"
    with pytest.raises(ProblemError, match=r"time scale 4 makes a coefficient of 20, above the 10"):
        scale_problem(parse_problem(text), time_scale=4)


def test_unpatchable_equation_is_refused_with_its_line():
    text = "independent t from=0 to=1\nvar x max=1\ninit x = 0.5\neq x' = sin(x)\n"
    with pytest.raises(ProblemError, match=r"needs a function generator of that variable"):
        scale_problem(parse_problem(text, "p.problem"))


def test_table_coefficient_becomes_a_function_generator(tmp_path):
    text = (
        "independent t unit=s from=0 to=4\n"
        "table a\n0 0.5\n2 1.5\n4 1.0\nend\n"
        "var x max=1\ninit x = 0.8\neq x' = -a(t)*x\n"
    )
    (tmp_path / "p.problem").write_text(text)
    scaled = scale_problem(load_problem(tmp_path / "p.problem"), problem_ref="p.problem")
    kinds = [el.kind for el in scaled.board.elements]
    assert "fgen" in kinds and "mul" in kinds
    (tmp_path / "p.board").write_text(scaled.text)
    report = check_board(load_board(tmp_path / "p.board"), tolerance_pct=0.01)
    assert report.passed, report.to_text()


@st.composite
def stable_linear_problem(draw):
    """x' = A x with A = -(M Mᵀ + εI) + S (S skew): every eigenvalue has a negative real part."""
    n = draw(st.integers(1, 3))
    m = np.array(draw(st.lists(st.floats(-1.5, 1.5), min_size=n * n, max_size=n * n))).reshape(n, n)
    s = np.array(draw(st.lists(st.floats(-2, 2), min_size=n * n, max_size=n * n))).reshape(n, n)
    a = -(m @ m.T + 0.2 * np.eye(n)) + (s - s.T) / 2
    x0 = draw(st.lists(st.floats(-1, 1).filter(lambda v: abs(v) > 0.05), min_size=n, max_size=n))
    lines = ["independent t unit=s from=0 to=6"]
    for i in range(n):
        lines += [f"var x{i}", f"init x{i} = {x0[i]!r}"]
    for i in range(n):
        rhs = " + ".join(f"({float(a[i, j])!r})*x{j}" for j in range(n))
        lines.append(f"eq x{i}' = {rhs}")
    return "\n".join(lines) + "\n"


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=stable_linear_problem())
def test_property_scale_run_check_on_random_stable_linear_problems(text, tmp_path_factory):
    folder = tmp_path_factory.mktemp("p")
    (folder / "p.problem").write_text(text)
    scaled = scale_problem(load_problem(folder / "p.problem"), problem_ref="p.problem")
    (folder / "p.board").write_text(scaled.text)
    report = check_board(load_board(folder / "p.board"))
    assert report.passed, text + "\n" + scaled.text + "\n" + report.to_text()


def test_a_constant_terms_pot_says_it_is_a_constant():
    from analogsim.problem import parse_problem
    from analogsim.scaling.scaler import scale_problem

    text = "independent t unit=s from=0 to=2\nvar x unit=m max=10\nmax x' = 10\neq x'' = 4 - x\n"
    board = scale_problem(parse_problem(text, "c.problem")).text
    pot = next(line for line in board.splitlines() if " -ref " in line and " pot " in line)
    assert pot.split("#", 1)[1].strip() == "the constant 4 in x'': coefficient 0.4"  # 4 / (the max 10 of x', which A1 integrates it into)
