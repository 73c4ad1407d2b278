"""Each kind's model of the real machine (its rule's ``realize`` hook), alone:
the elements it stands for and the bookkeeping it leaves, against the
equations of docs/machine-profiles.md worked out by hand."""

from __future__ import annotations

import math

import pytest

import analogsim
from analogsim.compile.real import RealizeContext, realize
from analogsim.elements import ELEMENTS
from analogsim.machine.effects import NonIdeal
from analogsim.machine.profiles import IDEAL, REAC

from tests.support import board_text

#: a ramp x, a summer and an inverter on it, a pot on the reference, a multiplier
BOARD = board_text(
    "R1 ref one value=+1",
    "A1 int x one ic=0",
    "A2 sum s x*10 x",
    "A3 inv m x",
    "A4 sum c one",
    "P1 pot p one k=0.3",
    "A5 sum u p*10",
    "A6 inv w p",
    "M1 mul q x x",
    "M2 mul r one x",
    "channel s s",
    "channel m m",
    "channel c c",
    "channel u u",
    "channel w w",
    "channel q q",
    "channel r r",
)


def context(mode="op", **effects):
    board = analogsim.loads(BOARD)
    return board, RealizeContext.of(board, IDEAL.with_(nonideal=NonIdeal(**effects)), mode=mode)


def realized(designator, mode="op", **effects):
    board, ctx = context(mode, **effects)
    el = board.element(designator)
    return el, ELEMENTS[el.kind].realize(el, ctx), ctx


def gains(el):
    return [(i.net, i.gain) for i in el.inputs]


# -- summers and inverters --------------------------------------------------------------------


def test_a_summers_bandwidth_lag_follows_it_with_the_profiles_time_constant():
    el, [raw, lag], ctx = realized("A2", bandwidth=1e4)
    tau = (1 + 11) / (2 * math.pi * 1e4)  # noise gain 1 + Σg over the unity-gain bandwidth
    assert (raw.kind, raw.output, gains(raw)) == ("sum", "A2.raw", gains(el))
    assert (lag.designator, lag.kind, lag.output) == ("A2L", "int", "s")
    assert gains(lag) == [("A2.raw", pytest.approx(-1 / tau)), ("s", pytest.approx(1 / tau))]
    assert lag.param("ic") == "0"
    assert ctx.origin == {"A2L": ("A2", "bandwidth")}
    assert ctx.settle == [("A2L", pytest.approx(tau))] and ctx.lags == [pytest.approx(tau)]


def test_a_summer_on_constants_gets_no_lag():
    el, out, ctx = realized("A4", bandwidth=1e4)
    assert out == [el] and not ctx.origin and not ctx.lags


def test_finite_gain_divides_a_summers_gains_and_makes_an_inverter_a_summer():
    A = 1000.0
    _, [s], _ = realized("A2", finite_gain=A)
    assert gains(s) == [("x", pytest.approx(10 / (1 + 12 / A))), ("x", pytest.approx(1 / (1 + 12 / A)))]
    _, [m], _ = realized("A3", finite_gain=A)
    assert m.kind == "sum" and gains(m) == [("x", pytest.approx(1 / (1 + 2 / A)))]


# -- integrators ------------------------------------------------------------------------------


def test_an_integrator_with_finite_gain_leakage_and_drift_in_op():
    board, ctx = context(finite_gain=100.0, leakage=50.0, drift=1e-3)
    ctx.drift_net = "drift.ref"
    el = board.element("A1")
    [a1] = ELEMENTS["int"].realize(el, ctx)
    # v' = -(u/(1 + 1/A) + v·Σg/(A + 1) + v/τ_leak + d·(-1))
    assert gains(a1) == [
        ("one", pytest.approx(1 / (1 + 1 / 100.0))),
        ("x", pytest.approx(1 / 101.0)),
        ("x", pytest.approx(1 / 50.0)),
        ("drift.ref", pytest.approx(1e-3)),
    ]


@pytest.mark.parametrize("mode, expected", [
    ("hold", [("x", 1 / 50.0), ("drift.ref", 1e-3)]),  # inputs disconnected: it still leaks and drifts
    ("ic", []),  # held at its IC
])
def test_an_integrator_in_hold_and_in_ic(mode, expected):
    board, ctx = context(mode, finite_gain=100.0, leakage=50.0, drift=1e-3)
    ctx.drift_net = "drift.ref"
    [a1] = ELEMENTS["int"].realize(board.element("A1"), ctx)
    assert gains(a1) == [(n, pytest.approx(g)) for n, g in expected]


def test_dielectric_absorption_adds_its_branch_as_a_state():
    el, [a1, branch], ctx = realized("A1", absorption=5e-4, absorption_tau=10.0)
    alpha, tau = 5e-4, 10.0
    # v' = -u - (α/τ)(v - w),  w' = (v - w)/τ
    assert gains(a1) == [("one", 1.0), ("x", pytest.approx(alpha / tau)), ("A1.da", pytest.approx(-alpha / tau))]
    assert (branch.designator, branch.kind, branch.output, branch.param("ic")) == ("A1D", "int", "A1.da", "0")
    assert gains(branch) == [("x", pytest.approx(-1 / tau)), ("A1.da", pytest.approx(1 / tau))]
    assert ctx.origin == {"A1D": ("A1", "absorption")} and ctx.settle == [("A1D", tau)]
    assert not ctx.lags  # the branch is slow: it never makes the set-up stiff


# -- pots --------------------------------------------------------------------------------------


def test_a_loaded_pot_delivers_the_closed_form():
    el, [p1], ctx = realized("P1", pot_loading=0.03)
    k, ratio = 0.3, 0.03 * (10 + 1)  # it feeds a gain-10 and a gain-1 input
    delivers = k / (1 + k * (1 - k) * ratio)
    assert ctx.load(el) == pytest.approx(ratio)
    assert float(p1.param("k")) == pytest.approx(delivers, abs=1e-15)
    [setting] = ctx.pots
    assert (setting.designator, setting.k, setting.dial) == ("P1", 0.3, 0.3)
    assert setting.delivers == pytest.approx(delivers, abs=1e-15)


def test_a_pot_set_under_load_delivers_k_from_the_root_of_its_quadratic():
    _, [p1], ctx = realized("P1", pot_loading=0.03, set_under_load=True)
    k, r = 0.3, 0.33
    d = ctx.pots[0].dial
    assert k * r * d * d + (1 - k * r) * d - k == pytest.approx(0.0, abs=1e-15)
    assert float(p1.param("k")) == pytest.approx(k, abs=1e-15)


def test_an_unloaded_pot_keeps_its_setting_and_reports_its_rounded_dial():
    board = analogsim.loads(board_text("R1 ref one", "P1 pot p one k=0.12345", "A1 inv s p", "channel s s"))
    ctx = RealizeContext.of(board, REAC.with_(nonideal=NonIdeal(dial=True)))
    el = board.element("P1")
    assert ELEMENTS["pot"].realize(el, ctx) == [el]  # the compiler rounds the dial
    assert ctx.pots[0].dial == pytest.approx(0.1234, abs=1e-15) and ctx.pots[0].load_ratio == 0.0


def test_a_pot_read_by_a_pot_or_an_ic_counts_as_a_full_and_a_gain_1_load():
    board = analogsim.loads(board_text(
        "R1 ref one", "P1 pot p one k=0.5", "P2 pot q p k=0.5", "A1 int v q*10 ic=p", "channel v v",
    ))
    ctx = RealizeContext.of(board, IDEAL.with_(nonideal=NonIdeal(pot_loading=0.03)))
    assert ctx.load(board.element("P1")) == pytest.approx(1.0 + 0.03)
    assert ctx.load(board.element("P2")) == pytest.approx(0.3)


# -- multipliers -------------------------------------------------------------------------------


def test_a_servo_multiplier_lags_on_x_with_the_gain_error_inside():
    el, [lag, m1], ctx = realized("M1", servo_lag=2.0, multiplier_error=0.005)
    tau = 1 / (2 * math.pi * 2.0)
    assert (lag.designator, lag.kind, lag.output) == ("M1S", "int", "M1.x")
    assert gains(lag) == [("x", pytest.approx(-1.005 / tau)), ("M1.x", pytest.approx(1 / tau))]
    assert gains(m1) == [("M1.x", 1.0), ("x", 1.0)]
    assert ctx.origin == {"M1S": ("M1", "servo_lag")} and ctx.lags == [pytest.approx(tau)]


def test_a_multiplier_of_a_constant_x_keeps_only_its_gain_error():
    _, [stage, m2], ctx = realized("M2", servo_lag=2.0, multiplier_error=0.005)
    # no lag on a constant x: a summer of gain -(1 + ε) makes (1 + ε)·x
    assert (stage.designator, stage.kind, gains(stage)) == ("M2G", "sum", [("one", pytest.approx(-1.005))])
    assert gains(m2) == [("M2.x", 1.0), ("x", 1.0)]
    assert ctx.origin == {"M2G": ("M2", "multiplier_error")} and not ctx.lags


def test_an_exact_multiplier_passes_through():
    el, out, _ = realized("M1", servo_lag=None, multiplier_error=None)
    assert out == [el]


# -- kinds without a model ---------------------------------------------------------------------


def test_kinds_without_realize_pass_through_the_realization_unchanged():
    text = board_text(
        "R1 ref one", "A1 int x one ic=0", "table f", "  -1 -1", "  1 1", "end",
        "F1 fgen f x table=f", "A2 lim l x lo=-0.5 hi=0.5", "C1 cmp k x one", "N1 noise n q=1e-4 dt=0.01",
        "channel f f", "channel l l", "channel k k", "channel n n",
    )
    board = analogsim.loads(text)
    ideal_only = [el for el in board.elements if ELEMENTS[el.kind].realize is None]
    assert {el.kind for el in ideal_only} == {"ref", "fgen", "lim", "cmp", "noise"}
    out = realize(board, REAC).board.elements
    for el in ideal_only:
        assert el in out
