"""Reliability and security: safe expressions, resource limits, numerical
faults named by element and time, files kept to the board's folder, outputs
only where the user said (docs/reliability.md)."""

from __future__ import annotations

import math
import os
import re

import numpy as np
import pytest

import analogsim
from analogsim.io import files
from analogsim.errors import AnalogsimError, ExpressionError, ParseError, RunError
from analogsim.expr import MAX_DEPTH, MAX_LENGTH, MAX_LITERAL, parse_expr
from analogsim.runtime.guard import MAX_SAMPLES, DivergenceError, NonFiniteError, SolverFailure, StepLimitError, WallTimeError
from analogsim.netlist import grammar as g
from analogsim.netlist import parser
from analogsim.netlist.ir import Input
from analogsim.netlist import load_board
from analogsim.problem import load_problem, parse_problem

from tests.support import BOARDS

# -- safe expressions ------------------------------------------------------------------------------

REFUSED = {
    "x.real": "attribute access",
    "(1).__class__.__bases__": "attribute access",
    "[1, 2][0]": "subscripts",
    "[1, 2]": "lists",
    "x[0]": "subscripts",
    "__import__('os')": "call of '__import__'",
    "open('/etc/passwd')": "call of 'open'",
    "eval('1')": "call of 'eval'",
    "getattr(x, 'real')": "call of 'getattr'",
    "(lambda: 1)()": "a computed function",
    "lambda: 1": "lambdas",
    "[v for v in (1, 2)]": "comprehensions",
    "{v for v in (1, 2)}": "comprehensions",
    "{v: v for v in (1, 2)}": "comprehensions",
    "sum(v for v in (1, 2))": "call of 'sum'",
    "__class__": "leading underscore",
    "_secret + 1": "leading underscore",
    "'text'": "only numbers",
    "1j": "only numbers",
    "x if x else 1": "conditional",
    "x == 1": "comparisons",
    "x % 2": "operator Mod",
    "sin(x=1)": "keyword arguments",
    "atan2(1)": "with 1 arguments",
    "1e309": "overflows to infinity",
    "9" * (MAX_LITERAL + 1): f"longer than {MAX_LITERAL}",
    "1" + "+1" * 70: f"deeper than {MAX_DEPTH}",
    "1+" * (MAX_LENGTH // 2) + "1": f"longer than {MAX_LENGTH}",
    "\uff58 + 1": "ASCII",  # a full-width x, which Python would read as x
}


@pytest.mark.parametrize("text", sorted(REFUSED))
def test_safe_expressions_refuse(text):
    with pytest.raises(ExpressionError) as info:
        parse_expr(text)
    assert REFUSED[text] in info.value.message


def test_refused_expressions_are_never_run(tmp_path):
    trap = tmp_path / "made"
    for text in (f"open({str(trap)!r}, 'w')", f"__import__('pathlib').Path({str(trap)!r}).touch()"):
        with pytest.raises(ExpressionError):
            parse_expr(text)
    assert not trap.exists()


@pytest.mark.parametrize("text", ["9**9**9**9", "2**10**10", "(10**10)**(10**10)", "exp(exp(exp(10)))"])
def test_huge_powers_overflow_at_once_and_are_refused(text):
    # the evaluator overflows to inf at the first power too large, instead of computing the digits
    expr = parse_expr(text)
    assert expr.evaluate() == math.inf
    with pytest.raises(ExpressionError, match="evaluates to inf"):
        expr.value()


def test_expressions_follow_ieee_arithmetic_not_python_exceptions():
    # param values are Python floats: 1/0 is inf and (-8)**(1/3) NaN, never ZeroDivisionError or a complex
    assert parse_expr("a / b").evaluate({"a": 1.0, "b": 0.0}) == math.inf
    assert math.isnan(parse_expr("a ** (1/3)").evaluate({"a": -8.0}))
    with pytest.raises(ExpressionError, match="evaluates to inf"):
        parse_expr("a / b").value({"a": 1.0, "b": 0.0})


def test_a_board_param_that_divides_by_zero_is_one_located_error():
    board = analogsim.loads("param z = 0\nparam k = 1/z\nR1 ref r\nP1 pot q r k=k\nA1 inv y q\n", "z.board")
    errors = [d for d in board.lint() if d.severity == "error"]
    assert errors and errors[0].location.line == 2 and "inf" in errors[0].message


def test_a_problem_function_dividing_by_zero_gives_inf_not_an_exception():
    problem = parse_problem("independent t from=0 to=1\nfunction u(t) = 1/(t - t)\nvar x\neq x' = u(t)\n")
    assert problem.rhs(0.0, np.array([0.0]))[0] == math.inf


def test_hostile_settings_in_a_board_are_refused_with_their_column():
    with pytest.raises(ExpressionError) as info:
        analogsim.loads("R1 ref r\nP1 pot q r k=__import__('os').getcwd()\n", "h.board")
    assert (info.value.line, info.value.col) == (2, 14)


def test_generated_code_holds_no_text_of_the_board():
    board = analogsim.loads(
        "param gainzz = 0.5\nRzq1 ref netzzref\nPzq2 pot netzzpot netzzref k=gainzz\n"
        "Azq3 int netzzstate netzzpot ic=0\nAzq4 sum netzzsum netzzstate*2\n",
        "t.board",
    )
    source = board.compile().source
    assert "zz" not in source and "zq" not in source
    assert set(re.findall(r"[A-Za-z_]\w*", source)) <= {
        "def", "return", "t", "x", "y", "_nets", "_rhs", "_rhs_batch", "_array", "_empty", "_d", "reshape", "tolist",
        "shape", *(f"n{i}" for i in range(10)),
    } | {w for w in re.findall(r"_\w+", source)}


# -- resource limits -------------------------------------------------------------------------------


def test_file_size_limits(tmp_path):
    big = tmp_path / "big.board"
    big.write_text("# " + "x" * g.MAX_FILE_BYTES + "\n")
    with pytest.raises(ParseError, match=f"more than the limit of {g.MAX_FILE_BYTES}"):
        load_board(big)
    bigp = tmp_path / "big.problem"
    bigp.write_text("# " + "x" * 1_000_000 + "\n")
    with pytest.raises(AnalogsimError, match="1000000"):
        load_problem(bigp)


def test_statement_limit_names_the_line():
    text = "R1 ref r\n" + "".join(f"A{i} inv y{i} r\n" for i in range(1, g.MAX_STATEMENTS + 5))
    with pytest.raises(ParseError, match=f"more than {g.MAX_STATEMENTS} statements") as info:
        analogsim.loads(text)
    assert info.value.line == g.MAX_STATEMENTS + 1


def test_input_limits(monkeypatch):
    ok = analogsim.loads("R1 ref r\nA1 sum y " + " ".join(["r"] * g.MAX_INPUTS) + "\n")
    assert len(ok.compile().board.elements[1].inputs) == g.MAX_INPUTS
    for n in (g.MAX_INPUTS + 1, 100_000):
        made = []
        # the limit is checked before the inputs are read: at most a few past it are ever made
        monkeypatch.setattr(parser, "Input", lambda *args: made.append(args) or Input(*args))
        with pytest.raises(ParseError, match=f"more than the limit of {g.MAX_INPUTS}") as info:
            analogsim.loads("R1 ref r\nA1 sum y " + " ".join(["r"] * n) + "\n")
        assert info.value.line == 2 and len(made) <= g.MAX_INPUTS + 8
    lines = ["R1 ref r"] + [f"A{i} sum y{i} " + " ".join(["r"] * 200) for i in range(1, 102)]
    with pytest.raises(ParseError, match=f"more than {g.MAX_CONNECTIONS} input connections") as info:
        analogsim.loads("\n".join(lines))
    assert info.value.line == 102  # A101: its inputs take the board past the limit


def test_table_point_limit():
    rows = "".join(f"{i} 0\n" for i in range(g.MAX_TABLE_POINTS + 1))
    with pytest.raises(ParseError, match=f"more than the limit of {g.MAX_TABLE_POINTS}"):
        analogsim.loads(f"table t\n{rows}end\nR1 ref r\nF1 fgen y r table=t\n")


def test_long_chains_compile():
    # an integrator chain thousands long: no recursion limit in the compiler's passes
    lines = ["R0 ref n0"] + [f"A{i} int n{i} n{i - 1}" for i in range(1, 2001)]
    compiled = analogsim.loads("\n".join(lines)).compile()
    assert compiled.n_states == 2000
    assert np.all(compiled.timing.rates[:1] == -1.0)  # A1 integrates the reference: affine in time


def test_include_depth_and_cycles(tmp_path):
    for i in range(g.MAX_INCLUDE_DEPTH + 2):
        nxt = f"include X b{i + 1}.board\n" if i < g.MAX_INCLUDE_DEPTH + 1 else ""
        (tmp_path / f"b{i}.board").write_text(f"{nxt}R1 ref r{i}\nA1 inv y{i} r{i}\n")
    with pytest.raises(ParseError, match=f"nested more than {g.MAX_INCLUDE_DEPTH} deep"):
        load_board(tmp_path / "b0.board")
    (tmp_path / "c1.board").write_text("include X c2.board\nR1 ref r\n")
    (tmp_path / "c2.board").write_text("include Y c1.board\nR1 ref r\n")
    with pytest.raises(ParseError, match="include cycle c1.board -> c2.board -> c1.board") as info:
        load_board(tmp_path / "c1.board")
    assert info.value.line == 1


def test_sample_limit():
    board = load_board(BOARDS / "harmonic_oscillator.board")
    with pytest.raises(RunError, match=f"more than the {MAX_SAMPLES}"):
        board.run(until=1.0, samples=MAX_SAMPLES + 1)


# -- run guards and numerical faults ---------------------------------------------------------------

OSCILLATOR = "A1 int x xd ic=1\nA2 int xd mx\nA3 inv mx x\n"  # x'' = -x


def test_step_limit_stops_a_run_far_longer_than_its_time_constants():
    board = analogsim.loads(OSCILLATOR + "operate 1e300\n", "o.board")
    # refused up front, from the time constants, not after 20,000 steps
    with pytest.raises(StepLimitError, match=r"would take about .* solver steps, more than its limit of 20000") as info:
        board.run(max_steps=20_000)
    assert "1e+300 times the time constant" in info.value.message and info.value.line == 4
    with pytest.raises(StepLimitError, match="more than 50 solver steps"):
        board.run(until=100.0, max_steps=50)


def test_a_stiff_board_is_diagnosed_and_runs_with_an_implicit_method():
    board = analogsim.loads("A1 int x x*1000000 ic=1\n", "s.board")
    with pytest.raises(StepLimitError, match="stiff: its fastest mode decays with a time constant of 1e-06 s") as info:
        board.run(until=100.0, max_steps=20_000)
    assert "--method Radau" in info.value.message
    result = board.run(until=100.0, method="Radau", samples=11)
    assert abs(result.final["x"]) < 1e-9  # e^(-1e8)


def test_wall_time_limit():
    board = analogsim.loads(OSCILLATOR, "o.board")
    with pytest.raises(WallTimeError, match="wall-time limit of 0.3 s"):
        board.run(until=1e9, max_steps=0, timeout=0.3)


def _numbers(pattern: str, text: str) -> list[float]:
    return [float(v) for v in re.search(pattern, text).groups()]


def test_divergence_names_the_integrator_the_time_and_the_overloads():
    # x' = x from 1: the guard stops at the first step beyond 1e6 machine units, where x = e^t
    board = analogsim.loads("A1 int x m ic=1\nA2 inv m x\n", "d.board")
    with pytest.raises(DivergenceError) as info:
        board.run(until=100.0)
    err = info.value
    value, t = _numbers(r"reached \+?([-+\de.]+) machine units, beyond the divergence level of 1e\+06, at t=([\d.e+-]+) s", err.message)
    assert value > 1e6 and math.log(value) == pytest.approx(t, abs=2e-3)  # closed form: x = e^t
    assert err.line == 1 and "A1 (net 'x') diverged" in err.message
    assert "(overloaded first: A1 at t=" in err.message  # |x| > 1 from the start


def test_finite_time_blow_up_ends_with_a_diagnosis():
    # x' = x^2 from 1 blows up at t = 1
    text = "A1 int x m ic=1\nM1 mul p x x\nA2 inv m p\n"
    with pytest.raises(DivergenceError, match=r"A1 \(net 'x'\) diverged.*at t=0.99999") as info:
        analogsim.loads(text, "b.board").run(until=2.0)
    assert info.value.line == 1
    with pytest.raises(SolverFailure, match=r"the solver stopped at t=1 s.*integrating OP from 0 to 2 s.*finite-time blow-up"):
        analogsim.loads(text, "b.board").run(until=2.0, diverge=0)


def test_nan_and_inf_name_the_element_and_time():
    # a summer with two inputs of gain 1e308 overflows at IC
    with pytest.raises(NonFiniteError, match=r"A1 \(net 's'\) became -inf at t=0 s") as info:
        analogsim.loads("R1 ref r\nA1 sum s r*1e308 r*1e308\n", "n.board").run(until=1.0)
    assert info.value.line == 2
    # a rate beyond what any step can follow: the integrator is named
    board = analogsim.loads("A1 int x m ic=1\nA2 inv m x\nA3 sum s x*1e303\nA4 int z s\n", "n.board")
    with pytest.raises(SolverFailure, match=r"stopped at t=0 s .*A4 integrates at 1e\+303 machine units per second") as info:
        board.run(until=30.0, diverge=0)
    assert info.value.line == 4


def test_a_non_finite_derivative_in_a_trial_step_is_kept_for_the_diagnosis():
    from types import SimpleNamespace

    from analogsim.runtime.guard import RunGuard

    compiled = analogsim.loads("A1 int x m ic=1\nA2 inv m x\nM1 mul p x x\nA3 sum s p*1e300\nA4 int z s\n", "n.board").compile()
    guard = RunGuard(compiled)
    with guard.solving(0.0, 5.0):
        rhs = guard.checked(compiled.rhs)
        rhs(0.5, np.array([1.0, 0.0]))  # finite
        rhs(0.75, np.array([1e200, 0.0]))  # p = 1e400: A3 goes beyond floating point
        rhs(0.8, np.array([1e250, 0.0]))
    error = guard.failure(SimpleNamespace(message="Required step size is less than spacing between numbers."), 0.0, 5.0)
    assert "M1 (net 'p') = inf at t=0.75 s, beyond floating point" in error.message
    assert error.line == 3


def test_guard_options_are_checked():
    board = load_board(BOARDS / "harmonic_oscillator.board")
    for bad in ({"max_steps": -1}, {"max_steps": 1.5}, {"timeout": 0}, {"timeout": "soon"}, {"diverge": -1}):
        with pytest.raises(RunError):
            board.run(until=1.0, **bad)


def test_guards_leave_the_shipped_boards_alone():
    result = load_board(BOARDS / "harmonic_oscillator.board").run(until=2 * math.pi)
    assert result.final["x"] == pytest.approx(0.5, abs=1e-8)
    assert not {"max_steps", "timeout", "diverge"} & set(result.solver)


# -- files -----------------------------------------------------------------------------------------


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "outside.csv").write_text("x,y\n0,0\n1,0.5\n")
    inside = tmp_path / "b"
    inside.mkdir()
    (inside / "t.csv").write_text("x,y\n0,0\n1,0.5\n")
    return inside


def _table_board(folder, file: str):
    path = folder / "t.board"
    path.write_text(f"table t file={file}\nR1 ref r\nF1 fgen y r table=t\n")
    return path


@pytest.mark.parametrize("file", ["../outside.csv", "sub/../../outside.csv", "ABS"])
def test_tables_may_not_leave_the_folder(folder, file):
    file = str(folder.parent / "outside.csv") if file == "ABS" else file
    path = _table_board(folder, file)
    with pytest.raises(ParseError, match="outside the board's folder") as info:
        load_board(path)
    assert info.value.line == 1
    with files.allow_outside():
        assert load_board(path).table("t").y == (0.0, 0.5)
    with pytest.raises(ParseError):  # the permission ends with the block
        load_board(path)


def test_symlinks_out_loops_fifos_and_folders_are_refused(folder):
    os.symlink(folder.parent / "outside.csv", folder / "link.csv")
    os.symlink("loop.csv", folder / "loop.csv")
    os.mkfifo(folder / "fifo.csv")
    (folder / "dir.csv").mkdir()
    expected = {
        "link.csv": "outside the board's folder",
        "loop.csv": "cannot resolve the path",
        "fifo.csv": "not a regular file",
        "dir.csv": "is a folder",
    }
    for file, message in expected.items():
        with pytest.raises(ParseError, match=message):  # (a FIFO opened would block here for ever)
            load_board(_table_board(folder, file))


def test_problem_tables_may_not_leave_the_folder(folder):
    path = folder / "p.problem"
    path.write_text("independent t from=0 to=1\ntable a file=../outside.csv\nvar x\neq x' = a(t)\n")
    with pytest.raises(ParseError, match="outside the problem file's folder"):
        load_problem(path)
    with files.allow_outside():
        assert load_problem(path).tables["a"].y.tolist() == [0.0, 0.5]


def test_allow_outside_on_the_command_line(folder, cli):
    path = _table_board(folder, "../outside.csv")
    status, out, _ = cli("lint", path)
    assert status == 2 and "outside the board's folder" in out
    status, out, _ = cli("lint", "--allow-outside", path)
    assert status == 1 and "outside the board's folder" not in out  # only the warning that y is read by nothing


def test_outputs_go_only_where_the_user_said(tmp_path, cli, monkeypatch):
    board = tmp_path / "h.board"
    board.write_text((BOARDS / "harmonic_oscillator.board").read_text())
    (tmp_path / "harmonic_oscillator.problem").write_text((BOARDS / "harmonic_oscillator.problem").read_text())
    monkeypatch.chdir(tmp_path)
    before = set(os.listdir(tmp_path))
    status, _, err = cli("run", board, "--until", "1", "--csv", "out.csv", "--samples", "11")
    assert status == 0, err
    assert set(os.listdir(tmp_path)) - before == {"out.csv"}
    original = board.read_bytes()
    for args, message in (
        (("--csv", "h.board/out.csv"), "h.board' is not a folder"),  # a file in the way (missing folders are made)
        (("--csv", str(board)), "would overwrite"),
        (("--csv", "."), "is a folder"),
        (("--plot", "chart.nosuchformat"), "cannot write the plot"),
    ):
        status, out, err = cli("run", board, "--until", "1", "--samples", "11", *args)
        assert status == 2 and message in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1
    assert board.read_bytes() == original
    assert set(os.listdir(tmp_path)) - before == {"out.csv"}


def test_cli_run_reports_guard_stops_in_one_line(tmp_path, cli):
    path = tmp_path / "o.board"
    path.write_text(OSCILLATOR + "operate 1e300\n")
    status, out, err = cli("run", path, "--max-steps", "3000")
    assert status == 2 and err.count("\n") == 1
    assert err.startswith(f"{path}:4:1: error: the run would take about")
    status, _, err = cli("run", path, "--until", "1e9", "--max-steps", "0", "--timeout", "0.2")
    assert status == 2 and "wall-time limit of 0.2 s" in err


def test_batched_sweeps_have_the_same_guards():
    from analogsim.runtime.sweep import sweep_board

    text = "param k = 1\nA1 int x p*1000000 ic=1\nR1 ref r\nP1 pot kk r k=k\nM1 mul p x kk\n"
    board = analogsim.loads(text, "s.board")  # x' = -1e6 k x: stiff for an explicit method
    with pytest.raises(StepLimitError, match="more than its limit of 5000"):
        sweep_board(board, "k", [0.5, 1.0], until=100.0, max_steps=5000)
    grow = analogsim.loads(text.replace("p*1000000", "m") + "A2 inv m p\n", "s.board")  # x' = k x
    with pytest.raises(DivergenceError, match=r"A1 \(net 'x'\) diverged"):
        sweep_board(grow, "k", [0.5, 1.0], until=100.0)


def test_ensembles_have_the_same_guards():
    from analogsim.runtime.ensemble import run_ensemble

    grow = analogsim.loads("A1 int x m ic=1\nA2 inv m x\n", "e.board")  # x' = x
    with pytest.raises(DivergenceError, match=r"A1 \(net 'x'\) diverged"):
        run_ensemble(grow, 3, until=100.0)
    with pytest.raises(StepLimitError, match="more than 20 solver steps"):
        run_ensemble(analogsim.loads(OSCILLATOR, "o.board"), 3, until=100.0, max_steps=20)
