"""Linear folding of the batch right-hand side (analogsim.compile.fold): the same rates
as the element-by-element code, member by member, on every shipped board and
on random linear ones; fewer operations; never on a clipping machine."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.netlist import load_board

from tests.support import ROOT
from tests.fuzz.test_property import random_board

BOARDS = sorted((ROOT / "patchboards").glob("*.board"))


def _agree(board, members=3, seed=0):
    batch = compile_board(board, ensemble=members)
    rng = np.random.default_rng(seed)
    n = batch.n_states
    x = rng.uniform(-0.9, 0.9, (n, members))
    for k in batch.batch.shared:  # states every member shares start (and stay) equal
        name = batch.net_names[k]
        for i, el in enumerate(batch.state_elements):
            if el.output == name:
                x[i] = x[i, 0]
    t = 0.37 * (batch.board.operate.value(batch.params) if batch.board.operate else 1.0)
    d = batch.rhs_batch(t, x.reshape(-1)).reshape(n, members)
    noisy = any(el.kind == "noise" for el in board.elements)
    for j in range(1 if noisy else members):  # (with noise, member 0 is the single run's record)
        want = batch.rhs(t, x[:, j])
        np.testing.assert_allclose(d[:, j], want, rtol=1e-12, atol=1e-13 * max(1.0, float(np.max(np.abs(want)))))
    return batch


@pytest.mark.parametrize("path", BOARDS, ids=[p.stem for p in BOARDS])
def test_the_batch_rates_are_the_boards_rates_on_every_shipped_board(path):
    _agree(load_board(path))


@pytest.mark.parametrize("seed", range(40))
def test_the_batch_rates_are_the_boards_rates_on_random_linear_boards(seed):
    text, _ = random_board(seed)
    _agree(analogsim.loads(text), seed=seed)


def test_folding_multiplies_the_coefficients_out():
    board = load_board(ROOT / "patchboards" / "sysfun_sweep.board")
    omegas = np.logspace(-3, 0, 5)
    compiled = compile_board(board, sweep={"omega": omegas})
    rhs = compiled.batch.source[compiled.batch.source.index("def _rhs_batch"):]
    rhs = rhs[: rhs.index("\n\n")]
    assert "_lc" in rhs  # the swept pots' coefficients, multiplied into arrays
    assert rhs.count("\n") < compiled.source[compiled.source.index("def _rhs("):].split("\n\n")[0].count("\n")
    for j, w in enumerate(omegas):
        one = compile_board(board, params={"omega": w})
        x = np.linspace(-0.5, 0.5, 5 * len(omegas)).reshape(5, -1)
        x[0] = 0.3  # the time base: shared
        d = compiled.rhs_batch(7.0, x.reshape(-1)).reshape(5, -1)
        np.testing.assert_allclose(d[:, j], one.rhs(7.0, x[:, j]), rtol=1e-13, atol=1e-15)


def test_a_clipping_machine_is_not_folded():
    board = load_board(ROOT / "patchboards" / "harmonic_oscillator.board")
    compiled = compile_board(board, profile="reac", ensemble=2)
    assert "_lc" not in compiled.batch.source and "_clip" in compiled.batch.source


@pytest.mark.parametrize("path", BOARDS, ids=[p.stem for p in BOARDS])
def test_the_folded_one_state_rates_are_the_element_by_element_ones(path):
    compiled = compile_board(load_board(path))  # its rhs_batch: element by element, one column a state
    x = np.random.default_rng(1).uniform(-0.9, 0.9, (compiled.n_states, 4))
    t = 0.41 * (compiled.board.operate.value(compiled.params) if compiled.board.operate else 1.0)
    d = compiled.rhs_batch(t, x.reshape(-1)).reshape(compiled.n_states, 4)
    for j in range(4):
        want = d[:, j]
        np.testing.assert_allclose(compiled.rhs(t, x[:, j]), want, rtol=1e-12, atol=1e-13 * max(1.0, float(np.max(np.abs(want)))))
