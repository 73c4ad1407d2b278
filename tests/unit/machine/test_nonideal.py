"""The real machine: each imperfection against its closed form, the modes
(HOLD with drift, repetitive operation, POT-SET) and the error budget."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import analogsim
from analogsim.verify.compare import check_board
from analogsim.errors import AnalogsimError, BoardError, ProfileError
from analogsim.verify.budget import error_budget
from analogsim.machine.effects import EFFECTS, REAC_NONIDEAL, NonIdeal, parse_nonideal
from analogsim.compile.real import (
    dial_under_load,
    loaded_pot,
    realize,
    refit_table,
    stiff_method,
)
from analogsim.runtime.potset import potset
from analogsim.machine.profiles import IDEAL, REAC
from analogsim.netlist.grammar import DESIGNATOR_RE

from tests.support import BOARDS, board_text

HO = BOARDS / "harmonic_oscillator.board"


def machine_with(**effects):
    """The ideal machine with only the named imperfections (no clipping, exact dials)."""
    return IDEAL.with_(nonideal=NonIdeal(**effects))


def reac_with(**effects):
    """The REAC's limits (clip level, dial, segments) with only the named imperfections."""
    return REAC.with_(nonideal=NonIdeal(**effects))


def load(*lines):
    return analogsim.loads(board_text(*lines))


# -- amplifiers: finite gain ---------------------------------------------------------------------


def test_finite_gain_makes_an_integrator_leak_exponentially():
    # an integrator whose input resistor sits at 0 V: dv/dt = -v/(A + 1)
    board = load("R1 ref one", "P1 pot zero one k=0", "A1 int v zero ic=0.5", "channel v v")
    A = 100.0
    r = board.run(until=50.0, profile=machine_with(finite_gain=A), samples=201)
    np.testing.assert_allclose(r.traces["v"], 0.5 * np.exp(-r.t / (A + 1.0)), rtol=0, atol=1e-9)


def test_finite_gain_integrator_ramp_bends_towards_minus_A():
    # dv/dt = -(A/(A+1))·1 - v/(A+1):  v = -A (1 - exp(-t/(A+1)))
    board = load("R1 ref one", "A1 int v one ic=0", "channel v v")
    A = 50.0
    r = board.run(until=2.0, profile=machine_with(finite_gain=A), samples=101)
    np.testing.assert_allclose(r.traces["v"], -A * (1 - np.exp(-r.t / (A + 1.0))), rtol=0, atol=1e-9)


def test_finite_gain_summer_and_inverter_gain_error():
    board = load("R1 ref one", "P1 pot p one k=0.05", "A1 sum s p*10 one", "A2 inv m s", "channel s s", "channel m m")
    A = 1000.0
    r = board.run(until=1.0, profile=machine_with(finite_gain=A), samples=5)
    s = -(10 * 0.05 + 1.0) / (1.0 + (1.0 + 11.0) / A)
    assert r.final["s"] == pytest.approx(s, abs=1e-12)
    assert r.final["m"] == pytest.approx(-s / (1.0 + 2.0 / A), abs=1e-12)


def test_finite_gain_harmonic_oscillator_closed_form():
    # xdot' = -s x - l xdot, (-x)' = -s xdot - l (-x), x = -c (-x), with s = A/(A+1), l = 1/(A+1),
    # c = 1/(1 + 2/A):  x(t) = 0.5 c exp(-l t) cos(s sqrt(c) t)
    A = 2000.0
    board = analogsim.load(HO)
    r = board.run(profile=machine_with(finite_gain=A), samples=2001)
    s, l, c = A / (A + 1), 1 / (A + 1), 1 / (1 + 2 / A)
    expected = 0.5 * c * np.exp(-l * r.t) * np.cos(s * math.sqrt(c) * r.t)
    np.testing.assert_allclose(r.traces["x"], expected, rtol=0, atol=1e-8)


# -- capacitors: leakage, dielectric absorption, drift ------------------------------------------


def test_capacitor_leakage_in_op_and_in_hold():
    board = load("A1 int v ic=0.5", "channel v v")
    m = board.machine(profile=machine_with(leakage=20.0))
    m.op(5.0)
    m.hold(10.0)
    r = m.result()
    np.testing.assert_allclose(r.traces["v"], 0.5 * np.exp(-r.t / 20.0), rtol=0, atol=1e-9)
    assert "HOLD" in set(r.modes) and r.t[-1] == pytest.approx(15.0)


def test_drift_ramps_in_op_and_in_hold_with_the_inputs_disconnected():
    d = 1e-3
    board = load("R1 ref one", "P1 pot p one k=0.1", "A1 int v p ic=0", "channel v v")
    m = board.machine(profile=machine_with(drift=d))
    m.op(4.0)
    m.hold(10.0)
    m.op(2.0)
    r = m.result()
    t = r.t
    expected = np.where(t <= 4.0, (d - 0.1) * t, np.where(t <= 14.0, (d - 0.1) * 4 + d * (t - 4), (d - 0.1) * 4 + 10 * d + (d - 0.1) * (t - 14)))
    np.testing.assert_allclose(r.traces["v"], expected, rtol=0, atol=1e-9)
    held = r.traces["v"][r.modes == "HOLD"]
    assert held.size > 10 and np.all(np.diff(held) > 0)  # the held integrator creeps up at the drift rate


def test_ideal_hold_keeps_the_charge():
    board = load("R1 ref one", "P1 pot p one k=0.1", "A1 int v p ic=0", "channel v v")
    m = board.machine(profile=machine_with())
    m.op(1.0)
    m.hold(5.0)
    assert m.result().final["v"] == pytest.approx(-0.1, abs=1e-12)


def test_dielectric_absorption_recovers_after_a_discharge():
    # held at V for long, shorted to 0, then open: v -> alpha V/(1+alpha) (1 - exp(-(1+alpha) t / tau))
    V, alpha, tau = 0.8, 0.01, 2.0
    board = load("A1 int v ic=0.8", "channel v v")
    m = board.machine(profile=machine_with(absorption=alpha, absorption_tau=tau))
    i = [e.designator for e in m.compiled.state_elements].index("A1")
    assert m.x[i] == V and np.allclose(m.x, V)  # the absorption branch has soaked up the IC
    m.x[i] = 0.0  # the discharge
    m.hold(20.0)
    r = m.result()
    held = r.modes == "HOLD"
    t = r.t[held]
    expected = alpha * V / (1 + alpha) * (1 - np.exp(-(1 + alpha) * t / tau))
    np.testing.assert_allclose(r.traces["v"][held], expected, rtol=0, atol=1e-9)


# -- pots: loading, set under load, the dial --------------------------------------------------------


def test_loaded_pot_closed_form_in_potset_and_in_a_run():
    board = load("R1 ref one", "P1 pot p one k=0.3", "A1 sum s p*10", "A2 inv t p", "channel s s", "channel t t")
    ratio = 0.03 * (10 + 1)  # a gain-10 and a gain-1 input resistor in parallel
    want = 0.3 / (1 + 0.3 * 0.7 * ratio)
    rows = potset(board, machine_with(pot_loading=0.03))
    assert rows == [pytest.approx({"pot": "P1", "k": 0.3, "dial": 0.3, "load": ratio, "reads": want, "error": want - 0.3}, abs=1e-12)]
    r = board.run(until=1.0, profile=machine_with(pot_loading=0.03), samples=3)
    assert r.final["s"] == pytest.approx(-10 * want, abs=1e-12)
    assert loaded_pot(0.3, ratio) == pytest.approx(want, abs=1e-15)


def test_set_under_load_reads_the_wanted_setting():
    board = load("R1 ref one", "P1 pot p one k=0.3", "A1 sum s p*10", "A2 inv t p", "channel s s")
    [row] = potset(board, machine_with(pot_loading=0.03, set_under_load=True))
    assert row["reads"] == pytest.approx(0.3, abs=1e-12)
    assert row["dial"] > 0.3
    # reac.md: "to get 0.5 under load one sets about 0.63" -- the load for which 0.63 reads 0.5
    ratio = (0.63 / 0.5 - 1) / (0.63 * 0.37)
    assert dial_under_load(0.5, ratio) == pytest.approx(0.63, abs=1e-12)


def test_dial_rounds_to_the_profiles_resolution():
    board = load("R1 ref one", "P1 pot p one k=0.12346", "A1 inv s p", "channel s s")
    [row] = potset(board, reac_with(dial=True))
    assert row["dial"] == pytest.approx(0.1235, abs=1e-15) and row["reads"] == pytest.approx(0.1235, abs=1e-15)
    [exact] = potset(board, reac_with())
    assert exact["reads"] == 0.12346
    assert board.run(until=1.0, profile=reac_with(dial=True), samples=3).final["s"] == pytest.approx(-0.1235, abs=1e-15)


def test_potset_reads_a_pot_fed_by_a_pot_with_its_own_load():
    # P1 feeds P2 (a load equal to the pot's own resistance: Rp/Rl = 1); P2 feeds a gain-1 input
    board = load("R1 ref one", "P1 pot a one k=0.6", "P2 pot b a k=0.5", "A1 inv s b", "channel s s")
    rows = {r["pot"]: r for r in potset(board, machine_with(pot_loading=0.05))}
    assert rows["P1"]["reads"] == pytest.approx(0.6 / (1 + 0.6 * 0.4 * 1.0), abs=1e-12)
    assert rows["P2"]["reads"] == pytest.approx(0.5 / (1 + 0.5 * 0.5 * 0.05), abs=1e-12)


# -- lags: amplifier bandwidth, servo multipliers -------------------------------------------------


RAMP = ("R1 ref one", "P1 pot p one k=0.5", "A1 int v p ic=0", "A2 inv y v", "channel y y")


def test_bandwidth_lag_ramp_then_step_response_in_repetitive_operation():
    # y' = (u - y)/tau, tau = (1 + 1)/(2 pi f);  u = 0.5 t in OP, u = 0 in the reset (v back at its IC)
    f = 1.0
    tau = 2.0 / (2 * math.pi * f)
    board = load(*RAMP)
    m = board.machine(profile=machine_with(bandwidth=f))
    sweeps = m.repetitive(2.0, cycles=2, reset=1.0)
    first, second = sweeps
    np.testing.assert_allclose(first.traces["y"], 0.5 * (first.t - tau * (1 - np.exp(-first.t / tau))), rtol=0, atol=1e-9)
    y1 = 0.5 * (1.0 - tau * (1 - math.exp(-1.0 / tau)))
    record = m.result()
    reset = (record.modes == "IC") & (record.t > 0.5)
    t_reset = record.t[reset]
    assert t_reset.min() == pytest.approx(1.0) and t_reset.max() == pytest.approx(2.0)
    np.testing.assert_allclose(record.traces["y"][reset], y1 * np.exp(-(t_reset - 1.0) / tau), rtol=0, atol=1e-9)  # the step
    y0 = y1 * math.exp(-1.0 / tau)  # what the short IC left on the lag
    expected = 0.5 * (second.t - tau) + (y0 + 0.5 * tau) * np.exp(-second.t / tau)
    np.testing.assert_allclose(second.traces["y"], expected, rtol=0, atol=1e-9)


def test_servo_multiplier_lag_and_static_error():
    board = load(*RAMP[:-1], "M1 mul z y one", "channel z z")
    eps, fs = 0.01, 1.0
    tau = 1 / (2 * math.pi * fs)
    r = board.run(until=1.0, profile=machine_with(servo_lag=fs, multiplier_error=eps), samples=101)
    np.testing.assert_allclose(r.traces["z"], (1 + eps) * 0.5 * (r.t - tau * (1 - np.exp(-r.t / tau))), rtol=0, atol=1e-9)
    static = board.run(until=1.0, profile=machine_with(multiplier_error=eps), samples=11)
    np.testing.assert_allclose(static.traces["z"], (1 + eps) * 0.5 * static.t, rtol=0, atol=1e-12)


def test_a_lagged_summer_overloads_under_its_own_name():
    board = load("R1 ref one", "A1 int v one ic=0", "A2 sum s v*10", "channel s s")
    f = 10.0
    tau = 11.0 / (2 * math.pi * f)
    r = board.run(until=0.5, profile=machine_with(bandwidth=f), samples=51)
    [over] = r.overloads
    assert over.element == "A2" and over.net == "s"
    expected = brentq(lambda t: 10 * (t - tau * (1 - math.exp(-t / tau))) - 1.0, 0.05, 0.5, xtol=1e-14)
    assert over.time == pytest.approx(expected, abs=1e-7)


# -- function generators, clipping ------------------------------------------------------------------


SQUARE = [f"  {i / 20:g} {(i / 20) ** 2:g}" for i in range(21)]


def test_refit_table_is_the_minimax_choice_of_breakpoints():
    x = np.linspace(0, 1, 21)
    xs, ys, dev = refit_table(x, x**2, 10)
    assert len(xs) == 11 and dev == pytest.approx(0.0025, abs=1e-12)  # chords over 0.1: w^2/4
    np.testing.assert_allclose(xs, np.linspace(0, 1, 11), atol=1e-12)
    big = np.linspace(0, 1, 2001)  # beyond the exhaustive search
    xs, ys, dev = refit_table(big, np.sin(3 * big), 10)
    assert len(xs) == 11 and dev == pytest.approx(np.max(np.abs(np.interp(big, xs, ys) - np.sin(3 * big))))
    even = np.linspace(0, 1, 11)
    assert dev <= np.max(np.abs(np.interp(big, even, np.sin(3 * even)) - np.sin(3 * big))) + 1e-15
    from analogsim.compile.real import split_breakpoints

    split = big[split_breakpoints(big, np.sin(3 * big), 10)]
    assert dev <= np.max(np.abs(np.interp(big, split, np.sin(3 * split)) - np.sin(3 * big))) + 1e-15


def test_fgen_segments_refits_a_long_table_instead_of_refusing_it():
    lines = ("table sq", *SQUARE, "end", "R1 ref one", "P1 pot h one k=0.05", "F1 fgen f h table=sq", "channel f f")
    board = load(*lines)
    with pytest.raises(AnalogsimError, match="has 20 segments; reac function generators have 10"):
        board.run(until=1.0, profile=reac_with())
    diags = analogsim.loads(board_text(*lines)).lint(profile="reac")
    assert any("it will be re-fitted to 10 segments" in str(d) and d.severity == "warning" for d in diags)
    r = board.run(until=1.0, profile=reac_with(fgen_segments=True), samples=3)
    assert r.final["f"] == pytest.approx(0.005, abs=1e-12)  # the chord from (0, 0) to (0.1, 0.01), not 0.0025
    assert any("20 segments re-fitted to the 10" in n and "0.0025" in n for n in r.notes)


def test_clipping_is_a_switch():
    board = analogsim.load(BOARDS / "overload_demo.board")
    clipped = board.run(until=5.0, profile=reac_with(clipping=True), samples=501)
    assert max(abs(clipped.traces["x"])) == pytest.approx(1.1, abs=1e-9)
    free = board.run(until=5.0, profile=reac_with(), samples=501)
    assert free.final["x"] == pytest.approx(0.1 * math.exp(2.5), rel=1e-8)


# -- the realization --------------------------------------------------------------------------------


def test_synthetic_elements_are_named_after_what_they_model():
    # A3L is taken on this board, so the lag of inverter A3 is numbered from 900 instead
    board = load("R1 ref one", "P1 pot p one k=0.5", "A1 int v p ic=0", "A3 inv y v", "A3L int w y", "channel y y", "channel w w")
    real = realize(board, REAC, mode="op")
    assert all(DESIGNATOR_RE.match(d) for d in real.origin)
    assert real.origin["A1D"] == ("A1", "absorption")
    assert real.origin["A900"] == ("A3", "bandwidth")
    assert real.origin["A901"] == ("A3L", "absorption")
    assert real.origin["R900"] == ("", "drift")
    assert {el.output for el in board.elements} <= {el.output for el in real.board.elements}
    compiled = board.compile(REAC)
    assert sorted(d for d, _ in compiled.watched) == ["A1", "A3", "A3L"]  # lamps of the real amplifiers only


def test_every_effect_off_is_the_ideal_machine_to_1e9():
    board = analogsim.load(HO)
    ideal = check_board(board, profile="ideal")
    off = check_board(board, profile=REAC.with_(nonideal=REAC.nonideal.off()))
    for name, v in ideal.variables.items():
        assert off.variables[name].max_abs_error == pytest.approx(v.max_abs_error, abs=1e-9)
        assert off.variables[name].error_pct_fs == pytest.approx(v.error_pct_fs, abs=1e-9)


def test_parse_nonideal_switches_and_sizes():
    ni = parse_nonideal(["finite_gain=1e4", "drift=off", "bandwidth=on", "set_under_load=off"], REAC_NONIDEAL)
    assert ni.finite_gain == 1e4 and ni.drift is None and ni.bandwidth == REAC_NONIDEAL.bandwidth and not ni.set_under_load
    assert parse_nonideal(["off"], REAC_NONIDEAL).active() == []
    assert parse_nonideal(["all=on"], NonIdeal()).active() == list(EFFECTS)
    with pytest.raises(ProfileError, match="unknown non-ideality 'gain'"):
        parse_nonideal(["gain=3"], None)
    with pytest.raises(ProfileError, match="expected a positive number"):
        parse_nonideal(["leakage=-3"], None)
    with pytest.raises(ProfileError, match="clipping is on or off"):
        parse_nonideal(["clipping=2"], None)


def test_stiff_solver_falls_back_to_bdf_and_stays_exact():
    from scipy.integrate import solve_ivp

    def f(t, y):  # a lag of 1e-4 s on cos t, and a slow decay
        return np.array([-1e4 * (y[0] - np.cos(t)), -y[1]])

    eager = type("Eager", (stiff_method(1e-3),), {"window": 5, "fast_tau": 1.0})  # judged stuck at once
    solver = eager(f, 0.0, np.array([1.0, 1.0]), 2.0, rtol=1e-10, atol=1e-12)
    while solver.status == "running":
        solver.step()
    assert solver.status == "finished" and solver.switched
    k = 1e4  # the lag's steady solution (k^2 cos t + k sin t)/(k^2 + 1)
    assert solver.y[0] == pytest.approx((k * k * np.cos(2.0) + k * np.sin(2.0)) / (k * k + 1), abs=1e-9)
    assert solver.y[1] == pytest.approx(math.exp(-2.0), rel=1e-8)
    sol = solve_ivp(f, (0, 2), [1.0, 1.0], method=stiff_method(1e-4), rtol=1e-10, atol=1e-12, t_eval=[1.0, 2.0])
    assert sol.status == 0 and sol.y[1, -1] == pytest.approx(math.exp(-2.0), rel=1e-8)


def test_swept_loaded_pots_are_refused():
    from analogsim.compile import compile_board

    board = load("param k = 0.3", "R1 ref one", "P1 pot p one k=k", "A1 inv s p", "channel s s")
    with pytest.raises(BoardError, match="pots P1 depend on the swept param"):
        compile_board(board, profile=machine_with(pot_loading=0.03), sweep={"k": np.array([0.2, 0.3])})


def test_every_imperfection_is_documented():
    from analogsim.machine.effects import effect_fields

    from tests.support import ROOT

    text = (ROOT / "docs" / "machine-profiles.md").read_text()
    for name in effect_fields():
        assert f"`{name}`" in text, name


# -- the error budget ---------------------------------------------------------------------------------


def test_error_budget_of_the_harmonic_oscillator():
    board = analogsim.load(HO)
    profile = REAC.with_(nonideal=NonIdeal(finite_gain=2000.0, drift=1e-4, leakage=1e3, clipping=True, dial=True))
    budget = error_budget(board, profile=profile)
    assert list(budget.breakdown) == ["clipping", "dial", "finite_gain", "leakage", "drift"]
    ideal = check_board(board, profile="ideal")
    assert budget.all_off_pct_fs == pytest.approx(ideal.worst_pct_fs, abs=1e-9)
    # finite gain alone: x = 0.5 c exp(-t/(A+1)) cos(s sqrt(c) t) against 0.5 cos t (full scale 1)
    A = 2000.0
    s, l, c = A / (A + 1), 1 / (A + 1), 1 / (1 + 2 / A)
    t = np.linspace(0, 20 * math.pi, 2001)
    x = 0.5 * c * np.exp(-l * t) * np.cos(s * math.sqrt(c) * t)
    v = -0.5 * math.sqrt(c) * np.exp(-l * t) * np.sin(s * math.sqrt(c) * t)  # the net xdot: -(m' + l m)/s
    worst = max(np.max(np.abs(x - 0.5 * np.cos(t))), np.max(np.abs(v + 0.5 * np.sin(t)))) * 100
    assert budget.breakdown["finite_gain"] == pytest.approx(worst, rel=1e-5)
    assert budget.breakdown["clipping"] == pytest.approx(ideal.worst_pct_fs, abs=1e-9)  # nothing reaches 1.1
    assert budget.breakdown["dial"] == pytest.approx(ideal.worst_pct_fs, abs=1e-9)  # no pots
    assert budget.report.worst_pct_fs > budget.breakdown["finite_gain"]
    d = budget.to_dict()
    assert set(d["breakdown"]) == set(budget.breakdown) and "variables" in d and d["profile"] == "reac"


def test_check_profile_reac_reports_a_breakdown(cli):
    status, out, err = cli("check", HO, "--profile", "reac", "--json")
    assert status in (0, 1), err
    report = json.loads(out)
    assert set(report["breakdown"]) == set(REAC.nonideal.active())
    assert all(isinstance(v, float) and v >= 0 for v in report["breakdown"].values())
    assert report["breakdown"]["finite_gain"] > report["breakdown"]["drift"] > report["all_off_pct_fs"]
    status, out, _ = cli("check", HO, "--profile", "reac", "--nonideal", "off")
    assert status == 0 and "error budget: the profile has no imperfection switched on" in out


# -- the modes from the command line ------------------------------------------------------------------


def test_repetitive_operation_from_the_cli(cli, tmp_path):
    csv_path = tmp_path / "rep.csv"
    status, out, err = cli("run", HO, "--rep", "3.141592653589793:3", "--csv", csv_path, "--json")
    assert status == 0, err
    data = json.loads(out)
    assert len(data["cycles"]) == 3 and data["period"] == pytest.approx(math.pi)
    for cycle in data["cycles"]:  # half a period from x = 0.5 each time on the ideal machine
        assert cycle["final"]["x"] == pytest.approx(-0.5, abs=1e-8)
    rows = csv_path.read_text().splitlines()
    assert rows[0] == "cycle,t [s],x [m],xdot [m/s]" and rows[-1].startswith("3,")
    png = tmp_path / "scope.png"
    assert cli("run", HO, "--rep", "1:4", "--plot", png)[0] == 0 and png.stat().st_size > 1000
    status, out, _ = cli("run", HO, "--rep", "1:2:0.25", "--profile", "reac")
    assert status == 0 and "cycle   2:" in out and "IC 0.25 s, OP 0.75 s" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--rep", "0"], "--rep '0': expected a positive period"),
        (["--rep", "1:x"], "expected PERIOD[:CYCLES[:RESET]]"),
        (["--rep", "1:2:1"], "0 <= RESET < PERIOD"),
        (["--rep", "1", "--until", "3"], "--rep sets the operate time itself"),
        (["--nonideal", "finite_gain=abc"], "--nonideal 'finite_gain=abc': expected on, off or a number"),
        (["--nonideal", "clipping=on"], "--nonideal clipping=on: profile ideal has no clip to use"),
    ],
)
def test_cli_errors_of_the_real_machine(cli, args, message):
    status, _, err = cli("run", HO, *args)
    assert status == 2 and message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_potset_from_the_cli(cli):
    board = BOARDS / "fig25_system_function_w0p1.board"
    status, out, err = cli("potset", board, "--profile", "reac", "--nonideal", "set_under_load=off", "--nonideal", "dial=off", "--json")
    assert status == 0, err
    pots = {p["pot"]: p for p in json.loads(out)["pots"]}
    assert len(pots) == 12
    # P2 (k = 0.5) feeds one gain-1 input of A10: Rp/Rl = 0.03
    assert pots["P2"]["load"] == pytest.approx(0.03) and pots["P2"]["reads"] == pytest.approx(0.5 / (1 + 0.25 * 0.03), abs=1e-12)
    status, out, _ = cli("potset", board, "--profile", "reac")
    assert status == 0 and "P12" in out and "each pot fed +1 machine unit" in out
    for line in out.splitlines()[2:]:
        assert abs(float(line.split()[-1])) < 1e-4  # set under load, read to the dial's 4 digits


# -- the report's Table 1 on the realistic machine ----------------------------------------------------


def test_frozen_run_with_multiplier_error_matches_its_closed_form():
    from analogsim.record.wind_model import WindModel
    from analogsim.record.sysfun_boards import frozen_run, load_sysfun_board

    eps, h, omega = 0.005, 4.0, 0.1
    run = frozen_run(load_sysfun_board(omega), h, profile=reac_with(multiplier_error=eps))
    a0, a1, b0, b1 = WindModel.interim().coefficients(h)
    expected = (b0 + 1j * omega * b1) / ((1 + eps) * a0 - omega**2 + 1j * omega * (1 + eps) * a1)
    assert run.steady
    assert abs(run.H - expected) / 0.2 * 100 < 1e-5  # % of Hm


@pytest.mark.slow
def test_reproduce_table1_on_the_reac(cli):
    status, out, err = cli("reproduce", "table1", "--profile", "reac", "--json")
    assert status == 0, err
    data = json.loads(out)
    for omega in ("0.1", "0.01"):
        summary = data["summary"][omega]
        assert summary["all_steady"] and summary["max_error_vs_calculated_pct_hm"] is not None
    assert any("on the reac machine" in n for n in data["notes"])
