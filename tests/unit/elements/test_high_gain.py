"""The high-gain amplifier (``hg``): implicit function generation.

Its output takes the value that makes the weighted sum of its inputs zero,
the algebraic loop through its feedback solved at every evaluation.
Reference values are closed forms: the shipped division board computes
0.4 cos t / (0.6 + 0.3 sin t), the square-root board sqrt(0.25 + 0.2 sin t)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.compile.real import RealizeContext
from analogsim.diagram import draw_board
from analogsim.elements import ELEMENTS
from analogsim.elements.highgain import RAIL, settle, settle_one
from analogsim.errors import DiagnosticsError
from analogsim.machine.effects import NonIdeal
from analogsim.machine.profiles import IDEAL
from analogsim.verify.budget import error_budget
from analogsim.verify.compare import check_board

from tests.support import BOARDS, board_text


def quotient(t, y0: float = 0.6, a: float = 0.4):
    return a * np.cos(t) / (y0 + 0.3 * np.sin(t))


def test_the_division_board_divides_to_1e_6():
    result = analogsim.load(BOARDS / "division.board").run(samples=4001)
    assert np.max(np.abs(result.traces["z"] - quotient(result.t))) < 1e-6
    assert result.t[-1] == pytest.approx(6 * math.pi) and not result.overloads


def test_the_square_root_board_takes_roots_to_1e_6():
    result = analogsim.load(BOARDS / "square_root.board").run(samples=4001)
    assert np.max(np.abs(result.traces["z"] - np.sqrt(0.25 + 0.2 * np.sin(result.t)))) < 1e-6
    assert not result.overloads


@pytest.mark.parametrize("name", ["division", "square_root"])
def test_the_boards_pass_their_checks(name):
    assert check_board(analogsim.load(BOARDS / f"{name}.board")).passed


def test_the_loop_is_one_generated_function_the_amplifiers_code_solves():
    compiled = compile_board(analogsim.load(BOARDS / "division.board"))
    source = compiled.source
    assert source.startswith("def _loop0(")  # the multiplier's code, then the sum of the amplifier's inputs
    z = compiled.net_names.index("z")
    assert f"    n{z} = _hg" in source and "(_loop0, (" in source


RAMP = board_text(
    "operate 3",
    "R1 ref one value=+1",
    "P1 pot x one k=0.1",
    "P2 pot r one k=0.25",
    "A1 int y r ic=0.5",  # y = 0.5 - t/4: through zero at t = 2
    "A2 inv -x x",
    "M1 mul p y z",
    "A3 hg z -x p",  # z = x/y = 0.1/(0.5 - t/4)
    "channel z z",
    "channel y y",
)


def test_a_divisor_through_zero_overloads_where_the_quotient_leaves_full_scale():
    result = analogsim.loads(RAMP, "ramp.board").run(samples=3001)
    t = result.t
    before = t < 1.6 - 1e-9
    np.testing.assert_allclose(result.traces["z"][before], 0.1 / (0.5 - t[before] / 4), rtol=1e-12)
    # |z| = 1 where y = 0.1, at t = 1.6: the lamp lights there, before the divisor reaches zero
    (lamp,) = [o for o in result.overloads if o.element == "A3"]
    assert lamp.time == pytest.approx(1.6, abs=1e-9)
    # z = 0.1/y reaches the rail where y = 0.01, at t = 1.96; beyond, and once the divisor is negative
    # (the feedback positive: no solution), the output stays on the rail
    railed = t > 1.96 + 1e-9
    assert np.all(result.traces["z"][railed] == RAIL) and lamp.peak == RAIL
    assert np.all(result.traces["z"][t < 1.96 - 1e-9] < RAIL)


def test_a_sweep_solves_every_members_loop():
    divisors = np.array([0.6, 0.7, 0.9])
    swept = analogsim.load(BOARDS / "division.board").sweep("y0", divisors, samples=1001)
    for j, y0 in enumerate(divisors):
        assert np.max(np.abs(swept.traces["z"][j] - quotient(swept.t, y0))) < 1e-6


def loop_board(*lines: str) -> str:
    return board_text("operate 1", "R1 ref x value=+1", *lines, "channel z z")


@pytest.mark.parametrize("lines, message", [
    (("A1 hg z x nz", "A2 inv nz z"), r"A1: positive feedback: its input sum falls as its output rises \(dΣ/dz = -1\)"),
    (("A1 hg z x",), r"A1 \(hg\) closes no loop"),
    (("A1 hg z x w", "A2 hg w z"), r"A1 and A2 close one algebraic loop together"),
    (("A1 hg z x s", "A2 sum s z s"), r"algebraic loop \(a closed path through no integrator\): A2.in2 <- 's'"),
])
def test_the_checker_refuses_what_no_high_gain_amplifier_solves(lines, message):
    with pytest.raises(DiagnosticsError, match=message):
        compile_board(analogsim.loads(loop_board(*lines), "loop.board"))


def test_a_loop_without_a_high_gain_amplifier_is_still_an_error():
    with pytest.raises(DiagnosticsError, match=r"algebraic loop"):
        compile_board(analogsim.loads(loop_board("A1 sum z x w", "A2 inv w z"), "loop.board"))


def test_a_linear_loop_with_negative_feedback_is_a_sign_changer():
    result = analogsim.loads(loop_board("P1 pot h x k=0.5", "A1 hg z x h*2 z"), "linear.board").run(samples=3)
    np.testing.assert_allclose(result.traces["z"], -2.0, rtol=0, atol=1e-15)  # x + 2 h + z = 0, h = x/2


def test_the_square_root_of_a_negative_number_is_an_overload_on_the_rail():
    result = analogsim.loads(loop_board("M1 mul q z z", "A1 hg z x q"), "negative.board").run(samples=3)
    assert np.all(result.traces["z"] == -RAIL)
    assert [o.element for o in result.overloads][:1] == ["A1"] and result.overloads[0].time == 0


def test_the_root_finder_for_one_state_and_for_arrays():
    def division(z, x, y):
        return -x + z * y

    assert settle_one(division, (0.4, 0.5)) == pytest.approx(0.8, abs=1e-15)
    x, y = np.array([0.4, -0.3, 0.2, 0.0]), np.array([0.5, 0.6, -0.5, 0.7])
    z = settle(division, (x, y))
    assert z[:2] == pytest.approx([0.8, -0.5], abs=1e-15) and z[3] == 0.0
    assert z[2] == RAIL  # y < 0: positive feedback, the rail in the way -Σ(0) points
    for xi, yi, zi in zip(x, y, z):
        assert settle_one(division, (float(xi), float(yi))) == pytest.approx(zi, abs=1e-15)
    # the root it reaches from zero: +sqrt(x) when the feedback is z·z
    assert settle_one(lambda z, x: z * z - x, (0.3,)) == pytest.approx(math.sqrt(0.3), abs=1e-15)
    assert settle(lambda z, x: z * z - x, (np.array([0.3, 0.01]),)) == pytest.approx(np.sqrt([0.3, 0.01]), abs=1e-15)


def test_on_the_real_machine_finite_gain_and_bandwidth():
    board = analogsim.load(BOARDS / "division.board")
    el = board.element("A5")
    rule = ELEMENTS[el.kind]
    ctx = RealizeContext.of(board, IDEAL.with_(nonideal=NonIdeal(finite_gain=2e4)))
    (gained,) = rule.realize(el, ctx)
    assert gained.kind == "hg" and [(i.net, i.gain) for i in gained.inputs][-1] == ("z", pytest.approx(5e-5))
    ctx = RealizeContext.of(board, IDEAL.with_(nonideal=NonIdeal(finite_gain=2e4, bandwidth=1e4)))
    (state,) = rule.realize(el, ctx)
    rate = 2 * math.pi * 1e4
    assert ELEMENTS[state.kind].integrates and ctx.origin["A5"] == ("A5", "bandwidth")
    assert [i.gain for i in state.inputs] == pytest.approx([rate, rate, rate * 5e-5])
    # the amplifier settles in IC: the real run starts on the quotient and stays near it
    result = board.run(profile=IDEAL.with_(nonideal=NonIdeal(finite_gain=2e4, bandwidth=1e4)), samples=401)
    assert result.traces["z"][0] == pytest.approx(0.4 / 0.6, abs=1e-4)
    # (the oscillator's own integrators and summers have the same gain and bandwidth: 2e-3 over three periods)
    assert np.max(np.abs(result.traces["z"] - quotient(result.t))) < 5e-3


def test_the_budget_lists_the_amplifiers_gain_and_bandwidth():
    budget = error_budget(analogsim.load(BOARDS / "square_root.board"), profile="reac", samples=501)
    assert {"finite_gain", "bandwidth", "servo_lag"} <= set(budget.breakdown)
    assert 0 < budget.breakdown["finite_gain"] < 1 and 0 < budget.breakdown["bandwidth"] < 1


def test_the_diagram_marks_it_with_infinity(tmp_path):
    out = tmp_path / "division.svg"
    draw_board(analogsim.load(BOARDS / "division.board"), out)
    tree = ET.parse(out)
    texts = ["".join(t.itertext()).strip() for t in tree.iter("{http://www.w3.org/2000/svg}text")]
    assert "∞" in texts and "A5" in texts
