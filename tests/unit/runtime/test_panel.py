"""The control panel's model, driven through its API: a knob equals a fresh run with that
setting, an overload lights its own lamp only, HOLD freezes the trace, the board is
compiled once."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import analogsim
from analogsim.compile import pipeline
from analogsim.errors import AnalogsimError, DiagnosticsError
from analogsim.runtime.panel import SCOPE_SOLVER, Panel
from analogsim.runtime.run import run_board
from tests.support import BOARDS

DAMPED = BOARDS / "damped_oscillator.board"


def _with(path, old: str, new: str):
    text = path.read_text()
    assert old in text
    return analogsim.loads(text.replace(old, new), str(path))


def _fresh(board, **kw):
    return run_board(board, samples=401, **SCOPE_SOLVER, **kw)


def _same(panel_result, fresh):
    np.testing.assert_array_equal(panel_result.t, fresh.t)
    for name, trace in fresh.traces.items():
        np.testing.assert_allclose(panel_result.traces[name], trace, rtol=0, atol=1e-12)


@pytest.mark.parametrize("k", [0.05, 0.4, 0.7321])
def test_a_pot_knob_is_a_fresh_run_with_that_setting(k):
    panel = analogsim.panel(DAMPED)
    panel.set("P1", k)
    _same(panel.result, _fresh(_with(DAMPED, "k=0.4              # 0.4 x'", f"k={k!r}")))
    assert panel.value("P1") == k


def test_a_param_knob_moves_an_ic_as_a_run_with_that_param_does():
    board = analogsim.load(BOARDS / "pendulum_large.board")
    panel = analogsim.panel(board)
    panel.set("theta0", 1.0)
    _same(panel.result, _fresh(board, params={"theta0": 1.0}))
    assert panel.result.traces["theta"][0] == pytest.approx(1.0 / np.pi)


def test_turning_a_knob_does_not_compile_the_board_again(monkeypatch):
    panel = analogsim.panel(DAMPED)
    calls = []
    monkeypatch.setattr(pipeline, "set_up", lambda *a, **k: calls.append(a) or pytest.fail("compiled again"))
    for k in (0.1, 0.2, 0.3):
        panel.set("P1", k)
    assert not calls


def _exact_xdot(k2: float):
    """x'' = -0.4 x' - 10 k2 x, x(0) = 0.5, x'(0) = 0 (P2 on a gain-10 input), by scipy."""
    sol = solve_ivp(lambda t, y: [y[1], -0.4 * y[1] - 10 * k2 * y[0]], (0, 20), [0.5, 0.0],
                    rtol=1e-11, atol=1e-13, dense_output=True)
    t = np.linspace(0, 20, 200001)
    return sol.sol(t)[1]


def test_an_overloading_setting_lights_that_amplifiers_lamp_only():
    panel = analogsim.panel(DAMPED)
    assert not any(panel.lamps.values())
    assert sorted(panel.lamps) == ["A1", "A2", "A3"]
    panel.set("P2", 1.0)  # x'' = -0.4 x' - 10 x: x' swings to 1.44, x stays within 0.5
    assert panel.lamps == {"A1": True, "A2": False, "A3": False}
    xdot = _exact_xdot(1.0)
    assert panel.peaks["A1"] == pytest.approx(xdot[np.argmax(np.abs(xdot))], abs=1e-5)
    assert "OVERLOAD A1" in panel.status()
    panel.set("P2", 0.4)
    assert not any(panel.lamps.values())


def test_hold_freezes_the_trace_until_the_mode_changes():
    panel = analogsim.panel(DAMPED)
    before = panel.result
    panel.press("HOLD")
    panel.set("P1", 0.1)
    assert panel.result is before and panel.value("P1") == 0.1
    panel.press("REP")
    _same(panel.result, _fresh(_with(DAMPED, "k=0.4              # 0.4 x'", "k=0.1")))


def test_ic_shows_the_initial_conditions_and_op_runs_one_cycle():
    panel = analogsim.panel(DAMPED)
    panel.press("IC")
    assert panel.result.t.tolist() == [0.0]
    assert panel.result.traces["x"][0] == 0.5
    panel.press("OP")
    assert panel.result.t[-1] == 20.0
    panel.set("P1", 0.2)  # OP: one shot, the next waits for the switch
    assert panel.result.t[-1] == 20.0 and panel.result is not None
    panel.press("OP")
    _same(panel.result, _fresh(_with(DAMPED, "k=0.4              # 0.4 x'", "k=0.2")))


def test_the_real_machine_profile_is_its_fresh_run():
    panel = analogsim.panel(DAMPED)
    panel.set_profile("reac")
    panel.set("P1", 0.2)
    assert panel.profile.name == "reac" and any("compiles the board anew" in n for n in panel.notes)
    _same(panel.result, _fresh(_with(DAMPED, "k=0.4              # 0.4 x'", "k=0.2"), profile="reac"))


def test_the_repetitive_period_sets_the_cycle():
    panel = Panel(analogsim.load(DAMPED), period=6.0, reset=1.0)
    assert panel.result.t[-1] == pytest.approx(5.0)
    _same(panel.result, run_board(analogsim.load(DAMPED), until=5.0, samples=401, **SCOPE_SOLVER))


def test_a_knob_is_labelled_with_its_comment_and_the_dials_resolution():
    panel = analogsim.panel(DAMPED)
    p1 = panel.knob("P1")
    assert (p1.dial, p1.comment, p1.low, p1.high, p1.step, p1.format) == (True, "0.4 x'", 0.0, 1.0, 1e-4, "%.4f")


def test_refused_settings_are_said_and_change_nothing():
    panel = analogsim.panel(DAMPED)
    before = panel.result
    with pytest.raises(DiagnosticsError, match="above 1"):
        panel.set("P1", 1.5)
    with pytest.raises(AnalogsimError, match="no knob 'P7'"):
        panel.set("P7", 0.5)
    with pytest.raises(AnalogsimError, match="finite"):
        panel.set("P1", float("nan"))
    with pytest.raises(AnalogsimError, match="mode 'RUN'"):
        panel.press("run")
    with pytest.raises(AnalogsimError, match="no channel 'q'"):
        analogsim.panel(DAMPED, xy=("x", "q"))
    assert panel.result is before and panel.value("P1") == 0.4


def test_a_setting_whose_run_fails_leaves_the_knob_where_it_was(monkeypatch):
    from analogsim.errors import RunError
    from analogsim.runtime import panel as panel_module

    panel = analogsim.panel(DAMPED)
    before = panel.result

    def failing(*args, **kwargs):
        raise RunError("the solver gave up")

    monkeypatch.setattr(panel_module, "Machine", failing)
    with pytest.raises(RunError):
        panel.set("P1", 0.2)
    assert panel.value("P1") == 0.4 and panel.result is before
    monkeypatch.undo()
    panel.set("P1", 0.4)  # the dials set from the knobs again: the trace of the start
    _same(panel.result, _fresh(analogsim.load(DAMPED)))


def test_a_bad_period_is_said():
    with pytest.raises(AnalogsimError, match="repetitive period"):
        Panel(analogsim.load(DAMPED), period=2.0, reset=2.0)
