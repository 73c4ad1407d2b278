"""The system-function set-ups (36)-(37) of the report's Figures 25-26:
their boards and problems, the frozen checks of Table 1 (`reproduce table1`)
and the time-varying runs of Figure 30 (`reproduce fig30`).

References come only from the frozen formula (30) (written out here from the
coefficients), Table 1 of the report, and the exact digital solver."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import analogsim
from analogsim.analysis.sysfun import solve_system_function
from analogsim.record.wind_model import WindModel, load_wind_coefficients
from analogsim.check import check_board as lint_board
from analogsim.verify.compare import check_board
from analogsim.problem import load_problem
from analogsim.record import REGISTRY, reproduce
from analogsim.record.sysfun_boards import frozen_run, load_sysfun_board
from analogsim.record.table1 import read_table1

from tests.support import BOARDS

HM = 0.2
BOARD = {0.1: BOARDS / "fig25_system_function_w0p1.board", 0.01: BOARDS / "fig26_system_function_w0p01.board"}
PROBLEM = {0.1: BOARDS / "system_function_w0p1.problem", 0.01: BOARDS / "system_function_w0p01.problem"}
OMEGAS = (0.1, 0.01)


def read_csv(path) -> list[dict]:
    with open(path, encoding="utf-8") as stream:
        lines = [line for line in stream if line.strip() and not line.lstrip().startswith("#")]
    return list(csv.DictReader(lines))


def board_rows() -> dict[float, tuple[float, float, float, float]]:
    """The board CSV: altitude -> (a0, a1, b0, b1)."""
    return {
        float(r["altitude_km"]): tuple(float(r[k]) for k in ("a0", "a1", "b0", "b1"))
        for r in read_csv(BOARDS / "wind_coefficients.csv")
    }


def formula30(a0: float, a1: float, b0: float, b1: float, omega: float) -> complex:
    """The frozen system function (30), written out."""
    jw = 1j * omega
    return (b0 + jw * b1) / (a0 - omega**2 + jw * a1)


@pytest.fixture(scope="module")
def table1():
    return reproduce("table1")


@pytest.fixture(scope="module")
def fig30():
    return reproduce("fig30")


# ---------------------------------------------------------------- files


def test_board_csv_is_the_usable_rows_of_the_package_data():
    usable = {r.altitude_km: (r.a0, r.a1, r.b0, r.b1) for r in load_wind_coefficients() if r.usable}
    assert board_rows() == usable  # exact: the same numbers, bit for bit
    assert sorted(usable) == [2.0, 3.0, 4.0, 5.0, 7.0, 8.0, 9.0]


@pytest.mark.parametrize("omega", OMEGAS)
def test_boards_and_problems_share_the_zero_state_start(omega):
    board = analogsim.load(BOARD[omega])
    problem = load_problem(PROBLEM[omega])
    b1_at_2 = board_rows()[2.0][3]
    params = {p.name: p for p in board.params}
    for name in ("Hr0", "Hi0", "dHr0", "dHi0"):
        assert name in params and name in problem.params
    assert problem.params["dHr0"] == b1_at_2
    assert (problem.params["Hr0"], problem.params["Hi0"], problem.params["dHi0"]) == (0, 0, 0)
    assert problem.params["omega"] == omega
    np.testing.assert_array_equal(problem.initial_state(), [0.0, b1_at_2, 0.0, 0.0])  # Hr, Hr', Hi, Hi'
    assert board.time.start == 2.0 and board.time.per_second == 1.0


@pytest.mark.parametrize("profile", ["ideal", "reac"])
@pytest.mark.parametrize("omega", OMEGAS)
def test_boards_lint_clean(omega, profile, cli):
    assert lint_board(analogsim.load(BOARD[omega]), profile=profile) == []
    assert cli("lint", "--profile", profile, BOARD[omega])[:2] == (0, "")


@pytest.mark.parametrize("profile", ["ideal", "reac"])
@pytest.mark.parametrize("omega", OMEGAS)
def test_boards_solve_their_problems(omega, profile):
    if profile == "reac":  # the REAC's limits (clip, dial), its imperfections off: they have their own budget
        from analogsim.machine.effects import NonIdeal
        from analogsim.machine.profiles import REAC

        profile = REAC.with_(nonideal=NonIdeal(clipping=True, dial=True))
    report = check_board(analogsim.load(BOARD[omega]), profile=profile)
    assert report.passed and report.worst_pct_fs < 1e-6
    assert set(report.variables) == {"Hr", "Hi", "Hr'", "Hi'", "h"}
    assert report.overloads == []


# ---------------------------------------------------------------- frozen runs


@pytest.mark.parametrize("omega", OMEGAS)
def test_frozen_beyond_the_table_end_is_formula30_at_9_km(omega):
    """h/ = 1 (20 km) lies beyond the last corner: the 9 km coefficients hold."""
    board = analogsim.load(BOARD[omega])
    run = frozen_run(board, 20.0)
    expected = formula30(*board_rows()[9.0], omega)
    assert run.steady and run.overloads == []
    assert abs(run.H - expected) < 1e-7


def test_frozen_run_through_the_run_api_and_the_command_line(cli):
    board = analogsim.load(BOARD[0.01])
    result = board.run(freeze={"h": 0.25})  # 5 km
    expected = formula30(*board_rows()[5.0], 0.01)
    assert result.final["Hr"] * 0.2 == pytest.approx(expected.real, abs=1e-7)
    assert result.final["Hi"] * 0.2 == pytest.approx(expected.imag, abs=1e-7)
    assert any("steady state" in n for n in result.notes)
    status, out, _ = cli("run", BOARD[0.01], "--freeze", "h=0.25", "--json")
    assert status == 0
    final = json.loads(out)["final_problem_units"]
    assert final["Hr"] == pytest.approx(expected.real, abs=1e-7)


def _raw_board(tmp_path, omega: float):
    """The board with every Table 1 row in its tables, the unusable ones too."""
    rows = load_wind_coefficients()
    lines = ["altitude_km,a0,a1,b0,b1"] + [
        ",".join(repr(v) for v in (r.altitude_km, r.a0, r.a1, r.b0, r.b1)) for r in rows
    ]
    (tmp_path / "wind_coefficients.csv").write_text("\n".join(lines) + "\n")
    path = tmp_path / BOARD[omega].name
    path.write_text(BOARD[omega].read_text())
    return analogsim.load(path)


def test_a_diverging_frozen_set_up_is_reported_not_run_forever(tmp_path):
    board = _raw_board(tmp_path, 0.1)
    raw6 = next(r for r in load_wind_coefficients() if r.altitude_km == 6.0)
    assert raw6.a1 < 0  # the raw 6 km row: an unstable frozen filter
    run = frozen_run(board, 6.0)
    assert not run.steady and run.H is None
    assert "diverged" in run.message
    assert run.machine_time < 1000


def test_a_frozen_run_that_has_not_settled_stops_at_max_time():
    run = frozen_run(analogsim.load(BOARD[0.1]), 9.0, max_time=100.0)
    assert not run.steady and run.H is None
    assert "no steady state after 100 s" in run.message


# ---------------------------------------------------------------- reproduce table1


def test_table1_rows_cover_the_table(table1):
    keys = {"altitude_km", "omega", "usable", "emulator_re", "emulator_im", "formula_re", "formula_im",
            "computer_re", "computer_im", "calculated_re", "calculated_im", "error_pct_hm", "overload",
            "overloads", "steady"}
    assert all(keys <= set(r) for r in table1.rows)
    got = sorted((r["altitude_km"], r["omega"]) for r in table1.rows)
    want = sorted((r["altitude_km"], r["omega"]) for r in read_table1())
    assert got == want and len(got) == 20  # 10 altitudes, 2 frequencies
    assert all(r["steady"] for r in table1.rows)  # 6 and 10 km settle on the model's coefficients
    assert {r["altitude_km"] for r in table1.rows if not r["usable"]} == {0.0, 6.0, 10.0}


def test_table1_emulator_within_1pct_of_hm_of_formula30(table1):
    model = WindModel.interim()
    coefficients = board_rows()
    for r in table1.rows:
        h, omega = r["altitude_km"], r["omega"]
        # (30) on the model at every altitude; written out from the CSV row at the usable ones
        a0, a1, b0, b1 = (float(c) for c in model.coefficients(h))
        expected = formula30(*(coefficients[h] if r["usable"] else (a0, a1, b0, b1)), omega)
        emulator = complex(r["emulator_re"], r["emulator_im"])
        assert abs(emulator - expected) / HM * 100 <= 1.0
        assert abs(emulator - expected) < 1e-6  # in fact to the steady-state tolerance
        assert r["error_pct_hm"] == pytest.approx(abs(emulator - expected) / HM * 100, abs=1e-6)


def test_table1_emulator_matches_the_reports_calculated_column(table1):
    calculated = {(r["altitude_km"], r["omega"]): complex(r["calculated_re"], r["calculated_im"]) for r in read_table1()}
    for r in table1.rows:
        if r["usable"]:
            emulator = complex(r["emulator_re"], r["emulator_im"])
            assert abs(emulator - calculated[(r["altitude_km"], r["omega"])]) / HM * 100 <= 1.0


def test_table1_2km_omega_0p1_overloads_the_hi_amplifiers(table1):
    row = next(r for r in table1.rows if r["altitude_km"] == 2.0 and r["omega"] == 0.1)
    hi = formula30(*board_rows()[2.0], 0.1).imag
    assert abs(hi) > HM  # the frozen value is beyond full scale
    assert row["overload"] is True
    assert {o["element"] for o in row["overloads"]} == {"A8", "A9"}  # -Hi and Hi
    for o in row["overloads"]:
        # at least the settled |Hi|/Hm = 1.01; the approach overshoots it slightly
        assert abs(hi) / HM - 1e-6 <= abs(o["peak"]) < 1.02
    assert any("A8" in n and "2 km" in n for n in table1.notes)
    others = [r for r in table1.rows if r["usable"] and (r["altitude_km"], r["omega"]) != (2.0, 0.1)]
    assert not any(r["overload"] for r in others)


def test_table1_plot(table1, tmp_path):
    from analogsim.record.figures import table1_figure

    path = table1_figure(table1.rows, WindModel.interim(), tmp_path)
    assert path.suffix == ".png" and path.stat().st_size > 10_000


@pytest.mark.slow
def test_table1_on_the_reac_profile():
    # the realistic machine's imperfections move Table 1 by about a percent of Hm (1.17 % at 2 km,
    # omega = 0.1, mostly the multipliers' static error: docs/machine-profiles.md), an order of
    # magnitude short of the report's 16.6 %
    rep = reproduce("table1", profile="reac")
    for r in rep.rows:
        assert r["steady"] and r["error_pct_hm"] <= 1.5
    ours = [r["error_pct_hm"] for r in rep.rows if r["error_pct_hm"] is not None]
    theirs = [abs(r["computer_error_pct_hm"]) for r in rep.rows if r["computer_error_pct_hm"] is not None]
    assert max(ours) < 0.1 * max(theirs)


# ---------------------------------------------------------------- reproduce fig30


def test_fig30_rows_within_0p1pct_fs_of_the_exact_solver(fig30):
    assert sorted((r["omega"], r["start"]) for r in fig30.rows) == sorted(
        (w, s) for w in OMEGAS for s in ("frozen", "zero")
    )
    for r in fig30.rows:
        assert r["max_error_pct_fs"] <= 0.1
        assert "overloads" in r and isinstance(r["overload"], bool)


def test_fig30_unreachable_frozen_ic_is_clamped_and_said(fig30):
    hf2 = formula30(*board_rows()[2.0], 0.1)
    assert hf2.imag / HM < -1  # -1.01 machine units: beyond what a pot can set
    row = next(r for r in fig30.rows if r["omega"] == 0.1 and r["start"] == "frozen")
    assert row["ic_clamped"] is True
    assert row["Hi0"] == -HM and row["Hr0"] == pytest.approx(hf2.real, abs=1e-12)
    assert "clamped" in row["note"] and "same clamped" in row["note"]
    assert any("clamped" in n and "exact solution" in n for n in fig30.notes)
    assert not any(r["ic_clamped"] for r in fig30.rows if r is not row)


@pytest.mark.parametrize("omega, start", [(0.1, "frozen"), (0.01, "frozen"), (0.1, "zero")])
def test_fig30_runs_against_the_exact_solver_here(omega, start):
    """The board run from the start fig30 uses, compared here with the exact solver."""
    coefficients = board_rows()[2.0]
    if start == "frozen":
        hf2 = formula30(*coefficients, omega)
        ics = {"Hr0": hf2.real, "Hi0": max(hf2.imag, -HM), "dHr0": 0.0, "dHi0": 0.0}
    else:
        ics = {"Hr0": 0.0, "Hi0": 0.0, "dHr0": coefficients[3], "dHi0": 0.0}
    result = analogsim.load(BOARD[omega]).run(params=ics, samples=721)
    h = np.clip(result.problem_t, 2.0, 20.0)
    assert h[0] == 2.0 and h[-1] == pytest.approx(20.0)
    exact = solve_system_function(
        WindModel.interim(), omega, 2.0, 20.0, init=(ics["Hr0"], ics["Hi0"], ics["dHr0"], ics["dHi0"]), h_eval=h
    )
    got = result.problem_traces()
    for channel, reference, fs in (("Hr", exact.Hr, 0.2), ("Hi", exact.Hi, 0.2), ("dHr", exact.dHr, 0.05), ("dHi", exact.dHi, 0.05)):
        assert np.max(np.abs(got[channel] - reference)) / fs * 100 <= 0.1


def test_fig30_plots(tmp_path):
    rep = reproduce("fig30", plot_dir=tmp_path)
    assert sorted(p.rsplit("/", 1)[-1] for p in rep.plots) == ["fig30_w0p01.png", "fig30_w0p1.png"]
    assert all((tmp_path / p.rsplit("/", 1)[-1]).stat().st_size > 10_000 for p in rep.plots)


def test_fig27_traces_settle_on_the_frozen_values(tmp_path, table1):
    from analogsim.record.table1 import fig27_figures

    rows = [r for r in table1.rows if r["altitude_km"] in (2.0, 5.0)]
    boards = {omega: load_sysfun_board(omega) for omega in (0.1, 0.01)}
    paths = fig27_figures(boards, rows, tmp_path)
    assert [p.name for p in paths] == ["fig27_w0p1.png", "fig27_w0p01.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_table1_plot_writes_figure_27(tmp_path):
    rep = reproduce("table1", plot_dir=tmp_path)
    assert sorted(p.rsplit("/", 1)[-1] for p in rep.plots) == ["fig27_w0p01.png", "fig27_w0p1.png", "table1.png"]


def test_reproduce_list_names_table1_and_fig30(cli):
    assert {"table1", "fig30"} <= set(REGISTRY)
    status, out, _ = cli("reproduce", "list")
    assert status == 0 and "table1" in out and "fig30" in out


def test_reproduce_fig30_json(cli):
    status, out, _ = cli("reproduce", "fig30", "--json")
    assert status == 0
    data = json.loads(out)
    assert data["name"] == "fig30" and len(data["rows"]) == 4
    assert all(math.isfinite(r["max_error_pct_fs"]) for r in data["rows"])


def test_table1_text_fits_100_columns_and_the_json_keeps_every_key(table1):
    text = table1.to_text()
    assert max(len(line) for line in text.splitlines()) <= 100
    # every short value of every row is in a value table, under its own column name
    for key in ("emulator_re", "computer_error_pct_hm", "machine_time_s", "overload"):
        assert any(key in line.split() for line in text.splitlines() if line.startswith("altitude_km"))
    # the lamps of the 0 and 2 km rows at omega = 0.1, as in their rows' overloads
    lit = [o for o in table1.rows[1]["overloads"]]
    assert lit and f"altitude_km 2, omega 0.1: overloads: {lit[0]['element']} {lit[0]['peak']:+.4g} at {lit[0]['time_s']:.4g} s" in text
    d = table1.to_dict()
    assert set(d) >= {"name", "title", "rows", "notes", "plots", "summary"}
    assert list(d["rows"][0]) == [
        "altitude_km", "omega", "usable", "emulator_re", "emulator_im", "formula_re", "formula_im", "calculated_re",
        "calculated_im", "computer_re", "computer_im", "error_pct_hm", "error_vs_calculated_pct_hm",
        "computer_error_pct_hm", "steady", "machine_time_s", "overload", "overloads", "note",
    ]
