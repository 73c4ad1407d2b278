"""The servo resolver (``res``): sine or cosine of an angle input, one machine
unit of it standing for ``range=`` radians.

Reference values are closed forms: a resolver read by a time base draws
sin and cos of a straight line, and the shipped pendulum released at 150
degrees swings with the period 4 K(m), m = sin^2 75 deg."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ellipk

import analogsim
from analogsim.compile import compile_board
from analogsim.compile.real import RealizeContext
from analogsim.elements import ELEMENTS
from analogsim.errors import DiagnosticsError
from analogsim.machine.effects import NonIdeal
from analogsim.machine.profiles import IDEAL
from analogsim.verify.budget import error_budget
from analogsim.verify.compare import check_board

from tests.support import BOARDS, board_text

PERIOD = 4 * ellipk(math.sin(math.radians(75)) ** 2)  # scipy's K takes the parameter m = k^2


def zero_crossings(t, v):
    """The instants ``v`` falls through zero, interpolated between samples."""
    i = np.nonzero((v[:-1] > 0) & (v[1:] <= 0))[0]
    return t[i] - v[i] * (t[i + 1] - t[i]) / (v[i + 1] - v[i])


def test_the_large_pendulum_swings_with_the_period_of_the_elliptic_integral():
    result = analogsim.load(BOARDS / "pendulum_large.board").run(samples=25001)
    theta = result.problem_traces()["theta"]
    crossings = zero_crossings(result.problem_t, theta)
    assert len(crossings) == 3
    assert PERIOD == pytest.approx(11.0723, abs=1e-4)
    np.testing.assert_allclose(np.diff(crossings), PERIOD, rtol=1e-4)
    assert crossings[0] == pytest.approx(PERIOD / 4, rel=1e-4)  # from rest at the top of the swing
    assert np.max(np.abs(theta)) == pytest.approx(math.radians(150), abs=1e-6)
    assert not result.overloads


def test_the_large_pendulum_passes_its_check():
    report = check_board(analogsim.load(BOARDS / "pendulum_large.board"))
    assert report.passed and report.worst_pct_fs < 1e-4


def swept(extra: str = "", r: str = "") -> str:
    """A time base h = t/10 through resolvers of range pi/2 (h = 1: 90 degrees)."""
    return board_text(
        "operate 10",
        "R1 ref one value=+1",
        "P1 pot k one k=0.1",
        "A1 int -h k ic=0",  # -h = -t/10
        "A2 inv h -h",
        f"S1 res s h{r} range=pi/2",
        f"S2 res c h{r} fn=cos range=pi/2 {extra}".rstrip(),
        "channel s s",
        "channel c c",
        "channel h h",
    )


def test_sine_and_cosine_of_an_angle_in_machine_units():
    result = analogsim.loads(swept(), "swept.board").run(samples=101)
    angle = math.pi / 2 * result.t / 10
    np.testing.assert_allclose(result.traces["s"], np.sin(angle), rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.traces["c"], np.cos(angle), rtol=0, atol=1e-12)


def test_the_rotor_excitation_scales_the_output():
    text = swept(r=" r").replace("P1 pot k one k=0.1", "P1 pot k one k=0.1\nP2 pot r one k=0.5")
    result = analogsim.loads(text, "excited.board").run(samples=101)
    angle = math.pi / 2 * result.t / 10
    np.testing.assert_allclose(result.traces["s"], 0.5 * np.sin(angle), rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.traces["c"], 0.5 * np.cos(angle), rtol=0, atol=1e-12)


@pytest.mark.parametrize("setting, message", [
    ("fn=tan", "resolver S2: fn=tan is not one of sin, cos"),
    ("range=0", "resolver S2: range=0; expected the angle of one machine unit"),
])
def test_bad_settings_are_refused(setting, message):
    text = swept().replace("fn=cos range=pi/2", setting)
    with pytest.raises(DiagnosticsError, match=message):
        compile_board(analogsim.loads(text, "bad.board"))


def test_on_the_real_machine_the_servo_lags_the_angle():
    board = analogsim.loads(swept(), "swept.board")
    ctx = RealizeContext.of(board, IDEAL.with_(nonideal=NonIdeal(servo_lag=2.0, multiplier_error=0.005)))
    el = board.element("S2")
    lag, turned = ELEMENTS[el.kind].realize(el, ctx)
    tau = 1 / (2 * math.pi * 2.0)
    assert ctx.origin[lag.designator] == ("S2", "servo_lag")
    assert [(i.net, i.gain) for i in lag.inputs] == [("h", pytest.approx(-1.005 / tau)), (lag.output, pytest.approx(1 / tau))]
    assert turned.inputs[0].net == lag.output and turned.params == el.params
    # a ramp of slope 1/10 through the lag: the shaft settles 1.005 (t - tau)/10 behind the angle
    result = board.run(profile=IDEAL.with_(nonideal=NonIdeal(servo_lag=2.0, multiplier_error=0.005)), samples=101)
    late = result.t > 2
    shaft = 1.005 * (result.t[late] - tau) / 10
    np.testing.assert_allclose(result.traces["c"][late], np.cos(math.pi / 2 * shaft), rtol=0, atol=1e-6)


def test_the_budget_of_the_real_machine_lists_the_resolvers_servo():
    budget = error_budget(analogsim.load(BOARDS / "pendulum_large.board"), profile="reac", samples=501)
    # the servo's lag feeds energy into the swing: the pendulum goes over the top
    assert budget.breakdown["servo_lag"] > 10
    assert 0 < budget.breakdown["multiplier_error"] < 20
    assert "servo bandwidth (multipliers, resolvers) 2 Hz" in budget.to_text()


def test_its_rule():
    rule = ELEMENTS["res"]
    board = analogsim.loads(swept(r=" h"), "r.board")
    assert rule.ops(board.element("S1")) == 3 and rule.ports == ("angle", "r")
    assert rule.symbol.shape == "resolver"
