"""`reproduce euler` and `reproduce wind-sysfun`, the hand-wired Euler board, and
the system-function pictures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analogsim.netlist import load_board

from tests.support import BOARDS


def closed_24(omega, t, a=1.0):
    """(24): 1/((a + t) ω²) - j/ω."""
    return 1.0 / ((a + np.asarray(t)) * omega**2) - 1j / omega


@pytest.fixture(scope="module")
def euler_json():
    from analogsim.cli import main
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["reproduce", "euler", "--json"]) == 0
    return json.loads(out.getvalue())


def test_reproduce_euler_is_within_half_a_percent_of_24(euler_json):
    rows = euler_json["rows"]
    grid = {(r["omega"], r["t"]) for r in rows if r["board"].startswith("sysfun")}
    assert grid == {(w, t) for w in (0.1, 1.0, 10.0) for t in (0.0, 1.0, 2.0, 5.0, 10.0)}
    for r in rows:
        want = closed_24(r["omega"], r["t"])
        got = complex(r["emulator_re"], r["emulator_im"])
        assert abs(got - want) <= 5e-3 * abs(want), r
    assert {r["board"] for r in rows} == {"sysfun euler_equation.problem", "euler_system_function.board"}
    assert euler_json["passed"] is True and euler_json["worst_error_pct_abs_h"] < 0.5


def test_a_start_off_the_closed_form_decays_like_one_over_a_plus_t(euler_json):
    rows = euler_json["off_closed_form"]
    # started at rest, the homogeneous part is -a H24(0) e^{-jωt}/(a + t): (a + t)|error| = a|H24(0)| = √2
    at_rest = [r for r in rows if r["start"] == "at rest"]
    for r in at_rest:
        assert r["error_times_a_plus_t"] == pytest.approx(np.sqrt(2.0), rel=1e-6)
        assert r["error_abs"] == pytest.approx(np.sqrt(2.0) / (1 + r["t"]), rel=1e-6)
    frozen = [r for r in rows if r["start"] == "frozen"]
    # frozen start 1/(j + 1) = (1 - j)/2: |H_f(0) - H24(0)| = |(1 - j)/2 - (1 - j)| = √2/2
    assert [r["error_times_a_plus_t"] for r in frozen] == pytest.approx([np.sqrt(0.5)] * len(frozen), rel=1e-6)


def test_hand_wired_euler_board_checks_and_fits_the_reac(cli):
    board = BOARDS / "euler_system_function.board"
    status, out, _ = cli("check", board)
    assert status == 0 and "PASSED" in out
    result = load_board(board).run(samples=1001)
    H = result.problem_traces()["Hr"] + 1j * result.problem_traces()["Hi"]
    q = result.problem_traces()["q"]
    t = result.problem_t
    np.testing.assert_allclose(q, 1 / (1 + t), rtol=1e-7)  # q' = -q², q(0) = 1 gives 1/(1 + t)
    assert np.max(np.abs(H - closed_24(1.0, t))) < 1e-6
    assert not result.overloads
    # gains 1 and 10, 4-digit pots, element counts: the board is patchable on the REAC as it stands
    assert cli("lint", "--profile", "reac", board)[0] == 0


@pytest.mark.parametrize("omega", [0.75, 10.0])
def test_hand_wired_euler_board_holds_its_stated_range(omega):
    result = load_board(BOARDS / "euler_system_function.board").run(params={"omega": omega}, samples=501)
    H = result.problem_traces()["Hr"] + 1j * result.problem_traces()["Hi"]
    assert not result.overloads
    assert np.max(np.abs(H - closed_24(omega, result.problem_t))) < 1e-6 * np.max(np.abs(H))


def test_reproduce_wind_sysfun_rows_agree_with_the_digital_routes(cli):
    status, out, err = cli("reproduce", "wind-sysfun", "--json")
    assert status == 0, err
    data = json.loads(out)
    rows = data["rows"]
    assert {(r["omega"], r["start"]) for r in rows} == {(w, s) for w in (0.1, 0.01) for s in ("zero", "frozen")}
    for r in rows:
        assert r["error_pct_fs"] < 1e-3, r
    # Table 1 (the report's calculated column) is the frozen system function at the corners
    row = next(r for r in rows if r["omega"] == 0.1 and r["altitude_km"] == 5.0 and r["start"] == "zero")
    assert complex(row["frozen_re"], row["frozen_im"]) == pytest.approx(0.062 - 0.0023j, abs=1e-12)
    start = next(r for r in rows if r["omega"] == 0.1 and r["altitude_km"] == 2.0 and r["start"] == "frozen")
    assert complex(start["emulator_re"], start["emulator_im"]) == pytest.approx(0.137 - 0.202j, abs=1e-9)
    assert any("PASSED" in n for n in data["notes"]) and not any("FAILED" in n for n in data["notes"])


@pytest.mark.slow
def test_reproduce_euler_writes_its_pictures(cli, tmp_path):
    status, out, err = cli("reproduce", "euler", "--plot", tmp_path)
    assert status == 0, err
    for name in ("fig19_euler_bode.png", "fig20_euler_surface.png", "euler_off_closed_form.png"):
        assert (tmp_path / name).stat().st_size > 10_000


# --- the pictures ------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_bode_family_and_surface_are_drawn(tmp_path, suffix):
    from analogsim.draw.sysfun import bode_family, system_function_surface

    omegas = np.geomspace(0.1, 10.0, 5)
    times = (0.0, 5.0)
    emulated = {t: closed_24(omegas, t) for t in times}
    path = bode_family(omegas, emulated, closed_24, tmp_path / f"bode{suffix}")
    assert path.stat().st_size > 5_000
    grid_t = np.linspace(0, 10, 6)
    surface = closed_24(omegas[:, None], grid_t[None, :])
    path = system_function_surface(omegas, grid_t, surface, closed_24, tmp_path / f"surface{suffix}")
    assert path.stat().st_size > 5_000


def test_decay_and_altitude_pictures_are_drawn(tmp_path):
    from analogsim.draw.sysfun import altitude_response, decibels, phase_degrees, start_error_decay

    t = np.linspace(0, 10, 50)
    err = np.sqrt(2) / (1 + t)
    path = start_error_decay(t, {"at rest": err}, 1.0, {"at rest": np.sqrt(2)}, tmp_path / "decay.png",
                             traces={"at rest": closed_24(1.0, t) + err}, closed=closed_24(1.0, t))
    assert path.stat().st_size > 5_000
    h = np.linspace(2, 20, 40)
    H = 0.01 * np.exp(-1j * 0.1 * h)
    path = altitude_response(h, {0.1: {"zero": H}}, {0.1: 2 * H}, tmp_path / "alt.png", reference={0.1: (h[::10], H[::10])})
    assert path.stat().st_size > 5_000
    assert decibels(10.0) == pytest.approx(20.0)
    np.testing.assert_allclose(phase_degrees(np.exp(-1j * np.linspace(0, 6, 7))), -np.degrees(np.linspace(0, 6, 7)))
