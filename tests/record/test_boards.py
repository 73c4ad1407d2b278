"""Tier 2: whole shipped boards against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim

from tests.support import BOARDS


def test_harmonic_oscillator_ten_periods_within_1e_6():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    r = board.run(samples=4001)
    np.testing.assert_allclose(r.traces["x"], 0.5 * np.cos(r.t), atol=1e-6)
    np.testing.assert_allclose(r.traces["xdot"], -0.5 * np.sin(r.t), atol=1e-6)
    assert r.overloads == []


def test_damped_oscillator_against_closed_form():
    # x'' + 0.4 x' + 4 x = 0, x(0) = 0.5, x'(0) = 0
    board = analogsim.load(BOARDS / "damped_oscillator.board")
    r = board.run()
    wn, zeta = 2.0, 0.1
    wd = wn * math.sqrt(1 - zeta**2)
    s = zeta * wn
    x = 0.5 * np.exp(-s * r.t) * (np.cos(wd * r.t) + s / wd * np.sin(wd * r.t))
    np.testing.assert_allclose(r.traces["x"], x, atol=1e-7)


def test_overload_demo_lamp_lights_at_the_hand_computed_time():
    board = analogsim.load(BOARDS / "overload_demo.board")
    r = board.run()
    assert [o.element for o in r.overloads] == ["A1"]
    over = r.overloads[0]
    assert over.time == pytest.approx(2 * math.log(10), abs=1e-6)
    assert over.peak == pytest.approx(0.1 * math.exp(2.5), rel=1e-8)
    assert over.excess_pct == pytest.approx((0.1 * math.exp(2.5) - 1) * 100, rel=1e-6)


def test_hold_freezes_the_state_and_op_resumes():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    m = board.machine()
    m.op(1.0)
    m.hold(2.5)
    held = m.x.copy()
    m.op(1.0)
    r = m.result()
    hold = r.modes == "HOLD"
    assert hold.sum() == 1 and r.t[hold][0] == pytest.approx(3.5)
    # after the hold the oscillator continues as if no time had passed: x = 0.5 cos(t - 2.5)
    after = r.t > 3.5
    np.testing.assert_allclose(r.traces["x"][after], 0.5 * np.cos(r.t[after] - 2.5), atol=1e-8)
    assert held[0] == pytest.approx(-0.5 * math.sin(1.0), abs=1e-9)


def test_ic_mode_resets_the_machine():
    m = analogsim.load(BOARDS / "harmonic_oscillator.board").machine()
    m.op(2.0)
    m.ic()
    assert m.t == 0.0
    np.testing.assert_allclose(m.x, m.compiled.initial_state())


@pytest.mark.parametrize("path", sorted(BOARDS.glob("*.board")), ids=lambda p: p.name)
def test_load_write_load_is_equal(path):
    board = analogsim.load(path)
    again = analogsim.loads(board.write(), str(path))
    assert again == board


def test_result_csv_has_time_then_channels(tmp_path):
    r = analogsim.load(BOARDS / "harmonic_oscillator.board").run(until=1.0, samples=11)
    out = tmp_path / "r.csv"
    r.to_csv(out)
    lines = out.read_text().splitlines()
    assert lines[0] == "t [s],problem_t [s],x [m],xdot [m/s]"
    assert len(lines) == 12
    assert float(lines[-1].split(",")[2]) == pytest.approx(0.5 * math.cos(1.0), abs=1e-9)  # x, 1 m a machine unit
