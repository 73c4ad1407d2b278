"""The transport delay (``delay``): its input ``tau`` seconds ago, exact on the
ideal machine, the period's Padé network on the real one.

Reference values are closed forms: x'(t) = -x(t - 1) with x = 1 for t <= 0 is
a polynomial on each second, by the method of steps, and a delayed time base
is the time base shifted."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

import analogsim
from analogsim.compile import compile_board
from analogsim.compile.real import RealizeContext
from analogsim.elements import ELEMENTS
from analogsim.elements.delay import pade_coefficients
from analogsim.errors import AnalogsimError, DiagnosticsError
from analogsim.machine.effects import NonIdeal
from analogsim.machine.profiles import IDEAL
from analogsim.runtime.run import Machine
from analogsim.verify.budget import error_budget

from tests.support import BOARDS, board_text

PADE = IDEAL.with_(nonideal=NonIdeal(transport_pade=True))


def method_of_steps(t, until: int = 6):
    """x'(t) = -x(t - 1), x = 1 for t <= 0: on [k, k + 1], x(t) = x(k) - ∫_k^t x(s - 1) ds."""
    before, x0, pieces = Polynomial([1.0]), 1.0, []
    for k in range(until):
        ramp = before(Polynomial([-1.0, 1.0])).integ()
        piece = x0 - (ramp - ramp(k))
        pieces.append(piece)
        before, x0 = piece, piece(k + 1)
    k = np.clip(np.ceil(t) - 1, 0, until - 1).astype(int)
    return np.array([pieces[i](ti) for i, ti in zip(k, t)])


def test_the_delay_board_agrees_with_the_method_of_steps():
    result = analogsim.load(BOARDS / "delay_demo.board").run(samples=1001)
    t = result.t
    assert t[-1] == 5.0
    assert np.max(np.abs(result.traces["x"] - method_of_steps(t))) < 1e-6
    np.testing.assert_allclose(result.traces["xd"], np.where(t < 1, 1.0, method_of_steps(t - 1)), rtol=0, atol=1e-6)


def test_the_solver_stops_at_every_multiple_of_the_delay():
    compiled = compile_board(analogsim.load(BOARDS / "delay_demo.board"))
    machine = Machine(compiled, samples=8)
    assert compiled.segment_times(0.0, machine.x, 5.0) == [1.0, 2.0, 3.0, 4.0]
    machine.op(5.0)
    assert {1.0, 2.0, 3.0, 4.0} <= set(machine.result().t)  # (the corners join the record)


def ramp_board(tau: str = "0.25", extra: str = "") -> str:
    return board_text(
        "operate 2",
        "R1 ref one value=+1",
        "P1 pot k one k=0.5",
        "A1 int -h k ic=0.2",  # -h = 0.2 - t/2: h = t/2 - 0.2
        "A2 inv h -h",
        f"D1 delay d h tau={tau} {extra}".rstrip(),
        "channel h h",
        "channel d d",
    )


def test_a_delayed_time_base_is_the_time_base_shifted_with_its_history_before():
    result = analogsim.loads(ramp_board(), "ramp.board").run(samples=201)
    t = result.t
    np.testing.assert_allclose(result.traces["h"], t / 2 - 0.2, rtol=0, atol=1e-13)
    # the history: h at the end of IC, -0.2, until a quarter second has passed
    np.testing.assert_allclose(result.traces["d"], np.where(t < 0.25, -0.2, (t - 0.25) / 2 - 0.2), rtol=0, atol=1e-13)


def test_a_delay_in_ic_mode_gives_its_input():
    compiled = compile_board(analogsim.loads(ramp_board(), "ramp.board"))
    values = compiled.net_values(0.0, compiled.initial_state())
    assert values[compiled.net_index("d")] == pytest.approx(-0.2)


@pytest.mark.parametrize("setting, message", [
    ("tau=0", r"delay D1: tau=0; expected a positive number of machine seconds"),
    ("tau=1 pade=3", r"delay D1: pade=3; expected one of 2, 4"),
])
def test_bad_settings_are_refused(setting, message):
    text = ramp_board().replace("tau=0.25", setting)
    with pytest.raises(DiagnosticsError, match=message):
        compile_board(analogsim.loads(text, "bad.board"))


def test_a_sweep_or_an_ensemble_of_a_delay_is_refused():
    board = analogsim.loads("param a = 1\n" + ramp_board().replace("ic=0.2", "ic=a"), "sweep.board")
    with pytest.raises(AnalogsimError, match="a transport delay reads the past of one run"):
        board.sweep("a", [0.1, 0.2])
    with pytest.raises(AnalogsimError, match="a transport delay reads the past of one run"):
        board.ensemble(2)


@pytest.mark.parametrize("order", [2, 4])
def test_the_pade_network_is_the_pade_all_pass(order):
    c = pade_coefficients(order)
    assert c[:3] == pytest.approx([1.0, 0.5, 1 / 12 if order == 2 else 3 / 28])
    board = analogsim.loads(ramp_board("0.5", f"pade={order}"), "pade.board")
    ctx = RealizeContext.of(board, PADE)
    el = board.element("D1")
    network = ELEMENTS[el.kind].realize(el, ctx)
    assert len(network) == order + 1 and network[-1].designator == "D1" and network[-1].output == "d"
    assert all(ctx.origin[e.designator] == ("D1", "transport_pade") for e in network[:-1])
    # its frequency response: |H| = 1, and the phase of e^(-i w tau) at low frequency
    tau, w = 0.5, 0.4
    n = np.polynomial.Polynomial(c)
    h = n(-1j * w * tau) / n(1j * w * tau)
    assert abs(h) == pytest.approx(1.0) and np.angle(h) == pytest.approx(-w * tau, abs=1e-3 if order == 2 else 1e-6)


@pytest.mark.parametrize("order, bound", [(2, 2e-2), (4, 5e-3)])
def test_on_the_real_machine_the_pade_network_follows_the_delay(order, bound):
    text = (BOARDS / "delay_demo.board").read_text().replace("tau=1", f"tau=1 pade={order}")
    result = analogsim.loads(text, "pade.board").run(profile=PADE, samples=501)
    error = np.max(np.abs(result.traces["x"] - method_of_steps(result.t)))
    assert 1e-4 < error < bound  # the fourth order is the closer
    assert result.traces["xd"][0] == pytest.approx(1.0, abs=1e-12)  # at rest on its input at the end of IC


def test_the_budget_lists_the_pade_network():
    budget = error_budget(analogsim.load(BOARDS / "delay_demo.board"), profile="reac", samples=501)
    assert 0.1 < budget.breakdown["transport_pade"] < 10
    assert "transport delays as their Padé networks" in budget.to_text()


def test_its_rule_and_symbol():
    rule = ELEMENTS["delay"]
    assert rule.symbol.shape == "delay-line" and rule.prefix == "D" and not rule.integrates
    assert math.isclose(sum(pade_coefficients(4)), 1 + 1 / 2 + 3 / 28 + 1 / 84 + 1 / 1680)
