"""The launch vehicle of § V (a reconstruction): ascent, (39)-(46) against
Table 2 and against the equations themselves, the wind filter carried from
altitude to flight time, the references, the boards and the record."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp

from analogsim.analysis.variance import lyapunov_variance
from analogsim.record.launch_vehicle_model import (
    G0,
    TROPOPAUSE_M,
    PitchPlane,
    VehicleData,
    bending_moment_variance,
    design_wind,
    fly_ascent,
    load_vehicle_data,
    mean_response,
    weighting_function,
    wind_in_time,
)
from analogsim.record.wind_model import WindModel
from analogsim.verify.compare import check_board
from analogsim.errors import ProblemError
from analogsim.netlist import load_board
from analogsim.record import launch_vehicle_files as files

from tests.support import BOARDS


@pytest.fixture(scope="module")
def data():
    return load_vehicle_data()


@pytest.fixture(scope="module")
def ascent(data):
    return fly_ascent(data)


@pytest.fixture(scope="module")
def model():
    return WindModel.interim()


def with_values(data: VehicleData, **values) -> VehicleData:
    entries = copy.deepcopy(data.entries)
    for k, v in values.items():
        entries[k]["value"] = v
    return VehicleData(data.name, data.status, data.note, entries, data.path)


# -- the parameter file -------------------------------------------------------------------


def test_parameter_file_marks_every_value(data):
    assert "reconstruction" in data.name and data.status == "reconstruction"
    for key, e in data.entries.items():
        assert set(e) >= {"value", "unit", "status", "source"}, key
        assert e["status"] in ("sourced", "assumption") and e["source"], key
    assert {"inertia_per_mass", "gimbal_to_cg", "normal_force_slope", "bm_alpha_lever", "design_wind_peak",
            "wind_model_scale"} <= set(data.assumed())
    assert data.describe()["reconstruction"] is True
    assert "reconstruction" in data.label


def test_parameter_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "set.json"
    bad.write_text('{"parameters": {\n  "engines": {"value": 5,}\n}}\n', encoding="utf-8")
    with pytest.raises(ProblemError, match=r"set.json:2:\d+: error: not valid JSON"):
        load_vehicle_data(bad)
    raw = json.loads(load_vehicle_data().path and open(load_vehicle_data().path, encoding="utf-8").read())
    del raw["parameters"]["gimbal_to_cg"]
    bad.write_text(json.dumps(raw), encoding="utf-8")
    with pytest.raises(ProblemError, match=r"set.json: error: missing parameter\(s\) gimbal_to_cg"):
        load_vehicle_data(bad)


# -- the ascent -----------------------------------------------------------------------------


def test_ascent_energy_balance(ascent):
    # v v' + g h' = v (F - D)/m: the work of thrust less drag per unit mass
    work = simpson(ascent.v * (ascent.thrust - ascent.drag) / ascent.m, x=ascent.t)
    energy = 0.5 * ascent.v[-1] ** 2 + G0 * ascent.h[-1]
    assert energy == pytest.approx(work, rel=2e-6)
    # h' = v sin(gamma)
    climb = simpson(ascent.v * np.sin(ascent.gamma), x=ascent.t)
    assert ascent.h[-1] == pytest.approx(climb, rel=2e-6)


def test_ascent_mass_thrust_and_pitch_program(data, ascent):
    f_sl = 5 * 6.78e6
    mdot = f_sl / 2601.0
    np.testing.assert_allclose(ascent.m, 2.93e6 - mdot * ascent.t, rtol=1e-12)
    assert ascent.thrust[0] == pytest.approx(f_sl, rel=1e-12)
    assert f_sl < ascent.at("thrust", 90.0) < f_sl * 2979.0 / 2601.0
    assert ascent.at("gamma", 12.9) == pytest.approx(math.pi / 2, abs=1e-12)  # vertical rise
    assert ascent.at("gamma", 23.0) == pytest.approx(math.radians(89.0), abs=1e-9)  # 1 deg pitch-over in 10 s
    dt = 1e-3
    for t in (40.0, 60.0, 85.0):  # then a zero-lift gravity turn: gamma' = -g cos(gamma) / v
        rate = (ascent.at("gamma", t + dt) - ascent.at("gamma", t - dt)) / (2 * dt)
        assert rate == pytest.approx(-G0 * math.cos(ascent.at("gamma", t)) / ascent.at("v", t), rel=1e-6)
    assert any(abs(ascent.state(a)[0] - TROPOPAUSE_M) < 1e-6 for a, _, _ in ascent.segments)
    for t in (50.0, 80.0):  # the altitude rate the wind filter is converted with, and its derivative
        rate, accel = ascent.climb(t)
        assert rate == pytest.approx((ascent.at("h", t + dt) - ascent.at("h", t - dt)) / (2 * dt), rel=1e-8)
        assert accel == pytest.approx((ascent.climb(t + dt)[0] - ascent.climb(t - dt)[0]) / (2 * dt), rel=1e-6)


def test_ascent_reaches_the_sourced_max_q(ascent):
    t, q, h = ascent.max_q  # sourced: about 35 kPa near 83 s (the altitude differs: docs/launch-vehicle.md)
    assert abs(q - 35e3) < 1e3 and abs(t - 83.0) < 1.5
    assert 11e3 < h < 13.4e3


# -- (39)-(46) against Table 2 and against the equations ----------------------------------


def table2(c: dict) -> dict:
    """Table 2 of the report, transcribed as printed (the starred gains read as a0, a1)."""
    m, fs, g2, q, v, I = c["m"], c["Fs"], c["g2"], c["Q"], c["v"], c["I"]
    F, X, XE, F0, F1, a0, a1, g, Mb, Ma = (c[k] for k in ("F", "X", "XE", "F0", "F1", "a0", "a1", "g", "Mb", "Ma"))
    D = m - fs * g2
    out = {
        "a11": -fs * XE * a1 / I,
        "a12": -fs * XE / I * (a0 + g2 * ((F - X) / m + q * F0 / m - g)) - q * F1 / I,
        "a13": q / (I * v) * (F1 + fs * F0 * XE * g2 / D),
        "a31": a1 * fs / D,
        "a32": (F - X + q * F0 + fs * (a0 - g2 * g)) / D,
        "a33": -q * F0 / (v * D),
        "a34": q * F0 / (v * D),
        "a61": m * Mb * a1 / D,
        "a62": (Mb * g2 * (F - X + q * F0 - g * m) + m * Mb * a0) / D + Ma,
        "a63": -Mb * g2 * q * F0 / (v * D) - Ma / v,
    }
    out["c1"], out["c2"] = -out["a13"], -out["a33"]
    return out


def test_matrices_follow_table2_without_the_accelerometer(data, ascent):
    plane = PitchPlane(data, ascent)
    for t in (40.0, 65.0, 90.0):
        A, b, c, d = plane.matrices(t)
        ref = table2(plane.coefficients(t))
        got = {"a11": A[0, 0], "a12": A[0, 1], "a13": A[0, 2], "a31": A[2, 0], "a32": A[2, 1], "a33": A[2, 2],
               "a34": b[2], "c1": b[0], "c2": b[2], "a61": c[0], "a62": c[1], "a63": c[2]}
        for k, v in got.items():
            assert v == pytest.approx(ref[k], rel=1e-12), k
        assert A[1].tolist() == [1.0, 0.0, 0.0] and b[1] == 0.0
        co = plane.coefficients(t)
        assert d == pytest.approx(co["Ma"] / co["v"], rel=1e-12)  # the wind's own term of alpha


def test_table2_with_the_accelerometer_misprints_a11_a12(data, ascent):
    # with g2 != 0 every printed entry follows from (39)-(43) except a11 and a12, which lack m/(m - Fs g2)
    loaded = with_values(data, accelerometer_gain=0.02)
    plane = PitchPlane(loaded, ascent)
    A, b, c, d = plane.matrices(70.0)
    co = plane.coefficients(70.0)
    ref = table2(co)
    factor = co["m"] / (co["m"] - co["Fs"] * co["g2"])
    assert abs(factor - 1) > 0.1
    assert A[0, 0] == pytest.approx(ref["a11"] * factor, rel=1e-12)
    assert A[0, 1] == pytest.approx((ref["a12"] + co["Q"] * co["F1"] / co["I"]) * factor - co["Q"] * co["F1"] / co["I"],
                                    rel=1e-12)
    for k, v in {"a13": A[0, 2], "a31": A[2, 0], "a32": A[2, 1], "a33": A[2, 2], "a34": b[2], "c1": b[0],
                 "a61": c[0], "a62": c[1], "a63": c[2]}.items():
        assert v == pytest.approx(ref[k], rel=1e-12), k


@pytest.mark.parametrize("g2", [0.0, 0.02])
def test_matrices_solve_equations_39_to_43(data, ascent, g2):
    # (39)-(42) as a linear system in (p', Y'', beta, A, alpha) for a given state and wind
    plane = PitchPlane(with_values(data, accelerometer_gain=g2), ascent)
    c = plane.coefficients(75.0)
    A, b, cc, d = plane.matrices(75.0)
    p, phi, r, vw = 0.003, -0.01, 4.0, 17.0
    M = np.array([
        [c["I"], 0.0, c["Fs"] * c["XE"], 0.0, c["Q"] * c["F1"]],
        [0.0, c["m"], -c["Fs"], 0.0, -c["Q"] * c["F0"]],
        [0.0, 0.0, 1.0, -c["g2"], 0.0],
        [0.0, -1.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ])
    rhs = np.array([0.0, (c["F"] - c["X"]) * phi, c["a0"] * phi + c["a1"] * p, -c["g"] * phi, phi - r / c["v"] + vw / c["v"]])
    pdot, ydd, beta, _, alpha = np.linalg.solve(M, rhs)
    x = np.array([p, phi, r])
    np.testing.assert_allclose(A @ x + b * vw, [pdot, p, ydd], rtol=1e-11)
    assert cc @ x + d * vw == pytest.approx(c["Mb"] * beta + c["Ma"] * alpha, rel=1e-11)


def test_design_wind_is_a_triangle(data):
    assert design_wind(data, 0.0) == 0.0
    assert design_wind(data, 12000.0) == 75.0
    assert design_wind(data, 6000.0) == pytest.approx(37.5)
    assert design_wind(data, 18000.0) == pytest.approx(37.5)
    assert design_wind(data, 30000.0) == 0.0


# -- the wind filter in flight time -------------------------------------------------------


def test_chain_rule_against_a_solve_in_altitude(data, ascent, model):
    # a deterministic input x(h) = 0.01 sin(3 h): solved in h, and in t with w = sqrt(v) x(h(t))
    h0 = 2.0
    edges_h = model.breakpoints(h0, 12.0)

    def xin(h):
        return 0.01 * math.sin(3.0 * h)

    s = np.zeros(2)
    y_h = {}
    for a, b in zip(edges_h, edges_h[1:]):
        piece = model.piece(0.5 * (a + b))

        def fh(h, s, piece=piece):
            a0, a1, b0, b1 = piece.coefficients(h)
            B = (b1, b0 - piece.b1_slope(h) - a1 * b1)
            return [s[1] + B[0] * xin(h), -a0 * s[0] - a1 * s[1] + B[1] * xin(h)]

        sol = solve_ivp(fh, (a, b), s, method="DOP853", rtol=1e-12, atol=1e-16, dense_output=True)
        for hh in np.arange(math.ceil(a * 2) / 2, b + 1e-9, 0.5):
            y_h[round(float(hh), 6)] = float(sol.sol(hh)[0])
        s = sol.y[:, -1]
    s = np.zeros(2)
    times = [ascent.time_at_altitude(1000.0 * hh) for hh in edges_h]
    checked = 0
    for (ta, tb), (ha, hb) in zip(zip(times, times[1:]), zip(edges_h, edges_h[1:])):
        piece = model.piece(0.5 * (ha + hb))

        def ft(t, s, piece=piece):
            h = ascent.state(t)[0]
            rate, accel = ascent.climb(t)  # dh/dt and its derivative, m/s and m/s^2
            A0, A1, B1, B2 = wind_in_time(piece, h / 1000.0, rate / 1000.0, accel / 1000.0)
            w = math.sqrt(rate / 1000.0) * xin(h / 1000.0)
            return [s[1] + B1 * w, -A0 * s[0] - A1 * s[1] + B2 * w]

        sol = solve_ivp(ft, (ta, tb), s, method="DOP853", rtol=1e-12, atol=1e-16, dense_output=True)
        for hh, yref in y_h.items():
            if ha <= hh <= hb and hh > h0:
                assert sol.sol(ascent.time_at_altitude(1000.0 * hh))[0] == pytest.approx(yref, rel=1e-7, abs=1e-12)
                checked += 1
        s = sol.y[:, -1]
    assert checked >= 15


def test_white_noise_intensity_in_time(data, ascent, model):
    # the wind's variance from the time-domain Lyapunov equation equals the altitude-domain one
    t = np.array([45.0, 60.0, 75.0, 90.0])
    lv = bending_moment_variance(data, ascent, model, t_eval=t)
    h = np.array([ascent.state(x)[0] / 1000.0 for x in t])
    ref = lyapunov_variance(model, data["noise_start_km"], h).variance * data["wind_model_scale"] ** 2
    np.testing.assert_allclose(lv.P[:, 3, 3], ref, rtol=1e-7)


# -- the references --------------------------------------------------------------------------


def test_lyapunov_matches_the_digital_adjoint(data, ascent, model):
    lv = bending_moment_variance(data, ascent, model, t_eval=[55.0, 82.0])
    for t1, var in zip((55.0, 82.0), lv.variance):
        tau, g, v2 = weighting_function(data, ascent, t1, model)
        assert v2 == pytest.approx(var, rel=1e-7)
        assert tau[0] == pytest.approx(lv.t_start) and tau[-1] == pytest.approx(t1)


def test_mean_response_against_the_problem_file(data, ascent):
    from analogsim.problem import load_problem, solve_exact

    t = np.linspace(40.0, 90.0, 51)
    smooth = mean_response(data, ascent, t_eval=t)
    tabled = solve_exact(load_problem(BOARDS / files.FORWARD_PROBLEM), t_eval=t)
    peak = np.max(np.abs(smooth.bm))
    assert np.max(np.abs(tabled.traces["BM"] - smooth.bm)) < 2e-4 * peak  # the 1 s tables
    assert smooth.bm[0] == pytest.approx(PitchPlane(data, ascent).matrices(40.0)[3] * design_wind(data, ascent.state(40.0)[0]))


# -- the files and boards ----------------------------------------------------------------------


def test_shipped_files_are_up_to_date(tmp_path):
    assert files.stale_files(scratch=tmp_path) == []


def test_up_to_date_means_same_words_and_numbers_within_a_line_tolerance():
    line = "param a61_t1_2 = 32.64436568738893*abs(t1 - 57.8573712207803) + 215.79268083610805*abs(t1 - 58)\n"
    assert files.texts_agree(line, line.replace("32.64436568738893", "32.64436348743038"))  # machine noise (seen)
    assert not files.texts_agree(line, line.replace("215.79268083610805", "215.8"))  # 9e-5 of the line's largest
    assert not files.texts_agree(line, line.replace("a61_t1_2", "a62_t1_2"))  # digits of a name are words
    assert not files.texts_agree(line, line.replace("+ 215", "- 215"))
    assert not files.texts_agree(line, line + "pot P1 set=0.5\n")
    pot = "pot P12 in=A3 set=0.1234\n"
    assert not files.texts_agree(pot, pot.replace("0.1234", "0.1235"))


def test_coefficient_file_holds_the_jumps(data, ascent, model):
    rows = files.coefficient_rows(data, ascent, model)
    t = np.array([r["t_s"] for r in rows])
    assert np.all(np.diff(t) > 0) and t[-1] == 90.0
    t5 = ascent.time_at_altitude(5000.0)
    i = int(np.argmin(np.abs(t - t5)))
    assert t[i] == pytest.approx(t5, abs=1e-12) and t[i] - t[i - 1] == pytest.approx(files.JUMP, rel=1e-6)
    # wb2 jumps with db1/dh at the corner: (dh/dt)^{3/2} times the change of slope
    v = ascent.climb(t5)[0] / 1000.0
    slopes = np.diff(model.values("b1")) / np.diff(model.corners)
    k = list(model.corners).index(5.0)
    jump = -(v**1.5) * (slopes[k] - slopes[k - 1])
    assert rows[i]["wb2"] - rows[i - 1]["wb2"] == pytest.approx(jump, rel=1e-4)


def test_forward_board_passes_check(data, ascent):
    board = load_board(BOARDS / files.FORWARD_BOARD)
    report = check_board(board)
    assert report.passed and report.worst_pct_fs <= 0.1 and "BM" in report.variables
    run = board.run(samples=201)
    exact = mean_response(data, ascent, t_eval=run.problem_t)
    fs = report.variables["BM"].full_scale
    assert np.max(np.abs(run.problem_traces()["BM"] - exact.bm)) / fs < 5e-4  # 0.05 % FS of the smooth reference
    assert "reconstruction" in board.title.lower()


@pytest.mark.parametrize("t1", [60.0, 85.0])
def test_adjoint_board_variance_against_lyapunov(data, ascent, t1):
    board = load_board(BOARDS / files.ADJOINT_BOARD)
    run = board.run(params={"t1": t1}, samples=801)
    s2 = run.problem_traces()["sigma2"][-1]
    ref = bending_moment_variance(data, ascent, t_eval=[t1]).variance[0]
    assert abs(s2 - ref) / ref < 0.01  # acceptance: 1 %
    assert abs(s2 - ref) / ref < 2e-3  # what the 1 s coefficient tables allow
    assert not run.overloads


# -- the adjoint of an output, on a problem with a closed form -------------------------------


OU = """title Decay with a tabled output
independent t unit=s from=0 to=4
param a = 0.5
table c
  0 1
  2 3
  4 2
end
function x(t) = 0
var u
eq u' = -a*u + x(t)
output y = c(t)*u + 0.5*u
"""


def test_output_adjoint_on_a_closed_form(tmp_path):
    from analogsim.analysis.output_adjoint import output_adjoint_problem
    from analogsim.scaling.adjoint_board import output_adjoint_board
    from analogsim.problem import parse_problem

    forward = parse_problem(OU, str(tmp_path / "ou.problem"))
    adj = output_adjoint_problem(forward, "x", "y", path=str(tmp_path / "ou_adjoint.problem"))

    def closed(t1):  # var(y(t1)) = (c(t1) + 0.5)^2 (1 - exp(-2 a t1)) / (2 a)
        return (np.interp(t1, [0, 2, 4], [1, 3, 2]) + 0.5) ** 2 * (1 - math.exp(-t1)) / 1.0

    for t1 in (1.0, 3.0, 4.0):
        assert adj.variance(t1) == pytest.approx(closed(t1), rel=1e-8)
    (tmp_path / "ou_adjoint.problem").write_text(adj.text, encoding="utf-8")
    board = output_adjoint_board(adj, problem_ref="ou_adjoint.problem").board
    (tmp_path / "ou_adjoint.board").write_text(board.write(), encoding="utf-8")
    again = load_board(tmp_path / "ou_adjoint.board")
    for t1 in (1.0, 3.0):
        s2 = again.run(params={"t1": t1}, samples=201).problem_traces()["sigma2"][-1]
        assert s2 == pytest.approx(closed(t1), rel=1e-6)
    assert check_board(again, params={"t1": 3.0}).passed


@pytest.mark.parametrize("line, message", [
    ("output z = u*u", r"not linear in the state"),
    ("output z = k(t)*u", r"is a function"),
])
def test_output_adjoint_refuses_what_it_cannot_start(line, message):
    from analogsim.analysis.output_adjoint import output_adjoint_problem
    from analogsim.problem import parse_problem

    p = parse_problem(OU + "function k(t) = 2*t\n" + line + "\n", "ou.problem")
    with pytest.raises(ProblemError, match=message):
        output_adjoint_problem(p, "x", "z")
    with pytest.raises(ProblemError, match=r"--output u: not an output of the problem"):
        output_adjoint_problem(p, "x", "u")


# -- the record --------------------------------------------------------------------------------


def test_reproduce_launch_vehicle_json(cli, tmp_path):
    status, out, err = cli("reproduce", "launch-vehicle", "--json", "--plot", tmp_path)
    assert status == 0, err
    rep = json.loads(out)
    assert rep["parameters"]["reconstruction"] is True and "reconstruction" in rep["parameters"]["name"]
    assert "reconstruction" in rep["title"] and any("reconstruction" in n for n in rep["notes"])
    assert [r["t_s"] for r in rep["rows"]] == [float(t) for t in range(40, 91, 5)]
    for r in rep["rows"]:
        assert abs(r["sigma_bm_adjoint"] ** 2 / r["sigma_bm_lyapunov"] ** 2 - 1) < 0.01
    assert rep["summary"]["forward_check_passed"] and rep["summary"]["passed"]
    assert len(rep["plots"]) == 2 and all((tmp_path / p.rsplit("/", 1)[-1]).is_file() for p in rep["plots"])


# -- slow ------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_adjoint_board_passes_check():
    report = check_board(load_board(BOARDS / files.ADJOINT_BOARD), params={"t1": 75.0})
    assert report.passed and report.worst_pct_fs < 1e-3


@pytest.mark.slow
def test_shipped_adjoint_maxima_are_the_estimated_ones(tmp_path):
    assert files.stale_files(scratch=tmp_path, estimate=True) == []
