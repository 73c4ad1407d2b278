"""No run grows without bound: the run guards see every attempted step, every
command has a wall-clock budget, a NaN tolerance is refused up front, and the
budgets of each profile are said (docs/reliability.md)."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.deadline import WallTimeError, deadline
from analogsim.errors import RunError
from analogsim.runtime.guard import MAX_STEPS, NonFiniteError, RunGuard, StepLimitError
from analogsim.runtime.integrate import METHODS

from tests.support import BOARDS

#: A table read at exactly its middle breakpoint, where the segment after it has an infinite slope.
TABLE_BOARD = """title spike
operate 1
table spike
0 1e308
0.5 -1e308
1 0
end
R1 ref one value=1
P1 pot h one k=0.5
F1 fgen f h table=spike
A1 int x f ic=0.5
channel x x
"""

#: An integrator whose two inputs overflow to +inf and -inf: its rate is NaN at IC, every net finite.
SUM_BOARD = """title nan sum
operate 1
table big
0 1e308
1 1e308
end
table small
0 -1e308
1 -1e308
end
R1 ref one value=1
P1 pot h one k=0.5
F1 fgen p h table=big
F2 fgen m h table=small
A1 int x p*10 m*10 ic=0.5
channel x x
"""


@pytest.mark.parametrize("method", sorted(METHODS))
def test_the_nan_derivative_board_ends_at_once_naming_the_integrator(tmp_path, cli, method):
    path = tmp_path / "nan.board"
    path.write_text(SUM_BOARD)
    status, out, err = cli("run", path, "--method", method, "--timeout", "30")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"{path}:15:1: error: A1's input sum (rate nan) at t=0 s of machine time")


@pytest.mark.parametrize("method", sorted(METHODS))
def test_the_table_read_at_its_breakpoint_ends_naming_an_element(tmp_path, cli, method):
    """The scalar table code gave NaN there (the batch code, np.interp, did not): now both give
    -1e308, a rate no solver can follow, and every method stops naming the integrator."""
    path = tmp_path / "spike.board"
    path.write_text(TABLE_BOARD)
    status, out, err = cli("run", path, "--method", method, "--timeout", "30")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "A1" in err and "error:" in err


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("option", ["--rtol", "--atol"])
@pytest.mark.parametrize("value", ["nan", "inf", "-1"])
def test_a_tolerance_that_is_not_a_finite_number_is_refused_for_every_method(cli, method, option, value):
    status, out, err = cli("run", BOARDS / "harmonic_oscillator.board", option, value, "--method", method,
                           "--timeout", "5", "--max-steps", "10")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith(f"error: {option[2:]}=") and f"({option})" in err


def test_a_nan_tolerance_is_refused_by_sweeps_ensembles_and_the_api():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    for call in (lambda: board.run(rtol=float("nan")), lambda: board.sweep("x", [0.1, 0.2], atol=float("nan")),
                 lambda: board.run(atol=[1e-9, float("nan")]), lambda: board.run(first_step=-1.0)):
        with pytest.raises(RunError, match="expected a finite"):
            call()


@np.errstate(all="ignore")
def test_a_sweep_member_with_a_nan_derivative_is_named():
    text = SUM_BOARD.replace("F1 fgen p h", "F1 fgen pp h").replace("F2 fgen m h", "F2 fgen mm h")
    text = "param k = 1\n" + text + "P2 pot p pp k=k\nP3 pot m mm k=k\n"  # member 0 (k = 0) runs, member 1 cannot start
    board = analogsim.loads(text, "m.board")
    with pytest.raises(NonFiniteError, match=r"^m.board:16:1: error: A1's input sum of member 1 \(rate nan\) at t=0 s"):
        board.sweep("k", [0.0, 1.0], until=1.0)


# -- every evaluation is seen -------------------------------------------------------------------------


def _guard(**options) -> RunGuard:
    compiled = analogsim.load(BOARDS / "harmonic_oscillator.board").compile()
    return RunGuard(compiled, **options)


def test_a_solver_time_that_is_not_a_number_stops_the_run():
    guard = _guard()
    rhs = guard.watching(lambda t, x: -x)
    with guard.solving(0.0, 1.0):
        guard.step(0.0, np.array([0.5, 0.0]))
        rhs(0.1, np.array([0.5, 0.0]))
        with pytest.raises(NonFiniteError, match="the solver's step became NaN after t=0 s"):
            rhs(float("nan"), np.array([0.5, 0.0]))


def test_a_solver_that_never_accepts_a_step_is_stopped_by_a_count():
    guard = _guard()
    rhs = guard.watching(lambda t, x: -x)
    x = np.array([0.5, 0.0])
    with guard.solving(0.0, 1.0):
        guard.start(rhs, 0.0, x)
        guard.step(0.0, x)
        with pytest.raises(StepLimitError, match=r"evaluated the board \d+ times without accepting a step"):
            for _ in range(100_000):
                rhs(0.0, x)
    assert guard.evals <= 10_000 + 20 * x.size + 2 * 64


def test_the_deadline_is_looked_at_between_accepted_steps():
    guard = _guard()
    rhs = guard.watching(lambda t, x: -x)
    x = np.array([0.5, 0.0])
    with deadline(1e-9), guard.solving(0.0, 1.0):
        with pytest.raises(WallTimeError, match=r"the command took more than its wall-time limit of 1e-09 s"):
            for _ in range(64):
                rhs(0.0, x)


# -- the wall-clock budget of every command ------------------------------------------------------------


def test_a_run_stops_at_the_commands_deadline():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    with deadline(0.2), pytest.raises(WallTimeError, match=r"wall-time limit of 0.2 s \(--timeout\): the run had reached t="):
        board.run(until=1e9, max_steps=0)
    with deadline(0), deadline(None):  # no limit of their own
        assert board.run(until=1.0).t_end == 1.0


def test_an_inner_deadline_does_not_outlast_the_outer_one():
    with deadline(0.5) as outer, deadline(100.0) as inner:
        assert inner is outer


def test_scale_stops_at_its_deadline(tmp_path, cli):
    """`eq x' = sin(1e308*t)` kept the exact solver busy for minutes."""
    problem = tmp_path / "s.problem"
    problem.write_text("title fast\nindependent t unit=s from=0 to=10\nvar x unit=m\ninit x = 0\neq x' = sin(1e308*t)\n")
    status, out, err = cli("scale", problem, "-o", tmp_path / "s.board", "--timeout", "0.5")
    assert status == 2 and err.count("\n") == 1
    assert "wall-time limit of 0.5 s (--timeout): the exact solver" in err
    assert not (tmp_path / "s.board").exists()


@pytest.mark.parametrize("command", ["run", "scale", "check", "sysfun", "adjoint", "reproduce", "demo"])
def test_every_long_command_takes_a_timeout(cli, command):
    status, out, _ = cli(command, "--help")
    assert status == 0 and "--timeout SECONDS" in out and "default 600 s" in out


def test_a_bad_timeout_is_one_line(cli):
    status, _, err = cli("run", BOARDS / "harmonic_oscillator.board", "--timeout", "-1")
    assert status == 2 and err == "error: --timeout -1.0: expected a finite number of seconds, at least 0 (0: no limit)\n"


# -- the budgets are said ---------------------------------------------------------------------------------


def test_every_profiles_budgets_are_in_the_help(cli):
    status, out, _ = cli("run", "--help")
    assert status == 0
    assert "ideal: 100000 solver steps a run" in out
    assert "reac: 1000000 solver steps a run while its amplifier bandwidth is on" in out


def test_a_raised_step_budget_is_never_silent():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    result = board.run(profile="reac", until=0.5)
    assert any("may take 1000000 solver steps (--max-steps), not 100000" in n for n in result.notes)
    assert not any("solver steps" in n for n in board.run(until=0.5).notes)
    from analogsim.runtime.options import solver_settings

    compiled = board.compile(profile="reac")
    _, guard = solver_settings(compiled, {})
    assert guard.max_steps == 1_000_000 and MAX_STEPS == 100_000
    guard.max_steps = 3  # (the stop says why its budget is what it is)
    with guard.solving(0.0, 1.0), pytest.raises(StepLimitError, match=r"\(--max-steps; the reac profile's amplifier lags"):
        for _ in range(5):
            guard.step(0.0, compiled.initial_state())
    assert solver_settings(compiled, {"max_steps": 500})[1].note is None  # the user's own budget needs no word
