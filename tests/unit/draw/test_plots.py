"""The recorder-style pictures of analogsim.draw.plot: X-Y plotter, Bode family,
3-D surface (the strip chart is exercised by `run --plot`)."""

from __future__ import annotations

import numpy as np
import pytest

from analogsim.errors import AnalogsimError
from analogsim.netlist import load_board
from analogsim.draw.plot import bode_plot, strip_chart, surface_plot, xy_plot

from tests.support import BOARDS


def test_xy_plot_draws_one_channel_against_another_and_marks_the_overload(tmp_path):
    result = load_board(BOARDS / "overload_demo.board").run(samples=501)
    fig = xy_plot(result, "mhx", "x", tmp_path / "xy.svg", title="overload")
    assert (tmp_path / "xy.svg").stat().st_size > 2000
    ax = fig.axes[0]
    pen = ax.lines[0]
    np.testing.assert_array_equal(pen.get_xdata(), result.traces["mhx"])
    np.testing.assert_array_equal(pen.get_ydata(), result.traces["x"])
    # A1 (net x) overloads at t = 2 ln 10, where x = 1 and -0.5 x = -0.5
    (note,) = [t for t in ax.texts if t.get_text().startswith("overload")]
    assert note.get_text() == "overload A1"
    cross = [line for line in ax.lines if line.get_marker() == "x"][0]
    assert cross.get_xdata()[0] == pytest.approx(-0.5, abs=2e-3)
    assert cross.get_ydata()[0] == pytest.approx(1.0, abs=4e-3)


def test_xy_plot_refuses_a_channel_the_run_does_not_have():
    result = load_board(BOARDS / "harmonic_oscillator.board").run(until=1.0, samples=11)
    with pytest.raises(AnalogsimError, match=r"no channel 'y' to plot \(channels: x, xdot\)"):
        xy_plot(result, "x", "y")


def test_bode_plot_shows_decibels_and_degrees(tmp_path):
    omega = np.geomspace(0.01, 100, 81)
    lags = {f"T = {T:g}": 1 / (1 + 1j * omega * T) for T in (0.1, 1.0, 10.0)}
    fig = bode_plot(omega, lags, tmp_path / "bode.png", title="first-order lags")
    assert (tmp_path / "bode.png").stat().st_size > 5000
    mag, ph = fig.axes
    i = int(np.argmin(np.abs(omega - 1.0)))
    assert mag.lines[1].get_ydata()[i] == pytest.approx(-10 * np.log10(2), abs=1e-9)  # T = 1 at its corner: -3.01 dB
    assert ph.lines[1].get_ydata()[i] == pytest.approx(-45.0, abs=1e-9)
    with_refs = bode_plot(omega, lags, references=lags)
    assert len(with_refs.axes[0].lines) == 6 and with_refs.axes[0].lines[0].get_linestyle() == "None"


def test_surface_plot_and_its_shape_check(tmp_path):
    x, y = np.linspace(0, 1, 5), np.linspace(0, 2, 7)
    z = np.add.outer(x, y)
    surface_plot(x, y, z, tmp_path / "s.png", xlabel="x", ylabel="y", zlabel="x + y", reference=z)
    assert (tmp_path / "s.png").stat().st_size > 5000
    with pytest.raises(AnalogsimError, match=r"surface values of shape \(7, 5\): expected \(5, 7\)"):
        surface_plot(x, y, z.T)


def test_strip_chart_keeps_the_full_scale_lines_and_overload_mark(tmp_path):
    result = load_board(BOARDS / "overload_demo.board").run(samples=501)
    fig = strip_chart(result, tmp_path / "strip.svg")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts] == ["overload A1"]
    assert ax.lines[-1].get_xdata()[0] == pytest.approx(2 * np.log(10), abs=1e-6)
