"""The track-and-hold (``th``): it follows its input while its control is above
zero and holds the value the input had where the control fell to zero.

Reference values are closed forms: the shipped board tracks u = a sin t while
cos 2t > 0, so its output is u with its magnitude held at a sin(pi/4), and its
hold and track instants are pi/4 + k pi/2."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.diagram import draw_board
from analogsim.elements import ELEMENTS
from analogsim.runtime.run import Machine
from analogsim.verify.compare import check_board

from tests.support import BOARDS, board_text

UNTIL = 4 * math.pi


def staircase(t, a: float = 0.8):
    """The board's output: a sin t, its magnitude held at a sin(pi/4)."""
    u = a * np.sin(t)
    return np.sign(u) * np.minimum(np.abs(u), a * math.sin(math.pi / 4))


def test_the_board_draws_its_staircase_and_switches_at_the_exact_instants():
    board = analogsim.load(BOARDS / "track_hold.board")
    machine = Machine(compile_board(board), samples=4001)
    machine.op(UNTIL)
    result = machine.result()
    instants = math.pi / 4 + math.pi / 2 * np.arange(8)  # holds, then tracks again, four times
    # (to the run's error in w over w's slope at its zeros, 1.8 per second)
    np.testing.assert_allclose(machine.switches.memories.times, instants, rtol=0, atol=2e-10)
    assert np.max(np.abs(result.traces["s"] - staircase(result.t))) < 1e-6
    assert not result.overloads
    # flat while it holds: every sample of a hold is the value caught at its start
    phase = np.mod(result.t - math.pi / 4, math.pi)
    held = (phase > 1e-9) & (phase < math.pi / 2 - 1e-9) & (result.t > math.pi / 4)
    for k in range(4):
        step = held & (np.abs(result.t - (math.pi / 2 + k * math.pi)) < math.pi / 4)
        assert np.ptp(result.traces["s"][step]) < 1e-12


def test_the_board_passes_its_check():
    report = check_board(analogsim.load(BOARDS / "track_hold.board"))
    assert report.passed and report.variables["s"].max_abs_error < 1e-6


def direct(control: str, ic: str = "-0.8") -> str:
    """u = 0.8 sin t and c = 0.8 cos t from one oscillator; the track-and-hold reads ``control``."""
    return board_text(
        f"operate {UNTIL}",
        "A1 int -u c ic=0",
        f"A2 int -c -u ic={ic}",
        "A3 inv c -c",
        "A4 inv u -u",
        f"H1 th s u {control}",
        "channel s s",
        "channel u u",
    )


def test_a_control_that_crosses_zero_by_itself_is_found_by_the_root_finder():
    # c = 0.8 cos t: it tracks up to pi/2, holds u = 0.8 to 3 pi/2, where it jumps to u = -0.8 and
    # tracks, and holds 0.8 again from 5 pi/2 to 7 pi/2
    machine = Machine(compile_board(analogsim.loads(direct("c"), "direct.board")), samples=4001)
    machine.op(UNTIL)
    result = machine.result()
    t = result.t
    np.testing.assert_allclose(machine.switches.memories.times, [0.5, 1.5, 2.5, 3.5] * np.array(math.pi), rtol=0, atol=1e-10)
    holding = (np.cos(t) <= 0)
    expected = np.where(holding, 0.8, 0.8 * np.sin(t))
    away = np.min(np.abs(t[:, None] - math.pi * np.array([0.5, 1.5, 2.5, 3.5])[None, :]), axis=1) > 1e-6
    assert np.max(np.abs(result.traces["s"] - expected)[away]) < 1e-6


def test_at_the_end_of_ic_it_holds_the_input_if_the_control_is_not_above_zero():
    # c = -0.8 cos t, u = -0.8 sin t: the control is below zero at once; it holds u(0) = 0 until t = pi/2
    result = analogsim.loads(direct("c", ic="0.8"), "held.board").run(until=math.pi, samples=1001)
    t = result.t
    before = t < math.pi / 2 - 1e-9
    assert np.all(result.traces["s"][before] == 0.0)
    after = t > math.pi / 2 + 1e-9
    np.testing.assert_allclose(result.traces["s"][after], -0.8 * np.sin(t[after]), rtol=0, atol=1e-6)


def test_a_sweep_and_an_ensemble_keep_a_held_value_per_member():
    board = analogsim.load(BOARDS / "track_hold.board")
    amplitudes = np.array([0.8, 0.5, 0.2])
    swept = board.sweep("a", amplitudes, samples=2001)
    for j, a in enumerate(amplitudes):
        assert np.max(np.abs(swept.traces["s"][j] - staircase(swept.t, a))) < 1e-6, a
    ensemble = board.ensemble(2, samples=2001)
    assert np.max(np.abs(ensemble.traces["s"] - staircase(ensemble.t)[None, :])) < 1e-6


def test_the_real_machine_runs_it_near_the_ideal_staircase():
    result = analogsim.load(BOARDS / "track_hold.board").run(profile="reac", samples=2001)
    # the oscillators' finite gain, leakage and drift move the input by about 1e-3 over two periods
    assert np.max(np.abs(result.traces["s"] - staircase(result.t))) < 5e-3


def test_its_rule_and_its_symbol():
    rule = ELEMENTS["th"]
    assert rule.ports == ("in", "ctl") and rule.memory is not None and rule.realize is None
    board = analogsim.load(BOARDS / "track_hold.board")
    assert rule.ops(board.element("H1")) == 1


def test_the_diagram_draws_the_track_and_hold_symbol(tmp_path):
    out = tmp_path / "th.svg"
    draw_board(analogsim.load(BOARDS / "track_hold.board"), out)
    tree = ET.parse(out)
    svg = "{http://www.w3.org/2000/svg}"
    assert any(g.get("id") == "symbol-H1" for g in tree.iter(f"{svg}g"))
    assert "T/H" in ["".join(t.itertext()).strip() for t in tree.iter(f"{svg}text")]


@pytest.mark.parametrize("line", ["H1 th s u", "H1 th s u c c"])
def test_it_takes_an_input_and_a_control(line):
    with pytest.raises(analogsim.errors.AnalogsimError, match="H1"):
        analogsim.loads(board_text("A1 int u", "A2 int c", line, "channel s s"), "bad.board")
