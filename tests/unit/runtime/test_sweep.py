"""Batched sweeps: one solve for many values of a param, each member against its closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.errors import RunError
from analogsim.runtime.sweep import parse_sweep, sweep_board

from tests.support import ROOT, board_text, run_json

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
    assert r.overloads_of(0) == []  # 0.1 e^{1.5} < 1
    assert [o.element for o in r.overloads_of(1)] == ["A1"]
    assert r.overloads_of(1)[0].time == pytest.approx(math.log(10) / 0.5, abs=1e-6)
    # at k = 0.6 the inverter (-k x) passes 1 too, at x = 1/0.6
    assert [o.element for o in r.overloads_of(2)] == ["A1", "A2"]
    assert r.overloads_of(2)[1].time == pytest.approx(math.log(1 / 0.06) / 0.6, abs=1e-6)


def test_sweep_of_an_initial_condition():
    r = sweep_board(analogsim.loads(GROWTH), "x0", [0.05, 0.1], samples=11)
    np.testing.assert_allclose(r.final["x"], np.array([0.05, 0.1]) * math.exp(2.5), rtol=1e-8)


def test_parse_sweep_and_errors():
    name, values = parse_sweep("k=0:1:5")
    assert name == "k" and values.tolist() == [0, 0.25, 0.5, 0.75, 1]
    with pytest.raises(RunError, match=r"--sweep 'k=0:1': expected NAME=START:STOP:N"):
        parse_sweep("k=0:1")
    with pytest.raises(RunError, match=r"the board has no param or net 'zz'"):
        sweep_board(analogsim.loads(GROWTH), "zz", [1.0])
    for bad in ([], [0.1, float("nan")], [[0.1, 0.2]]):
        with pytest.raises(RunError, match=r"sweep of k: expected a list of one or more finite values"):
            sweep_board(analogsim.loads(GROWTH), "k", bad)


def test_cli_sweep_json(cli, tmp_path):
    data, _ = run_json(cli, tmp_path, GROWTH, "--sweep", "k=0.1:0.5:3")
    assert data["values"] == pytest.approx([0.1, 0.3, 0.5])
    np.testing.assert_allclose(data["final"]["x"], 0.1 * np.exp(np.array([0.1, 0.3, 0.5]) * 5), rtol=1e-8)
    assert [o["element"] for o in data["overloads"][2]] == ["A1"]


def test_a_swept_time_base_gives_each_member_its_own_corners():
    # h = rate·t passes the table's corner at h = 0.5, i.e. at t = 0.5/rate: a different instant per member;
    # y = -∫ f(h) dt with f = 2h up to the corner, 1 beyond it: closed form below
    board = analogsim.loads(board_text(
        "param rate = 0.25",
        "operate 4",
        "table f",
        "0 0",
        "0.5 1",
        "1 1",
        "end",
        "R1 ref r value=-1",
        "P1 pot hr r k=rate",
        "A1 int h hr ic=0",
        "F1 fgen fh h table=f",
        "A2 int y fh ic=0",
        "channel y y",
    ))
    rates = np.array([0.15, 0.2, 0.25])
    compiled = compile_board(board, sweep={"rate": rates})
    x0 = np.zeros((compiled.n_states, rates.size))
    assert compiled.segment_times(0.0, x0, 4.0) == pytest.approx(sorted(0.5 / rates), abs=1e-12)
    r = sweep_board(board, "rate", rates)
    for j, rate in enumerate(rates):
        tc = 0.5 / rate  # y = -rate t² up to tc, then y(tc) - (t - tc)
        expected = -rate * tc**2 - (4.0 - tc) if tc < 4 else -rate * 16.0
        assert r.final["y"][j] == pytest.approx(expected, abs=1e-9)


def test_a_sweep_of_a_frozen_altitude_settles_on_the_frozen_system_function():
    # Table 1 in one batch: the fig25 board's time base h held at each usable altitude (h = km / 20);
    # at rest Hr + j Hi is the frozen system function (30) of that altitude's coefficients (closed form)
    import csv

    rows = {}
    with open(ROOT / "patchboards" / "wind_coefficients.csv", encoding="utf-8") as stream:
        for r in csv.DictReader(line for line in stream if line.strip() and not line.startswith("#")):
            rows[float(r["altitude_km"])] = tuple(float(r[k]) for k in ("a0", "a1", "b0", "b1"))
    altitudes = np.array(sorted(rows))
    board = analogsim.load(ROOT / "patchboards" / "fig25_system_function_w0p1.board")
    r = sweep_board(board, "h", altitudes / 20, until=4000.0, samples=101)
    for j, km in enumerate(altitudes):
        a0, a1, b0, b1 = rows[km]
        expected = (b0 + 0.1j * b1) / (a0 - 0.01 + 0.1j * a1)
        got = 0.2 * (r.final["Hr"][j] + 1j * r.final["Hi"][j])  # channel scales: Hm = 0.2
        assert abs(got - expected) < 1e-6 * 0.2, km
    # the record's one overload of the set-up: at 2 km the amplifiers of Hr' and Hi' pass full scale
    assert sorted(o.element for o in r.overloads_of(0)) == ["A8", "A9"]
    assert not any(r.overloads_of(j) for j in range(1, r.members))
