"""The switching elements (limiter, relay comparator) and the solver restarts
at their switching instants, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from analogsim import loads
from analogsim.errors import ParseError, RunError
from analogsim.netlist import load_board

from tests.support import BOARDS, board_text


def test_a_limiter_inverts_and_holds_its_output_between_lo_and_hi():
    # A1 ramps from -0.8 at 0.1 per second; A2 = clip(-2 * ramp, -0.5, 0.75)
    board = loads(board_text(
        "title limiter on a ramp", "operate 16",
        "R1 ref m value=-1",
        "P1 pot r m k=0.1",
        "A1 int ramp r ic=-0.8",
        "A2 lim out ramp*2 lo=-0.5 hi=0.75",
        "channel out out",
        "channel ramp ramp",
    ))
    result = board.run(samples=1601)
    ramp = -0.8 + 0.1 * result.t
    np.testing.assert_allclose(result.traces["ramp"], ramp, atol=1e-12)
    np.testing.assert_allclose(result.traces["out"], np.clip(-2 * ramp, -0.5, 0.75), atol=1e-12)
    assert not result.overloads


def test_a_relay_oscillator_is_exact_between_its_switchings():
    # x'' = -sign(x) from x = A at rest: parabolic arcs, period 4 sqrt(2 A).  Without the
    # restarts at the switchings an adaptive solver drifts here by 1e-4 at rtol 1e-6.
    board = loads(board_text(
        "title relay oscillator", "operate 40",
        "R1 ref pos value=1",
        "R2 ref neg value=-1",
        "C1 cmp u x neg pos",
        "A1 int -v u ic=0",
        "A2 int x -v ic=0.5",
        "channel x x",
    ))
    amplitude, q = 0.5, 1.0  # q = sqrt(2 A): the time from the top to zero
    period = 4 * q

    def exact(t):
        s = np.mod(t, period)
        return np.where(s < q, amplitude - s**2 / 2, np.where(s < 3 * q, (s - 2 * q) ** 2 / 2 - amplitude, amplitude - (s - 4 * q) ** 2 / 2))

    for rtol in (1e-10, 1e-6):
        result = board.run(samples=4001, rtol=rtol, atol=rtol * 1e-2)
        assert np.max(np.abs(result.traces["x"] - exact(result.t))) < 1e-9


def test_the_comparator_connects_b_or_ground_and_the_batch_code_agrees():
    board = loads(board_text(
        "title switches", "operate 1",
        "R1 ref p value=1",
        "P1 pot h p k=0.5",
        "A1 int x p ic=0.2",
        "C1 cmp s1 x h",  # h while x > 0, else ground
        "C2 cmp s2 x h p",  # h while x > 0, else p
        "A2 lim l x*10 s1 lo=-0.3 hi=0.4",
        "channel s1 s1", "channel s2 s2", "channel l l",
    ))
    compiled = board.compile()
    names = compiled.net_names
    xs = np.array([-0.7, -0.01, 0.0, 0.01, 0.05, 0.9])
    batch = compiled.net_values(0.0, xs[None, :])
    for j, x in enumerate(xs):
        point = dict(zip(names, compiled.net_values(0.0, np.array([x]))))
        assert point["s1"] == (0.5 if x > 0 else 0.0)
        assert point["s2"] == (0.5 if x > 0 else 1.0)
        assert point["l"] == pytest.approx(min(max(-(10 * x + point["s1"]), -0.3), 0.4))
        for k, name in enumerate(names):
            assert batch[k, j] == pytest.approx(point[name], abs=1e-15)


def test_the_bouncing_ball_against_its_closed_form():
    # flight: free fall; contact (y < 0): y'' + c y' + k y = -g, a damped oscillation about -g/k;
    # the ball leaves the floor where y comes back up through 0
    g, k, c, h0 = 9.81, 1e4, 14.2, 0.8
    w0 = math.sqrt(k)
    a = c / 2
    wd = math.sqrt(k - a * a)

    def exact(t):
        out = np.empty_like(t)
        t0, y0, v0 = 0.0, h0, 0.0
        while t0 <= t[-1]:
            land = (v0 + math.sqrt(v0 * v0 + 2 * g * y0)) / g
            m = (t >= t0) & (t <= t0 + land)
            s = t[m] - t0
            out[m] = y0 + v0 * s - g * s * s / 2
            t1, v1 = t0 + land, v0 - g * land
            A, B = g / k, (v1 + a * g / k) / wd

            def y(s):
                return -g / k + math.exp(-a * s) * (A * math.cos(wd * s) + B * math.sin(wd * s))

            leave = brentq(y, math.pi / (2 * wd), 1.5 * math.pi / wd, xtol=1e-15)
            m = (t > t1) & (t <= t1 + leave)
            s = t[m] - t1
            out[m] = -g / k + np.exp(-a * s) * (A * np.cos(wd * s) + B * np.sin(wd * s))
            dy = math.exp(-a * leave) * ((wd * B - a * A) * math.cos(wd * leave) - (a * B + wd * A) * math.sin(wd * leave))
            t0, y0, v0 = t1 + leave, 0.0, dy
        return out

    board = load_board(BOARDS / "bouncing_ball.board")
    result = board.run(samples=3001)
    y = result.problem_traces()["y"]
    assert np.max(np.abs(y - exact(result.problem_t))) < 1e-8  # metres
    assert not result.overloads  # (what the solver saw beyond a switching instant is not the run's)
    # the apexes fall by about e^2 a bounce, e = exp(-zeta pi / sqrt(1 - zeta^2)) = 0.80, a little
    # more for the slower impacts (gravity acts through the contact): 0.63 at the first, 0.60 at the sixth
    apex = [y[i] for i in range(1, len(y) - 1) if y[i - 1] < y[i] >= y[i + 1] and y[i] > 0.01]
    zeta = c / (2 * w0)
    e = math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))
    assert len(apex) == 6
    assert apex[0] / h0 == pytest.approx(e * e, rel=0.03)
    assert result.problem_t[-1] == pytest.approx(3.0)


def test_a_relay_held_at_its_switching_point_by_its_own_loop_stops_the_run():
    board = loads(board_text(
        "title chatter", "operate 3",
        "R1 ref pos value=1",
        "R2 ref neg value=-1",
        "C1 cmp u x pos neg",
        "P1 pot pu u k=0.5",
        "A1 int x pu ic=0.5",
    ), "chatter.board")
    with pytest.raises(RunError, match=r"^chatter.board:5:1: error: C1 chatters at t=1 s of machine time: it switched 200 times"):
        board.run()


@pytest.mark.parametrize(
    "line, message",
    [
        ("C1 cmp out x", r"element C1 \(cmp\) has 1 input, expected 2 to 3"),
        ("C1 cmp out x x x x", r"element C1 \(cmp\) has 4 inputs, expected 2 to 3"),
        ("C1 cmp out x*10 x", r"element C1 \(cmp\) inputs take no gain"),
        ("A2 lim out x lo=0 top=1", r"element A2 \(lim\): unknown setting 'top', expected lo=, hi="),
    ],
)
def test_switching_elements_parse_errors(line, message):
    with pytest.raises(ParseError, match=message):
        loads(board_text("operate 1", "A1 int x ic=0.5", line), "s.board")


@pytest.mark.parametrize(
    "settings, message",
    [
        ("lo=0.5 hi=0.2", "s.board:3:1: error: limiter A2: lo=0.5 is not below hi=0.2; expected lo < hi"),
        ("lo=-2", "s.board:3:1: error: limiter A2: lo=-2 lies beyond one machine unit; the diode bias comes from the reference through a pot, so expected -1 ≤ lo < hi ≤ 1"),
        ("hi=1.5", "limiter A2: hi=1.5 lies beyond one machine unit"),
    ],
)
def test_limiter_settings_are_checked(settings, message):
    board = loads(board_text("operate 1", "A1 int x ic=0.5", f"A2 lim out x {settings}", "channel o out"), "s.board")
    found = [str(d) for d in board.lint() if d.severity == "error"]
    assert any(message in f for f in found), found


def test_limits_may_be_formulas_of_params():
    board = loads(board_text("operate 1", "param top = 0.25", "A1 int x ic=0.5", "A2 lim out x lo=-top hi=top", "channel o out"))
    assert board.run(samples=3).final["o"] == pytest.approx(-0.25)
