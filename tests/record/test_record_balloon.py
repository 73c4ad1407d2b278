"""The balloon-borne platform on the emulated REAC: the coupled and modal
boards against the eigen-solution and closed forms computed here from Table I."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg

import analogsim
from analogsim.verify.compare import check_board
from analogsim.problem import load_problem
from analogsim.record import balloon
from analogsim.io.resources import data_path

from tests.support import BOARDS

# Table I in SI, typed in here (exact conversions, standard gravity)
FT, LBM, G = 0.3048, 0.45359237, 9.80665
L1, L2, M1, M2 = 75 * FT, 15 * FT, 135 * LBM, 375 * LBM
MASS = np.array([[(M1 + M2) * L1**2, M2 * L1 * L2], [M2 * L1 * L2, M2 * L2**2]])
STIFF = np.diag([(M1 + M2) * G * L1, M2 * G * L2])
FORCE = -np.array([(M1 + M2) * L1, M2 * L2])
OMEGA2, U = scipy.linalg.eigh(STIFF, MASS)
OMEGA = np.sqrt(OMEGA2)
PERIODS = 2 * np.pi / OMEGA
SHAPES = U[1] / U[0]

RAMP_BOARDS = {"coupled": "balloon_coupled_ramp.board", "modal": "balloon_modal_ramp.board"}
GUST_BOARDS = {
    ("coupled", 1): "balloon_coupled.board",
    ("coupled", 2): "balloon_coupled_seg2.board",
    ("modal", 1): "balloon_modal.board",
    ("modal", 2): "balloon_modal_seg2.board",
}
ALL_BOARDS = sorted([*RAMP_BOARDS.values(), *GUST_BOARDS.values()])


def line_closed_form(c0, c1, t):
    """q (deg, shape (2, n)) for x'' = c0 + c1 t from rest: each mode
    eta'' + w^2 eta = N (c0 + c1 t), N = U'P, then q = U eta."""
    t = np.asarray(t, dtype=float)
    N = U.T @ FORCE
    w = OMEGA[:, None]
    eta = N[:, None] * (c0 * (1 - np.cos(w * t)) + c1 * (t - np.sin(w * t) / w)) / w**2
    return np.degrees(U @ eta)


def test_reference_is_table_one():
    # the eigen-solution this file checks against: 10.306 s and 2.055 s (Tables II-III within 0.3 %)
    assert PERIODS == pytest.approx([10.306, 2.0546], abs=1e-3)
    assert SHAPES == pytest.approx([1.048, -6.488], abs=1e-3)
    assert PERIODS == pytest.approx([10.303, 2.051], rel=3e-3)


def test_gust_csv_beside_the_boards_is_the_package_data():
    assert (BOARDS / "balloon_gust.csv").read_bytes() == data_path("balloon_gust.csv").read_bytes()


@pytest.mark.parametrize("name", ALL_BOARDS)
def test_boards_lint_clean_on_ideal(cli, name):
    assert cli("lint", BOARDS / name) == (0, "", "")


@pytest.mark.parametrize("name", ALL_BOARDS)
def test_boards_fit_the_reac_but_for_the_gust_record(name):
    diags = analogsim.load(BOARDS / name).lint(profile="reac")
    dial = [d for d in diags if d.severity == "warning" and "finer than the reac dial" in d.message]
    table = [d for d in diags if "segments; reac function generators have 10" in d.message]
    # gains 1 and 10, six inputs, element counts, IC and table ranges: nothing else to report
    assert sorted(map(str, diags)) == sorted(map(str, dial + table))
    if name in RAMP_BOARDS.values():
        assert table == [] and len(dial) >= 5
    else:  # the 2001 segments of the gust record: beyond a diode function generator
        assert len(table) == 1


def test_modal_problem_eigen_solution_is_table_ones():
    p = load_problem(BOARDS / "balloon_modal.problem").params
    assert [p["lam1"], p["lam2"]] == pytest.approx(OMEGA2, rel=1e-12)
    assert [p["s1"], p["s2"]] == pytest.approx(SHAPES, rel=1e-12)
    # b_i = U_1i (U'P)_i: mode i's share of theta1'' per unit support acceleration
    assert [p["b1"], p["b2"]] == pytest.approx(U[0] * (U.T @ FORCE), rel=1e-12)


@pytest.mark.parametrize("kind", balloon.KINDS)
@pytest.mark.parametrize("mode", (0, 1))
def test_free_oscillation_period_and_shape(kind, mode):
    run = balloon.free_oscillation(kind, mode)
    assert run.crossings >= 38  # many cycles: 19 slow periods, 97 fast ones
    assert abs(run.period / PERIODS[mode] - 1) <= 0.003
    assert abs(run.ratio / SHAPES[mode] - 1) <= 0.01
    assert run.overloads == []
    # and much closer than the acceptance on the ideal profile
    assert run.period == pytest.approx(PERIODS[mode], rel=1e-6)
    assert run.ratio == pytest.approx(SHAPES[mode], rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("kind", balloon.KINDS)
def test_free_oscillation_on_the_reac_profile(kind):
    for mode in (0, 1):
        run = balloon.free_oscillation(kind, mode, profile="reac")
        assert abs(run.period / PERIODS[mode] - 1) <= 0.003
        assert abs(run.ratio / SHAPES[mode] - 1) <= 0.01


@pytest.mark.parametrize("kind", balloon.KINDS)
def test_released_in_the_shape_computed_here_the_angles_stay_in_proportion(kind):
    # IC from this file's eigen-solution, measured with plain numpy: one mode only
    board = analogsim.load(BOARDS / RAMP_BOARDS[kind])
    r = board.run(params={"c0": 0, "c1": 0, "theta1_0": 1.0, "theta2_0": SHAPES[1], "T": 50}, samples=5001)
    q = r.problem_traces()
    np.testing.assert_allclose(q["theta1"], np.cos(OMEGA[1] * r.t), atol=1e-6)
    np.testing.assert_allclose(q["theta2"], SHAPES[1] * np.cos(OMEGA[1] * r.t), atol=1e-6)


@pytest.mark.parametrize("profile", ("ideal", pytest.param("reac", marks=pytest.mark.slow)))
@pytest.mark.parametrize("kind", balloon.KINDS)
def test_appendix2_line_against_the_closed_form(kind, profile):
    c0, c1, seconds = -0.04, 0.0002, 200.0
    board = analogsim.load(BOARDS / RAMP_BOARDS[kind])
    r = board.run(profile=profile, params={"c0": c0, "c1": c1, "T": seconds}, samples=4001)
    assert r.problem_t[-1] == pytest.approx(seconds)
    q = r.problem_traces()
    closed = line_closed_form(c0, c1, r.problem_t)
    assert np.max(np.abs(closed)) == pytest.approx(0.4615, abs=1e-3)  # the line tilts the platform about 0.46 deg
    # the emulator within 0.1 % of full scale; the REAC model, whose finite amplifier
    # gain damps the slow mode by a few per cent over the 19 cycles, within 0.5 %
    bound = 0.1 if profile == "ideal" else 0.5
    for i, ch in enumerate(("theta1", "theta2")):
        fs = abs(balloon.channel_scale(board, ch))
        assert np.max(np.abs(q[ch] - closed[i])) / fs * 100 <= bound
    if profile == "ideal":
        for i, ch in enumerate(("theta1", "theta2")):
            np.testing.assert_allclose(q[ch], closed[i], atol=1e-7)
    assert r.overloads == []


@pytest.mark.parametrize("kind", balloon.KINDS)
def test_appendix2_run_reports_the_errors(kind):
    run = balloon.appendix2_run(kind)
    closed = line_closed_form(*balloon.APPENDIX2_LINE[:2], run["t"])
    np.testing.assert_allclose(run["closed"], closed, atol=1e-10)
    assert max(run["error_pct_fs"].values()) <= 0.1
    if kind == "modal":
        # mode 1's share of theta1, U11 eta1
        assert run["xi1"] == pytest.approx(run["xi1_closed"], abs=1e-8)


@pytest.mark.parametrize("name", sorted(RAMP_BOARDS.values()))
def test_check_passes_on_the_line_and_the_free_modes(name):
    board = analogsim.load(BOARDS / name)
    assert check_board(board).passed
    free = {"c0": 0.0, "c1": 0.0, "theta1_0": 1.0, "theta2_0": float(SHAPES[1])}
    report = check_board(board, params=free)
    assert report.passed and report.worst_pct_fs < 1e-4 and not report.overloads


def test_gust_segment_one_on_the_coupled_board():
    run = balloon.gust_run("coupled", 1)
    assert max(run["error_pct_fs"].values()) <= 0.1
    # the exact peaks of the shipped record (docs/balloon.md): 3.419 and 3.586 deg
    assert run["peaks_samples"]["emulator"] == pytest.approx([3.419, 3.586], abs=1e-3)
    assert run["peaks_samples"]["trapezoid"] == pytest.approx([3.446, 3.615], abs=1e-3)
    assert run["overloads"] == []


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(GUST_BOARDS), ids=lambda k: f"{k[0]}-{k[1]}")
def test_gust_boards_pass_check(key):
    report = check_board(analogsim.load(BOARDS / GUST_BOARDS[key]))
    assert report.passed and not report.overloads
    run = balloon.gust_run(*key)
    assert max(run["error_pct_fs"].values()) <= 0.1
    assert run["peaks_samples"]["emulator"] == pytest.approx(run["peaks_samples"]["exact"], abs=1e-4)


def test_reproduce_balloon_json_and_plots(cli, tmp_path):
    status, out, err = cli("reproduce", "balloon", "--json", "--plot", tmp_path)
    assert status == 0, err
    data = json.loads(out)
    assert data["periods_s"] == pytest.approx(PERIODS, rel=3e-3)
    assert data["mode_ratio"] == pytest.approx(SHAPES, rel=1e-2)
    for kind in balloon.KINDS:
        assert data["emulator"][kind]["periods_s"] == pytest.approx(PERIODS, rel=3e-3)
        assert max(data["emulator"][kind]["appendix2_error_pct_fs"].values()) <= 0.1
    assert data["report"]["periods_s"] == [10.303, 2.051]
    sections = {r["section"] for r in data["rows"]}
    assert sections == {"modes", "appendix2", "gust"}
    keys = set(data["rows"][0])
    assert all(set(r) == keys for r in data["rows"])
    assert all(r["passed"] for r in data["rows"])
    assert len(data["plots"]) == 4
    for p in data["plots"]:
        assert p.endswith(".png") and (tmp_path / p.split("/")[-1]).stat().st_size > 10_000


def test_reproduce_balloon_is_listed(cli):
    status, out, _ = cli("reproduce", "list")
    assert status == 0 and "balloon" in out
