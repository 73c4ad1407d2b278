"""The peer benchmarks (benchmarks/peers.py): each runs at one repeat when its
package is installed, and its correctness guard holds; speed is not asserted."""

from __future__ import annotations

import dataclasses
import importlib.util
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import analogsim

from tests.support import BOARDS, ROOT


@pytest.fixture(scope="module")
def peers():
    spec = importlib.util.spec_from_file_location("bench_peers", ROOT / "benchmarks" / "peers.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(spec.name, None)


def test_fig25_blocks_one_per_element(peers):
    board = analogsim.load(BOARDS / "fig25_system_function_w0p1.board")
    blocks = peers.blocks_of(board)
    assert [b.designator for b in blocks] == [el.designator for el in board.elements]
    by = {b.designator: b for b in blocks}
    assert by["R1"].value == -1.0
    assert by["P10"].value == pytest.approx(0.1)
    assert by["A1"].value == pytest.approx(2 / 20)  # ic=h0/20
    assert by["A3"].value == pytest.approx(0.003912515100054776 / 0.05)  # ic=dHr0/0.05
    # the flat extension holds the table's end values, as a diode function generator does
    table = board.table("a0bar")
    f1 = by["F1"]
    assert np.interp(5.0, f1.xs, f1.ys) == table.y[-1]
    assert np.interp(-5.0, f1.xs, f1.ys) == table.y[0]
    assert np.interp(0.3, f1.xs, f1.ys) == pytest.approx(np.interp(0.3, table.x, table.y))


def test_bdsim_fig25(peers):
    pytest.importorskip("bdsim")
    r = peers.bdsim_fig25(repeats=1)
    assert r["max_diff"] < peers.GUARD
    assert r["samples"] == 2001
    assert r["blocks"] == 33  # the board's 33 elements, block for block
    assert r["bdsim_s"] > 0 and r["analogsim_s"] > 0
    assert r["speedup_vs_bdsim"] == pytest.approx(r["bdsim_s"] / r["analogsim_s"])


def test_pathsim_fig25(peers):
    pytest.importorskip("pathsim")
    r = peers.pathsim_fig25(repeats=1)
    assert r["max_diff"] < peers.GUARD
    assert r["blocks"] == 33 + 5 + 1  # + a gain of -1 before each of the 5 integrators, + the scope
    assert r["steps"] > 10
    assert r["speedup_vs_pathsim"] == pytest.approx(r["pathsim_s"] / r["analogsim_s"])


def test_lucipy_lorenz(peers):
    pytest.importorskip("lucipy")
    r = peers.lucipy_lorenz(repeats=1)
    assert r["max_diff"] < peers.GUARD
    assert r["compared_until"] >= 0.5 * r["run_until"]
    assert r["speedup_vs_lucipy"] == pytest.approx(r["lucipy_s"] / r["analogsim_s"])


def test_guard_stops_a_wrong_diagram(peers, monkeypatch):
    pytest.importorskip("pathsim")
    right = peers.blocks_of

    def wrong(board):  # P10 (0.1 b1) patched at 0.11
        return [b if b.designator != "P10" else dataclasses.replace(b, value=0.11) for b in right(board)]

    monkeypatch.setattr(peers, "blocks_of", wrong)
    with pytest.raises(peers.PeerMismatch, match="PathSim fig25: .* not timed"):
        peers.pathsim_fig25(repeats=1)


def test_missing_peer_gives_none(peers, monkeypatch):
    for name in ("bdsim", "pathsim", "lucipy"):
        monkeypatch.setitem(sys.modules, name, None)  # import raises ImportError
    assert peers.bdsim_fig25(repeats=1) is None
    assert peers.pathsim_fig25(repeats=1) is None
    assert peers.lucipy_lorenz(repeats=1) is None


def test_lorenz_board_is_the_lorenz_system():
    """The board's channels in problem units against the unscaled Lorenz equations
    (sigma = 10, rho = 28, beta = 2.666; x(0) = -5), solved tightly on their own."""
    board = analogsim.load(ROOT / "benchmarks" / "lorenz_lucidac.board")
    assert not board.lint()
    r = board.run(until=50.0, samples=501)
    assert not r.overloads
    t = r.problem_t
    assert t[-1] == pytest.approx(5.0)

    def lorenz(_, s):
        x, y, z = s
        return [10.0 * (y - x), x * (28.0 - z) - y, x * y - 2.666 * z]

    exact = solve_ivp(lorenz, (0.0, 5.0), [-5.0, 0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12)
    traces = r.problem_traces()
    for i, name in enumerate("xyz"):
        assert np.max(np.abs(traces[name] - exact.y[i])) < 1e-6
    assert np.max(exact.y[2]) > 40  # the run reaches the attractor's wings
