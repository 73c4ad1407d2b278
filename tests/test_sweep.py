"""Batched sweeps: one solve for many values of a param, each member against its closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import analogsim
from analogsim.errors import RunError
from analogsim.sweep import parse_sweep, sweep_board

from .conftest import board_text

GROWTH = board_text(
    "param k = 0.5",
    "param x0 = 0.1",
    "operate 5",
    "P1 pot a x k=k",
    "A2 inv ma a",
    "A1 int x ma ic=x0",  # x' = k x
    "channel x x",
)


def test_each_member_follows_its_own_closed_form():
    ks = np.linspace(0.1, 0.6, 6)
    r = sweep_board(analogsim.loads(GROWTH), "k", ks, samples=101)
    expected = 0.1 * np.exp(np.outer(ks, r.t))
    np.testing.assert_allclose(r.traces["x"], expected, rtol=1e-8)


def test_each_member_reports_its_own_overloads_at_the_crossing():
    ks = np.array([0.3, 0.5, 0.6])
    r = sweep_board(analogsim.loads(GROWTH), "k", ks)
    assert r.overloads[0] == []  # 0.1 e^{1.5} < 1
    assert [o.element for o in r.overloads[1]] == ["A1"]
    assert r.overloads[1][0].time == pytest.approx(math.log(10) / 0.5, abs=1e-6)
    # at k = 0.6 the inverter (-k x) passes 1 too, at x = 1/0.6
    assert [o.element for o in r.overloads[2]] == ["A1", "A2"]
    assert r.overloads[2][1].time == pytest.approx(math.log(1 / 0.06) / 0.6, abs=1e-6)


def test_sweep_of_an_initial_condition():
    r = sweep_board(analogsim.loads(GROWTH), "x0", [0.05, 0.1], samples=11)
    np.testing.assert_allclose(r.final["x"], np.array([0.05, 0.1]) * math.exp(2.5), rtol=1e-8)


def test_parse_sweep_and_errors():
    name, values = parse_sweep("k=0:1:5")
    assert name == "k" and values.tolist() == [0, 0.25, 0.5, 0.75, 1]
    with pytest.raises(RunError, match=r"--sweep 'k=0:1': expected NAME=START:STOP:N"):
        parse_sweep("k=0:1")
    with pytest.raises(RunError, match=r"the board has no param 'zz'"):
        sweep_board(analogsim.loads(GROWTH), "zz", [1.0])


def test_cli_sweep_json(cli, tmp_path):
    path = tmp_path / "g.board"
    path.write_text(GROWTH)
    status, out, err = cli("run", path, "--sweep", "k=0.1:0.5:3", "--json", "--quiet")
    assert status == 0, err
    data = json.loads(out)
    assert data["values"] == pytest.approx([0.1, 0.3, 0.5])
    np.testing.assert_allclose(data["final"]["x"], 0.1 * np.exp(np.array([0.1, 0.3, 0.5]) * 5), rtol=1e-8)
    assert [o["element"] for o in data["overloads"][2]] == ["A1"]
