"""The control panel's figure, driven headless (Agg) by synthetic mouse events on its
widgets: a slider moved is a fresh run with that setting, the lamps and the status
line follow, HOLD freezes the trace on the screen."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backend_bases import MouseEvent  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

import analogsim  # noqa: E402
from analogsim.runtime.panel import SCOPE_SOLVER  # noqa: E402
from analogsim.runtime.run import run_board  # noqa: E402
from tests.support import BOARDS, board_text  # noqa: E402

DAMPED = BOARDS / "damped_oscillator.board"


@pytest.fixture
def panel():
    p = analogsim.panel(DAMPED)
    p.figure.canvas.draw()  # as a window shows it first: the screen saved, then only what moves is drawn
    yield p
    plt.close(p.figure)


def _mouse(fig, name: str, x: float, y: float) -> None:
    fig.canvas.callbacks.process(name, MouseEvent(name, fig.canvas, x, y, button=1))


def _drag(slider, value: float) -> None:
    """Press on the slider's track at ``value`` and let go there, as the hand does."""
    fig = slider.ax.figure
    x, y = slider.ax.transData.transform((value, 0.5))
    _mouse(fig, "button_press_event", x, y)
    _mouse(fig, "button_release_event", x, y)


def _click(ax) -> None:
    x, y = ax.transAxes.transform((0.5, 0.5))
    _mouse(ax.figure, "button_press_event", x, y)
    _mouse(ax.figure, "button_release_event", x, y)


def _fresh(k1: float):
    text = DAMPED.read_text().replace("k=0.4              # 0.4 x'", f"k={k1!r}")
    return run_board(analogsim.loads(text, str(DAMPED)), samples=401, **SCOPE_SOLVER)


def test_moving_a_slider_is_a_fresh_run_with_that_setting(panel):
    view = panel.view
    slider = view.sliders["P1"]
    _drag(slider, 0.2345)
    assert slider.val == pytest.approx(0.2345, abs=1e-4 / 2)  # snapped to the dial's steps
    fresh = _fresh(float(slider.val))
    for name in ("x", "xdot"):
        np.testing.assert_allclose(panel.result.traces[name], fresh.traces[name], rtol=0, atol=1e-12)
        np.testing.assert_allclose(view.lines[name].get_ydata(), fresh.traces[name], rtol=0, atol=1e-12)
    assert panel.value("P1") == slider.val


def test_an_overloading_slider_lights_its_lamp_only(panel):
    view = panel.view
    _drag(view.sliders["P2"], 1.0)
    colors = {name: to_hex(lamp.get_facecolor()) for name, lamp in view.lamp_patches.items()}
    assert colors["A1"] == "#e8261c" and colors["A2"] == colors["A3"] == "#3a3a3a"
    assert "OVERLOAD A1 peak -1.437" in view.status.get_text()
    _drag(view.sliders["P2"], 0.4)
    assert {to_hex(lamp.get_facecolor()) for lamp in view.lamp_patches.values()} == {"#3a3a3a"}


def test_hold_freezes_the_trace_on_the_screen(panel):
    view = panel.view
    _click(view.buttons["HOLD"].ax)
    assert panel.mode == "HOLD"
    shown = view.lines["x"].get_ydata().copy()
    _drag(view.sliders["P1"], 0.1)
    np.testing.assert_array_equal(view.lines["x"].get_ydata(), shown)
    _click(view.buttons["REP"].ax)
    np.testing.assert_allclose(view.lines["x"].get_ydata(), _fresh(float(view.sliders["P1"].val)).traces["x"], atol=1e-12)


def test_the_profile_is_chosen_on_the_panel(panel):
    view = panel.view
    label = next(t for t in view.profiles.labels if t.get_text() == "reac")
    box = label.get_window_extent(view.figure.canvas.get_renderer())
    x, y = (box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2
    _mouse(view.figure, "button_press_event", x, y)
    _mouse(view.figure, "button_release_event", x, y)
    assert panel.profile.name == "reac"
    assert "reac" in view.status.get_text()


def test_xy_mode_draws_one_channel_against_the_other():
    panel = analogsim.panel(DAMPED, xy=("x", "xdot"))
    (line,) = panel.view.lines.values()
    np.testing.assert_array_equal(line.get_xdata(), panel.result.traces["x"])
    np.testing.assert_array_equal(line.get_ydata(), panel.result.traces["xdot"])
    plt.close(panel.figure)


def test_a_pot_follows_its_param_and_a_refused_setting_is_said(tmp_path):
    path = tmp_path / "follow.board"
    path.write_text(board_text(
        "title a pot set from a param", "operate 2", "param a = 0.25   # the rate",
        "P1 pot ka  -ref  k=a*3   # three times a", "R1 ref -ref value=-1", "A1 int y ka ic=0",
    ))
    panel = analogsim.panel(path)
    view = panel.view
    assert view.sliders["P1"].val == pytest.approx(0.75)
    _drag(view.sliders["a"], 0.3)
    assert view.sliders["P1"].val == pytest.approx(panel.value("a") * 3)
    _drag(view.sliders["a"], 0.45)  # P1 would be set to 1.35: no pot goes beyond 1
    assert "above 1" in view.status.get_text()
    assert panel.value("a") == pytest.approx(view.sliders["a"].val) and view.sliders["a"].val < 0.34
    plt.close(panel.figure)


def test_what_the_knobs_redraw_is_what_a_full_draw_shows():
    """The screen drawn by blitting (only what moved) matches the whole figure drawn anew."""
    panel = analogsim.panel(BOARDS / "pendulum_large.board")
    canvas = panel.figure.canvas
    canvas.draw()
    for name, value in (("theta0", 1.0), ("P1", 0.2), ("theta0", 2.0), ("P2", 0.05)):
        _drag(panel.view.sliders[name], value)
    blitted = np.asarray(canvas.buffer_rgba()).astype(int)
    canvas.draw()
    drawn = np.asarray(canvas.buffer_rgba()).astype(int)
    assert np.abs(blitted - drawn).max() <= 16  # (antialiasing of the traces; a stale handle or reading is 100s)
    plt.close(panel.figure)
