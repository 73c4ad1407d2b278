"""What a notebook shows: a board's diagram, a record's table and chart, a scaling table;
never an error."""

from __future__ import annotations

import re

import numpy as np
import pytest
from IPython.lib.pretty import pretty

import analogsim
from analogsim import diagram
from analogsim.runtime.result import Result
from analogsim.scaling.tables import scaling_table
from tests.support import BOARDS


def test_a_board_shows_its_computer_diagram():
    board = analogsim.load(BOARDS / "damped_oscillator.board")
    svg = board._repr_svg_()
    assert svg.startswith("<?xml") and "<svg" in svg
    for designator in ("A1", "A2", "A3", "P1", "P2"):
        assert f'id="symbol-{designator}"' in svg


def test_a_board_that_cannot_be_drawn_shows_its_text(monkeypatch):
    board = analogsim.load(BOARDS / "damped_oscillator.board")
    monkeypatch.setattr(diagram, "diagram_svg", lambda b: 1 / 0)
    assert board._repr_svg_() is None  # the notebook falls back to the text
    assert pretty(board) == board.write().rstrip("\n")


def _cells(html: str, name: str) -> list[str]:
    row = re.search(rf"<tr><td[^>]*>{re.escape(name)}</td>(.*?)</tr>", html)
    return re.findall(r"<td[^>]*>(.*?)</td>", row.group(1))


def test_a_result_shows_its_final_values_in_problem_units_and_a_chart():
    result = analogsim.load(BOARDS / "pendulum_large.board").run()
    html = result._repr_html_()
    variable, final, unit, machine, peak = _cells(html, "theta")
    theta = result.traces["theta"]
    assert (variable, unit) == ("theta", "rad")
    assert float(final) == pytest.approx(theta[-1] * np.pi, rel=1e-5)  # scale pi: one machine unit is pi rad
    assert float(machine) == pytest.approx(theta[-1], rel=1e-5)
    assert float(peak) == pytest.approx(np.abs(theta).max(), rel=1e-3)
    assert "no overload lamp lit" in html and '<img src="data:image/png;base64,' in html


def test_a_result_lists_its_lit_lamps():
    result = analogsim.load(BOARDS / "overload_demo.board").run()
    html = result._repr_html_()
    assert "overload lamps lit" in html and "OVERLOAD A1" in html and "OVERLOAD A2" not in html


def test_a_sweep_shows_the_range_over_its_members():
    board = analogsim.load(BOARDS / "pendulum_large.board")
    sweep = board.sweep("theta0", [0.5, 1.0])
    _, final, _, _, _ = _cells(sweep._repr_html_(), "theta")
    low, high = (float(v) for v in final.split(" to "))
    ends = sweep.traces["theta"][:, -1] * np.pi
    assert (low, high) == pytest.approx((ends.min(), ends.max()), rel=1e-5)


def test_a_broken_record_is_shown_without_an_error():
    broken = Result(t=np.zeros(0), traces={"x": np.zeros(0)})
    assert "cannot be shown" in broken._repr_html_() or "<table" in broken._repr_html_()


def test_a_scaling_table_shows_its_variables_and_pots():
    html = scaling_table(analogsim.load(BOARDS / "damped_oscillator.board"))._repr_html_()
    assert "variables" in html and "potentiometers" in html
    assert _cells(html, "P2")[:3] == ["0.4", "A1", "10"]
