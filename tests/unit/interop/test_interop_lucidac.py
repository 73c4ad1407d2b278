"""LUCIDAC circuit configurations (analogsim.interop.lucidac) against closed forms
and the plain ODEs, written from lucipy's definition of the JSON format."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import analogsim
from analogsim.errors import ParseError
from analogsim.interop import load_any
from analogsim.interop.dda import read_dda, write_dda
from analogsim.interop.lucidac import load_lucidac, looks_like_lucidac, read_lucidac

from tests.support import ROOT

EXAMPLES = ROOT / "examples" / "interop"


def circuit(routes, ics=(), ks=None, constant=None, upscaled=()):
    """A configuration as lucipy's Circuit.generate() writes it; ``routes`` are
    (lane, source clane, coefficient as stored in /C, target clane)."""
    U, C, up, I = [None] * 32, [0.0] * 32, [False] * 32, [[] for _ in range(16)]
    for lane, src, c, target in routes:
        U[lane], C[lane] = src, c
        I[target].append(lane)
    for lane in upscaled:
        up[lane] = True
    ics = list(ics) + [0.0] * (8 - len(ics))
    ks = ks or [10000] * 8
    cfg = {"/U": {"outputs": U}, "/C": {"elements": C}, "/I": {"outputs": I, "upscaling": up},
           "/M0": {"elements": [{"k": k, "ic": ic} for k, ic in zip(ks, ics)]}, "/M1": {}}  # fmt: skip
    if constant is not None:
        cfg["/U"]["constant"] = constant
    return {"/0": cfg}


def load(cfg, **kw):
    return read_lucidac(json.dumps(cfg), "/tmp/circuit.json", **kw)


# -- the example circuits ------------------------------------------------------------------------
def test_harmonic_oscillator_is_a_cosine():
    r = load_lucidac(EXAMPLES / "harmonic.json").run(until=4 * math.pi, samples=801)
    assert list(r.traces) == ["I0", "I1"]
    assert np.max(np.abs(r.traces["I0"] - 0.5 * np.cos(r.t))) < 1e-3  # 0.1 % of full scale
    assert np.max(np.abs(r.traces["I1"] + 0.5 * np.sin(r.t))) < 1e-6


def test_damped_oscillator_with_an_upscaled_lane():
    r = load_lucidac(EXAMPLES / "damped.json").run(until=20, samples=2001)
    wd = math.sqrt(4 - 0.2**2)
    x = np.exp(-0.2 * r.t) * (0.5 * np.cos(wd * r.t) + 0.5 * 0.2 / wd * np.sin(wd * r.t))
    assert np.max(np.abs(r.traces["I0"] - x)) < 1e-6


def test_lorenz_follows_the_plain_ode_for_several_characteristic_times():
    r = load_lucidac(EXAMPLES / "lorenz.json").run(until=30, samples=3001)

    def f(t, u):
        x, y, z = u
        return [10 * (y - x), x * (28 - z) - y, x * y - 8 / 3 * z]

    exact = solve_ivp(f, (0, 3), [1, 1, 1], t_eval=r.t / 10, method="DOP853", rtol=1e-12, atol=1e-12).y
    for name, row, scale in (("I0", 0, 20), ("I1", 1, 30), ("I2", 2, 50)):
        assert np.max(np.abs(r.traces[name] - exact[row] / scale)) < 1e-3, name
    x, y, z = exact[0] / 20, exact[1] / 30, exact[2] / 50
    assert np.max(np.abs(r.traces["M0"] - x * z)) < 1e-3 and np.max(np.abs(r.traces["M1"] - x * y)) < 1e-3


# -- the rule of each part -------------------------------------------------------------------------
def test_integrators_negate_start_at_minus_ic_and_run_at_k_over_10000():
    # I0: constant-free ramp from a held integrator I1 = 0.5 (ic -0.5); I2 the same at k = 100
    cfg = circuit([(0, 1, 0.2, 0), (1, 1, 0.2, 2)], ics=[0.1, -0.5, 0.0], ks=[10000, 10000, 100] + [10000] * 5)
    r = load(cfg).run(until=3.0)
    assert r.final["I1"] == pytest.approx(0.5)  # starts at -ic, nothing into it
    assert r.final["I0"] == pytest.approx(-0.1 - 0.2 * 0.5 * 3.0)  # dI/dt = -(c·I1)
    assert r.final["I2"] == pytest.approx(-0.2 * 0.5 * 3.0 * 100 / 10000)  # k = 100: a hundred times slower


def test_upscaling_multiplies_a_lane_by_ten():
    cfg = circuit([(0, 1, 0.25, 0)], ics=[0.0, -0.1], upscaled=[0])
    assert load(cfg).run(until=1.0).final["I0"] == pytest.approx(-2.5 * 0.1)


def test_multipliers_do_not_negate_and_sum_their_lanes():
    # M0.a = I0 + 0.5 I1, M0.b = -I1; I2 integrates -M0
    cfg = circuit([(0, 0, 1.0, 8), (1, 1, 0.5, 8), (2, 1, -1.0, 9), (3, 8, 1.0, 2)], ics=[-0.4, -0.2])
    r = load(cfg).run(until=2.0)
    m0 = (0.4 + 0.5 * 0.2) * (-0.2)
    assert r.final["M0"] == pytest.approx(m0)
    assert r.final["I2"] == pytest.approx(-m0 * 2.0)


def test_the_constant_giver_on_its_lanes():
    # lanes 16..31 read the constant at output 14, lanes 0..15 at output 15
    for constant, value in ((True, 1.0), (0.1, 0.1)):
        cfg = circuit([(16, 14, 0.5, 0), (2, 15, -0.25, 1)], constant=constant)
        r = load(cfg).run(until=2.0)
        assert r.final["I0"] == pytest.approx(-0.5 * value * 2.0)
        assert r.final["I1"] == pytest.approx(0.25 * value * 2.0)


def test_identity_elements_repeat_the_multiplier_inputs():
    # without the constant, output 12 repeats the input M0.a (here 0.5 I1)
    cfg = circuit([(0, 1, 0.5, 8), (1, 12, 1.0, 0)], ics=[0.0, -0.4])
    r = load(cfg).run(until=1.0)
    assert r.final["I0"] == pytest.approx(-0.5 * 0.4 * 1.0)


def test_accepted_wrappings_and_content_detection(tmp_path):
    cfg = circuit([(0, 1, -1.0, 0), (1, 0, 1.0, 1)], ics=[-0.5])
    plain = load(cfg)
    assert load({"entity": ["04-E9-E5-16-09-92", "0"], "config": cfg}) == plain  # a set_circuit message
    assert load(cfg["/0"]) == plain  # a cluster alone
    path = tmp_path / "config"
    path.write_text(json.dumps(cfg))
    assert looks_like_lucidac(path.read_text()) and load_any(path).channels == plain.channels


# -- what is refused -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "change, match",
    [
        (lambda c: c["/0"]["/C"]["elements"].__setitem__(0, 1.5), r"/C/elements\[0\]: coefficient 1.5 is beyond"),
        (lambda c: c["/0"]["/I"]["outputs"][1].append(0), r"lane 0 goes to inputs 0 and 1"),
        (lambda c: c["/0"].__setitem__("/M2", {}), r"unknown key '/M2'"),
        (lambda c: c.__setitem__("acl_select", [False, True]), r"ACL_IN.*lane\(s\) 25"),
        (lambda c: c["/0"]["/U"]["outputs"].__setitem__(0, 16), r"/U/outputs\[0\]: expected null or an index 0..15"),
        (lambda c: c["/0"]["/M0"]["elements"][0].__setitem__("k", -1), r"positive time factor"),
        (lambda c: c["/0"]["/U"]["outputs"].extend([None]), r"has 33 entries; the LUCIDAC has 32"),
    ],
)
def test_refusals_name_what_is_wrong(change, match):
    cfg = circuit([(0, 1, -1.0, 0), (1, 0, 1.0, 1)])
    change(cfg)
    with pytest.raises(ParseError, match=match):
        load(cfg)


def test_bad_json_names_line_and_column():
    with pytest.raises(ParseError, match="not JSON") as err:
        read_lucidac('{"/0": {\n  "/U": [1,,]}}', "/tmp/bad.json")
    assert (err.value.location.line, err.value.location.col) == (2, 12)  # the second comma


def test_an_algebraic_loop_through_the_multipliers_is_named():
    cfg = circuit([(0, 8, 1.0, 8), (1, 0, 1.0, 9), (2, 8, 1.0, 0)])
    with pytest.raises(Exception, match="algebraic loop.*M0"):
        load(cfg).compile()


def test_reac_profile_and_conversion_to_dda():
    board = load_lucidac(EXAMPLES / "damped.json", profile="reac")
    assert not [d for d in board.lint() if d.severity == "error"]
    program = write_dda(load_lucidac(EXAMPLES / "lorenz.json"))
    r = read_dda(program, str(EXAMPLES / "lorenz.dda")).run(until=10, samples=101)
    ref = load_lucidac(EXAMPLES / "lorenz.json").run(until=10, samples=101)
    assert r.final == pytest.approx(ref.final, abs=1e-12)  # LUCIDAC -> board -> DDA -> board runs the same


def test_import_from_the_command_line(cli, tmp_path):
    out = tmp_path / "lorenz.board"
    status, text, err = cli("import", EXAMPLES / "lorenz.json", "-o", out)
    assert status == 0, err
    assert "channels I0, I1, I2, M0, M1" in text
    assert analogsim.load(out) == load_lucidac(EXAMPLES / "lorenz.json")
    csv_path = tmp_path / "l.csv"
    assert cli("run", EXAMPLES / "lorenz.json", "--until", "1", "--csv", csv_path)[0] == 0
    assert csv_path.read_text().splitlines()[0] == "t [s],problem_t [t],I0 [1],I1 [1],I2 [1],M0 [1],M1 [1]"
