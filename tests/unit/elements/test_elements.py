"""Tier 1: each element alone, against its equation (closed forms by hand)."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.errors import DiagnosticsError

from tests.support import board_text


def run(text: str, until: float, **kw):
    return analogsim.loads(text).run(until=until, **kw)


def test_summer_inverts_and_weights_its_inputs():
    r = run(board_text(
        "R1 ref one value=+1",
        "P1 pot a one k=0.03",
        "P2 pot b one k=0.05",
        "A1 sum s a*10 b",
        "channel s s",
    ), 1.0)
    assert r.final["s"] == pytest.approx(-(10 * 0.03 + 0.05), abs=1e-15)


def test_inverter_changes_sign():
    r = run(board_text("R1 ref m value=-1", "P1 pot a m k=0.25", "A1 inv b a", "channel b b"), 1.0)
    assert r.final["b"] == pytest.approx(0.25, abs=1e-15)


def test_integrator_ramps_with_gain_and_ic():
    # out = IC - ∫ 10 * 0.02 dt = 0.5 - 0.2 t
    r = run(board_text("R1 ref one value=+1", "P1 pot a one k=0.02", "A1 int y a*10 ic=0.5", "channel y y"), 3.0)
    t = r.t
    np.testing.assert_allclose(r.traces["y"], 0.5 - 0.2 * t, atol=1e-12)


def test_integrator_ic_from_a_net():
    # the IC input fed by a pot from the -1 reference: the output starts at the pot's value
    r = run(board_text("R1 ref m value=-1", "P1 pot c m k=0.3", "A1 int y ic=c", "channel y y"), 1.0)
    np.testing.assert_allclose(r.traces["y"], -0.3, atol=1e-15)


def test_integrator_ic_from_a_board_param():
    text = board_text("param y0 = 0.25", "A1 int y ic=y0", "channel y y")
    assert run(text, 1.0).final["y"] == pytest.approx(0.25)
    assert analogsim.loads(text).run(until=1.0, params={"y0": -0.5}).final["y"] == pytest.approx(-0.5)


def test_pot_attenuates():
    r = run(board_text("R1 ref one value=+1", "P1 pot a one k=0.7071", "channel a a"), 1.0)
    assert r.final["a"] == pytest.approx(0.7071, abs=1e-15)


def test_multiplier_is_a_non_inverting_product():
    # x = 0.5 t (ramp), y = -0.8: product -0.4 t
    r = run(board_text(
        "R1 ref one value=+1", "R2 ref m value=-1",
        "P1 pot a m k=0.5", "A1 int x a",
        "P2 pot y m k=0.8", "A2 inv my y",
        "M1 mul p x y",
        "channel p p", "channel my my",
    ), 2.0)
    np.testing.assert_allclose(r.traces["p"], -0.8 * 0.5 * r.t, atol=1e-12)


FGEN = board_text(
    "table f",
    "  -0.5 0.2",
    "  0.0 -0.4",
    "  0.5 0.6",
    "end",
    "R1 ref m value=-1",
    "P1 pot a m k=0.25",
    "A1 int h a ic=-1",       # h = -1 + 0.25 t: sweeps -1 .. +1 in 8 s
    "F1 fgen f h table=f",
    "channel f f", "channel h h",
)


def test_function_generator_interpolates_and_holds_its_ends():
    r = run(FGEN, 8.0)
    h = -1 + 0.25 * r.t
    expected = np.interp(h, [-0.5, 0.0, 0.5], [0.2, -0.4, 0.6])
    np.testing.assert_allclose(r.traces["f"], expected, atol=1e-12)
    assert r.traces["f"][0] == pytest.approx(0.2)  # held below the first breakpoint
    assert r.traces["f"][-1] == pytest.approx(0.6)  # held above the last


def test_time_base_breakpoints_become_segment_boundaries():
    compiled = analogsim.loads(FGEN).compile()
    # h = -1 + 0.25 t passes -0.5, 0, 0.5 at t = 2, 4, 6
    assert compiled.segment_times(0.0, compiled.initial_state(), 8.0) == pytest.approx([2.0, 4.0, 6.0])


def test_frozen_net_holds_the_function_generator_drive():
    r = analogsim.loads(FGEN).run(until=1.0, freeze={"h": 0.25})
    assert r.final["f"] == pytest.approx(np.interp(0.25, [-0.5, 0, 0.5], [0.2, -0.4, 0.6]))
    assert r.final["h"] == 0.25


def test_pot_above_one_is_an_error_that_suggests_gain_ten():
    board = analogsim.loads(board_text("R1 ref one", "P1 pot a one k=2.5", "A1 inv b a", "channel b b"))
    with pytest.raises(DiagnosticsError, match=r"pot P1 setting k=2.5 is above 1: pots only attenuate; set k=0.25 and feed a gain-10 input"):
        board.compile()


def test_pot_below_zero_is_an_error():
    board = analogsim.loads(board_text("R1 ref one", "P1 pot a one k=-0.1", "A1 inv b a", "channel b b"))
    with pytest.raises(DiagnosticsError, match=r"setting k=-0.1 is below 0: expected 0 ≤ k ≤ 1"):
        board.compile()


def test_reference_must_be_plus_or_minus_one():
    board = analogsim.loads(board_text("R1 ref one value=0.5", "A1 inv b one", "channel b b"))
    with pytest.raises(DiagnosticsError, match=r"reference R1 value=0.5: expected \+1 or -1"):
        board.compile()


def test_reac_profile_clips_and_saturated_integrator_stops():
    # x' = 0.5 x from 0.1 reaches the 1.1 clip at t = 2 ln 11 and then stays there
    board = analogsim.load("patchboards/overload_demo.board")
    r = board.run(until=5.0, profile="reac", samples=501)
    assert max(abs(r.traces["x"])) == pytest.approx(1.1, abs=1e-9)
    after = r.t > 2 * np.log(11) + 1e-6
    np.testing.assert_allclose(r.traces["x"][after], 1.1, atol=1e-9)
    assert r.overloads[0].clipped
