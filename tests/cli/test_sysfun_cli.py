"""`analogsim sysfun`: boards that compute a problem's system function, checked
against their (26)-problem and against the hand-wired Figure 25/26 boards."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from analogsim.netlist import load_board
from analogsim.problem import load_problem

from tests.support import BOARDS

WIND = BOARDS / "wind_shaping_filter.problem"
HAND_WIRED = {0.1: "fig25_system_function_w0p1.board", 0.01: "fig26_system_function_w0p01.board"}
PAIRS = (("Hr", "Hr"), ("Hi", "Hi"), ("Hr_d1", "dHr"), ("Hi_d1", "dHi"))


@pytest.fixture
def folder(tmp_path):
    for name in ("wind_shaping_filter.problem", "wind_coefficients.csv", "euler_equation.problem"):
        shutil.copy(BOARDS / name, tmp_path / name)
    return tmp_path


@pytest.mark.parametrize("omega", [0.1, 0.01])
def test_wind_boards_check_and_match_the_hand_wired_ones(cli, folder, omega):
    board = folder / f"wind_{omega}.board"
    status, out, err = cli("sysfun", folder / "wind_shaping_filter.problem", "--omega", omega, "-o", board)
    assert status == 0, err
    assert f"wrote {board.with_suffix('.problem')}" in out and "zero start" in out
    assert "maximum of H (both parts) estimated" in err
    status, out, _ = cli("check", board)
    assert status == 0 and "PASSED" in out, out
    hand_path = BOARDS / HAND_WIRED[omega]
    if not hand_path.exists():
        pytest.skip(f"{HAND_WIRED[omega]} is not in patchboards/ yet: nothing to compare with")
    mine = load_board(board).run(samples=1801)
    hand = load_board(hand_path).run(samples=1801)  # its default params: the zero-state start from 2 km
    assert not mine.overloads and not hand.overloads
    np.testing.assert_allclose([mine.problem_t[0], mine.problem_t[-1]], [hand.problem_t[0], hand.problem_t[-1]])
    ours, theirs = mine.problem_traces(), hand.problem_traces()
    for a, b in PAIRS:
        fs = abs(hand.scales[b])
        diff = np.abs(theirs[b] - np.interp(hand.problem_t, mine.problem_t, ours[a]))
        assert diff.max() <= 1e-3 * fs, f"{a} vs {b}: {diff.max() / fs * 100:.3g}% FS"


def test_the_problem_it_writes_is_28_29_with_the_chosen_maxima(cli, folder):
    board = folder / "w.board"
    status, _, err = cli("sysfun", folder / "wind_shaping_filter.problem", "--omega", "0.1", "-o", board,
                         "--max", "H=0.2", "--max", "H'=0.05", "--max", "H''=0.01")
    assert status == 0, err
    assert "estimated" not in err
    written = load_problem(board.with_suffix(".problem"))
    hand = load_problem(BOARDS / "system_function_w0p1.problem")
    assert dict(written.variables["Hr"].maxima) == dict(hand.variables["Hr"].maxima) == {0: 0.2, 1: 0.05, 2: 0.01}
    rng = np.random.default_rng(1)
    h, y = rng.uniform(2, 20, 20), rng.uniform(-0.2, 0.2, (4, 20))
    np.testing.assert_allclose(written.rhs(h, y), hand.rhs(h, y), rtol=1e-13, atol=1e-17)
    assert load_board(board).problem == "w.problem"


def test_frozen_start_and_a_frozen_run_settle_on_30(cli, folder):
    board = folder / "wf.board"
    assert cli("sysfun", folder / "wind_shaping_filter.problem", "--omega", "0.1", "-o", board, "--start", "frozen")[0] == 0
    written = load_problem(board.with_suffix(".problem"))
    # H(2 km) = H_f(2 km) of Table 1 at 0.1 rad/km: 0.137 - 0.202j
    assert written.initial_state() == pytest.approx([0.137, 0.0, -0.202, 0.0], abs=1e-12)
    # frozen at 5 km the board settles on Table 1's 0.062 - 0.0023j
    result = load_board(board).run(freeze={"h": 5.0 / 20.0})
    traces = result.problem_traces()
    assert complex(traces["Hr"][-1], traces["Hi"][-1]) == pytest.approx(0.062 - 0.0023j, abs=2e-7)


def test_euler_board_from_the_closed_form_start(cli, folder):
    board = folder / "e.board"
    status, out, err = cli("sysfun", folder / "euler_equation.problem", "--omega", "2", "--input", "X", "-o", board,
                           "--init", "Hr=1/(a*omega**2)", "--init", "Hi=-1/omega")
    assert status == 0, err
    assert "function alpha0(t) = 1 / (a + t)" in board.with_suffix(".problem").read_text()
    assert cli("check", board)[0] == 0
    result = load_board(board).run(samples=1001)
    H = result.problem_traces()["Hr"] + 1j * result.problem_traces()["Hi"]
    t = result.problem_t
    closed = 1 / ((1 + t) * 4.0) - 0.5j  # (24), a = 1, omega = 2
    assert np.max(np.abs(H - closed) / np.abs(closed)) < 5e-3


@pytest.mark.parametrize(
    "args, match",
    [
        (["--omega", "1", "-o", "x.txt"], "a board file ends in .board"),
        (["--omega", "1", "-o", "wind_shaping_filter.board"], "would overwrite the source problem"),
        (["--omega", "1", "-o", "b.board", "--max", "Q=1"], r"--max Q=1: expected H, H', H''"),
        (["--omega", "1", "-o", "b.board", "--max", "H=-1"], "the maximum of H must be a positive number"),
        (["--omega", "1", "-o", "b.board", "--max", "H'''=1"], "a maximum for derivative 3 of H: expected derivatives 0 to 2"),
        (["--omega", "1", "-o", "b.board", "--init", "Hq=1"], "init Hq: expected one of Hr, Hr', Hi, Hi'"),
        (["--omega", "1", "-o", "b.board", "--init", "Hr=zz"], r"--init Hr=zz: unknown name 'zz'"),
        (["--omega", "1", "-o", "b.board", "--init", "Hr"], "--init 'Hr': expected NAME=VALUE"),
        (["--omega", "1", "-o", "b.board", "--input", "nothing"], "no variable, table or function 'nothing'"),
    ],
)
def test_bad_options_are_one_line_errors(cli, folder, monkeypatch, args, match):
    import re

    monkeypatch.chdir(folder)
    status, out, err = cli("sysfun", "wind_shaping_filter.problem", *args)
    assert status == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and re.search(match, err), err


def test_sources_the_set_up_cannot_be_built_from_name_their_line(cli, tmp_path):
    bad = tmp_path / "bad.problem"
    bad.write_text("independent t from=0 to=5\nvar y\nvar x\neq y'' = -y' - y*y + x\neq x' = -x\n")
    status, _, err = cli("sysfun", bad, "--omega", "1", "-o", tmp_path / "b.board")
    assert status == 2 and err.startswith(f"{bad}:4:") and "not linear" in err
    high = tmp_path / "o5.problem"
    high.write_text("independent t from=0 to=5\nvar y\nvar x\neq y''''' = -y'''' - y''' - y'' - y' - y + x\neq x' = -x\n")
    status, _, err = cli("sysfun", high, "--omega", "1", "-o", tmp_path / "b.board")
    assert status == 2 and err.startswith(f"{high}:4:") and "orders up to 4" in err
    assert not (tmp_path / "b.board").exists()
