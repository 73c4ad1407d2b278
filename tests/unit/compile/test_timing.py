"""The compiler's passes through the kinds' hooks: time classes of a time base chain,
its constant rates and corners, the weight of the element-by-element code, the
switch positions' lock, the settings a sweep may vary."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.compile.fold import element_ops
from analogsim.compile.timing import time_classes
from analogsim.elements import TimeClass
from analogsim.elements.modes import ModeLock
from analogsim.errors import BoardError

from tests.support import board_text

TIME_BASE = board_text(
    "param a = 0.5",
    "table f",
    "-1 0",
    "-0.75 0.1",
    "-0.25 0.3",
    "0 1",
    "end",
    "R1 ref r value=+1",
    "P1 pot p r k=a",
    "A1 int h p ic=0",  # h = -0.5 t: a time base
    "A2 int q h ic=0",  # q = 0.25 t²: not affine
    "A3 sum s h r*10",  # affine
    "M1 mul m h r",  # affine: one factor constant
    "M2 mul w h h",  # quadratic
    "F1 fgen g h table=f",  # a function of time: its breakpoints are corners
    "A4 int u g ic=0",
)


def test_a_time_base_chain_is_classified_and_its_rate_taken():
    compiled = compile_board(analogsim.loads(TIME_BASE))
    affine = {compiled.net_names[k] for k in compiled.timing.affine_nets}
    assert affine == {"h", "s", "m"}
    rates = dict(zip((el.output for el in compiled.state_elements), compiled.timing.rates))
    assert rates == {"h": -0.5, "q": 0.0, "u": 0.0}
    assert compiled.timing.corners == [(compiled.net_index("h"), (-1.0, -0.75, -0.25, 0.0))]
    # h = -0.5 t passes -0.25 at 0.5 s, -0.75 at 1.5 s and -1 at 2 s (0 at the start is no corner)
    assert compiled.segment_times(0.0, compiled.initial_state(), 10.0) == pytest.approx([0.5, 1.5, 2.0], abs=1e-12)


def test_a_frozen_net_is_constant_and_what_integrates_it_a_time_base():
    compiled = compile_board(analogsim.loads(TIME_BASE), freeze={"h": -0.25})
    affine = {compiled.net_names[k] for k in compiled.timing.affine_nets}
    assert affine == {"q", "u"}  # q and u integrate the constants h and f(h)
    rates = dict(zip((el.output for el in compiled.state_elements), compiled.timing.rates))
    assert rates == {"h": 0.0, "q": 0.25, "u": -0.3}  # -(h), -(f(-0.25)); h itself held
    assert compiled.segment_times(0.0, compiled.initial_state(), 10.0) == []


def test_each_member_of_a_sweep_has_its_own_time_base_corners():
    compiled = compile_board(analogsim.loads(TIME_BASE), sweep={"a": np.array([0.5, 0.25])})
    x0 = np.zeros((compiled.n_states, 2))
    # rates -0.5 and -0.25: the corners of both members
    assert compiled.segment_times(0.0, x0, 10.0) == pytest.approx([0.5, 1.0, 1.5, 2.0, 3.0, 4.0], abs=1e-12)


def test_a_chain_of_thousands_of_integrators_is_classified_without_recursion():
    n = 3000
    lines = ["R1 ref r value=+1", "A1 int y1 r"] + [f"A{i} int y{i} y{i - 1}" for i in range(2, n + 1)]
    board = analogsim.loads(board_text(*lines))
    drivers = board.drivers()
    # from the end of the chain: every class waits on the one before it
    order = [f"y{i}" for i in range(n, 0, -1)] + ["r"]
    kind = time_classes(order, drivers, freeze={})
    assert kind["r"] == TimeClass.CONST and kind["y1"] == TimeClass.AFFINE
    assert {kind[f"y{i}"] for i in range(2, n + 1)} == {TimeClass.OTHER}


def test_the_element_by_element_code_is_weighed_by_the_ops_hooks():
    board = analogsim.loads(TIME_BASE)
    # R1 0, P1 1, A1 1, A2 1, A3 3 (addition, gain 10, sign), M1 1, M2 1, F1 1, A4 1
    assert element_ops(board, freeze={}) == 10
    assert element_ops(board, freeze={"s": 0.0, "h": 0.0}) == 10 - 3 - 1


SWITCHES = board_text(
    "param a = 0.3",
    "R1 ref r value=+1",
    "R2 ref m value=-1",
    "P1 pot p r k=a",
    "A1 int y p ic=0.1",
    "C1 cmp s y r m",
    "A2 lim l y lo=-0.5 hi=0.5",
    "A3 int z s l",
)


def test_the_switch_positions_are_one_lock_made_once_per_compile():
    compiled = compile_board(analogsim.loads(SWITCHES))
    assert isinstance(compiled.modes, ModeLock)
    # registered in schedule order: l before s (one generation, sorted by name)
    assert compiled.modes.index == {"A2": 0, "C1": 1}
    helpers = compiled.rhs.__globals__
    assert helpers["_switch"].__self__ is compiled.modes and helpers["_limit"].__self__ is compiled.modes
    assert "_lock" not in helpers
    assert compile_board(analogsim.loads(board_text("R1 ref r value=+1", "A1 int y r"))).modes is None


def test_the_batch_code_of_a_sweep_switches_freely():
    compiled = compile_board(analogsim.loads(SWITCHES), sweep={"a": np.array([0.2, 0.4])})
    for fn in (compiled.batch.rhs, compiled.batch.members):
        assert fn.__globals__["_switch"].__self__ is not compiled.modes


def test_a_sweep_varies_pot_settings_and_ics_and_refuses_other_settings():
    ok = board_text("param a = 0.3", "R1 ref r value=+1", "P1 pot p r k=a", "A1 int y p ic=a")
    compiled = compile_board(analogsim.loads(ok), sweep={"a": np.array([0.2, 0.4])})
    assert compiled.batch is not None and compiled.batch.ensemble is None
    bad = board_text("param a = 0.3", "R1 ref r value=+1", "A1 int y r", "A2 lim l y lo=-a hi=0.5")
    with pytest.raises(BoardError, match=r"A2: its setting lo=-a depends on the swept param"):
        compile_board(analogsim.loads(bad), sweep={"a": np.array([0.2, 0.4])})


def test_the_compiler_context_offers_what_the_hooks_may_use():
    from analogsim.check import SettingResolver
    from analogsim.compile import EmitContext
    from analogsim.compile.members import Members
    from analogsim.elements import base
    from analogsim.machine.profiles import get_profile

    board = analogsim.loads(SWITCHES)
    resolver = SettingResolver(board, {"a": 0.3}, set(board.drivers()))
    ctx = EmitContext({net: net for net in board.drivers()}, resolver, get_profile("reac"), board, Members())
    assert isinstance(ctx, base.EmitContext)
    assert ctx.modes() is ctx.modes()  # one lock per compile
    assert ctx.dial(0.12346) == pytest.approx(0.1235, abs=1e-15)  # the reac's dials read to 1e-4
    assert ctx.member_values(board.element("P1"), "k") is None  # no sweep: one value for all
