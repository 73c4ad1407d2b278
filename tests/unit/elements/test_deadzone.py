"""The dead zone (``dead``): closed forms for a sine through it.

With x = -A sin t from an oscillator on the board, the output is
D(x) = x - d above +d, x + d below -d and 0 in between, and an integrator of
it, z' = -D(x), reaches z(π) = 2A cos t0 - d (π - 2 t0) after half a period,
t0 = asin(d/A) the instant x leaves the band."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim
from analogsim.diagram import draw_board, element_settings
from analogsim.errors import DiagnosticsError

from tests.support import board_text

D = 0.3


def sine_board(d=D, until: float = 2 * math.pi) -> str:
    return board_text(
        f"operate {until}",
        "param a = 0.8",
        "A1 int x c ic=0",  # x' = -c
        "A2 int mc x ic=-a",  # mc' = -x
        "A3 inv c mc",  # x'' = -x, x(0) = 0, x'(0) = -a: x = -a sin t
        f"D1 dead y x d={d}",
        "A4 int z y ic=0",
        "channel x x",
        "channel y y",
        "channel z z",
    )


def dead_zone(x, d=D):
    return np.where(x > d, x - d, np.where(x < -d, x + d, 0.0))


def half_period_integral(a, d=D):
    t0 = math.asin(d / a)
    return 2 * a * math.cos(t0) - d * (math.pi - 2 * t0)


def test_a_sine_through_the_dead_zone_and_its_integral():
    result = analogsim.loads(sine_board(until=math.pi), "dz.board").run(samples=1001)
    x = -0.8 * np.sin(result.t)
    np.testing.assert_allclose(result.traces["x"], x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.traces["y"], dead_zone(x), rtol=0, atol=1e-9)
    # the solver stops at the band's edges, so the integral of the broken line is exact
    assert abs(result.traces["z"][-1] - half_period_integral(0.8)) < 1e-9
    assert result.overloads == []


def test_an_input_inside_the_band_passes_nothing():
    result = analogsim.loads(sine_board(d=0.9), "dz.board").run(samples=201)
    assert np.all(result.traces["y"] == 0.0) and np.all(result.traces["z"] == 0.0)


def test_a_sweep_of_the_amplitude_gives_each_member_its_own_corners():
    amplitudes = np.array([0.4, 0.6, 0.8, 1.0])
    swept = analogsim.loads(sine_board(until=math.pi), "dz.board").sweep("a", amplitudes, samples=801)
    for j, a in enumerate(amplitudes):
        x = -a * np.sin(swept.t)
        np.testing.assert_allclose(swept.traces["y"][j], dead_zone(x), rtol=0, atol=1e-6)
        assert abs(swept.traces["z"][j][-1] - half_period_integral(a)) < 1e-6


@pytest.mark.parametrize("d", ["0", "-0.2", "1"])
def test_a_band_outside_one_machine_unit_is_refused(d):
    with pytest.raises(DiagnosticsError, match=rf"dead zone D1: d={float(d):g} is outside 0 < d < 1"):
        analogsim.loads(sine_board(d=d), "dz.board").compile()


def test_it_is_drawn_as_a_diode_network_with_its_band(tmp_path):
    board = analogsim.loads(sine_board(), "dz.board")
    assert element_settings(board)["D1"] == "±0.3"
    draw_board(board, tmp_path / "dz.svg")
    svg = (tmp_path / "dz.svg").read_text()
    assert "D1" in svg and "±0.3" in svg
