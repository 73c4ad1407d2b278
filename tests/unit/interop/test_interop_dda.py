"""Traditional DDA programs in and out (analogsim.interop.dda), against closed forms
and the plain ODEs; every shipped board that DDA can express round-trips."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import analogsim
from analogsim.errors import AnalogsimError, DiagnosticsError, ParseError
from analogsim.interop import detect_format, load_any
from analogsim.interop.dda import MARK, load_dda, looks_like_dda, read_dda, write_dda

from tests.support import BOARDS, ROOT

EXAMPLES = ROOT / "examples" / "interop"


def run(text: str, until: float, samples: int = 801, **kw):
    return read_dda(text, "/tmp/prog.dda", **kw).run(until=until, samples=samples)


# -- the example programs against closed forms --------------------------------------------------
def test_harmonic_oscillator_is_a_cosine():
    r = load_dda(EXAMPLES / "harmonic.dda").run(until=4 * math.pi, samples=801)
    assert list(r.traces) == ["v", "x"]  # every named variable is a channel, in program order
    assert np.max(np.abs(r.traces["x"] - 0.5 * np.cos(r.t))) < 1e-3 * 1.0  # 0.1 % of full scale
    assert np.max(np.abs(r.traces["v"] + 0.5 * np.sin(r.t))) < 1e-6


def test_damped_oscillator_decays_as_the_closed_form():
    r = load_dda(EXAMPLES / "damped.dda").run(until=20, samples=2001)
    wd = math.sqrt(4 - 0.2**2)  # omega_n = 2, zeta = 0.1
    x = np.exp(-0.2 * r.t) * (0.5 * np.cos(wd * r.t) + 0.5 * 0.2 / wd * np.sin(wd * r.t))
    assert np.max(np.abs(r.traces["x"] - x)) < 1e-6


def _lorenz(t_machine):
    def f(t, u):
        x, y, z = u
        return [10 * (y - x), x * (28 - z) - y, x * y - 8 / 3 * z]

    return solve_ivp(f, (0, t_machine[-1] / 10), [1, 1, 1], t_eval=t_machine / 10, method="DOP853", rtol=1e-12, atol=1e-12).y


def test_lorenz_follows_the_plain_ode_for_several_characteristic_times():
    # tau = 30 machine seconds is t = 3 of the Lorenz system: some four turns about the attractor
    r = load_dda(EXAMPLES / "lorenz.dda").run(until=30, samples=3001)
    x, y, z = _lorenz(r.t)
    for name, exact, scale in (("X", x, 20), ("Y", y, 30), ("Z", z, 50)):
        assert np.max(np.abs(r.traces[name] - exact / scale)) < 1e-3, name
    assert r.overloads == []


# -- the rule of each element ---------------------------------------------------------------------
def test_int_starts_at_its_ic_and_integrates_the_negated_sum():
    r = run("dt = const(0.01)\nr = int(-0.1, dt, 0.3)\nh = int(0, dt, -0.2)\n", 2.0)
    assert r.final["r"] == pytest.approx(0.3 + 0.1 * 2.0, abs=1e-9)  # r' = -(-0.1)
    assert r.final["h"] == pytest.approx(-0.2, abs=1e-12)  # nothing to integrate: holds its IC


def test_sum_and_neg_invert_and_coefficients_are_exact():
    text = """
dt = const(0.01)
t = int(-1, dt, 0)            # t' = 1: a time base
s = sum(t, mult(2, t), 0.25)  # -(3 t + 0.25)
n = neg(t)
h = mult(0.5, t)
m = mult(-3, t)
b = mult(2.5, t)
q = div(t, 4)
p = mult(t, t)
c = mult(t, t, 2)
"""
    r = run(text, 0.8)
    t = 0.8
    expected = {"s": -(3 * t + 0.25), "n": -t, "h": 0.5 * t, "m": -3 * t, "b": 2.5 * t, "q": t / 4, "p": t * t, "c": 2 * t * t}
    for name, value in expected.items():
        assert r.final[name] == pytest.approx(value, abs=1e-9), name


def test_a_different_dt_is_a_faster_integrator():
    # PyAnalog's C++ simulation steps each integrator by its own dt: with dt_b = 2 dt_a, b runs twice as fast
    r = run("a = int(-1, 0.01, 0)\nb = int(-1, 0.02, 0)\n", 1.5)
    assert (r.final["a"], r.final["b"]) == (pytest.approx(1.5), pytest.approx(3.0))


def test_constants_come_from_the_reference_buses():
    text = "dt = const(0.1)\none = const(1)\nc = const(0.25)\nhalf = mult(0.5, one)\ny = sum(c)\nz = int(c, dt, 0)\n"
    b = read_dda(text, "/tmp/c.dda")
    refs = [el for el in b.elements if el.kind == "ref"]
    assert [el.output for el in refs] == ["one"]  # the first const(1) is the +1 bus
    r = b.run(until=2.0)
    assert r.final == {"half": pytest.approx(0.5), "y": pytest.approx(-0.25), "z": pytest.approx(-0.5)}
    assert [ch.name for ch in b.channels] == ["half", "y", "z"]  # constants are settings, not channels


def test_locations_point_into_the_dda_file(tmp_path):
    path = tmp_path / "loop.dda"
    path.write_text("dt = const(0.1)\na = sum(b)\nb = neg(a)\n")
    with pytest.raises(DiagnosticsError) as err:
        load_dda(path).compile()
    assert "algebraic loop" in err.value.message
    assert err.value.location.path == str(path) and err.value.location.line in (2, 3)


# -- what is refused ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, match, line",
    [
        ("x = abs(y)\ny = int(x, 0.1, 0)\nz = exp(y)\n", r"lack.*abs \(line 1\); exp \(line 3\)", 1),
        ("y = int(x, 0.1, 0)\nx = div(y, y, y)\n", r"div\(\) takes two arguments, found 3", 2),
        ("y = int(w, 0.1, 0)\n", r"w is used but never defined", 1),
        ("y = int(y, 0.1, 0)\ny = neg(y)\n", r"y is defined twice \(first at line 1\)", 2),
        ("y = int(y, 0.1, 0)\ny + 1\n", r"expected an assignment", 2),
        ("y = int(y, 0.1)\n", r"int\(\) needs at least int\(input, dt, ic\)", 1),
        ("y = int(y, y, 0)\n", r"dt of int\(\) must be a constant", 1),
        ("y = int(y, -0.1, 0)\n", r"expected a positive time step", 1),
        ("y = int(y, 0.1, 0)\nx = os.system(y)\n", r"expected an element name", 2),
        ("import os\n", r"expected an assignment", 1),
        ("y = int(x=1)\n", r"positional", 1),
        ("y = int(-y, 0.1, 0)\n", r"write neg", 1),
        ("_y = int(_y, 0.1, 0)\n", r"named with an ASCII letter", 1),
        ("y = int(y, 0.1, 0\n", r"cannot read DDA", 1),
        ("y = int('a', 0.1, 0)\n", r"is not a number", 1),
        ("c = const(y)\ny = int(c, 0.1, 0)\n", r"const\(\) takes a number", 1),
    ],
)
def test_refusals_name_the_line(text, match, line):
    with pytest.raises(ParseError, match=match) as err:
        read_dda(text, "/tmp/bad.dda")
    assert err.value.location.line == line
    assert str(err.value).startswith(f"/tmp/bad.dda:{line}")


def test_nothing_in_a_program_is_executed(tmp_path):
    marker = tmp_path / "touched"
    with pytest.raises(ParseError, match="is not a number"):  # strings are no DDA
        read_dda(f"y = open({str(marker)!r}, 'w')\n", "/tmp/evil.dda")
    with pytest.raises(ParseError, match=r"lack or DDA does not define: __import__ \(line 1\); open \(line 2\)"):
        read_dda("x = __import__(os)\ny = open(marker, w)\n", "/tmp/evil.dda")
    assert not marker.exists()


def test_profile_with_too_few_multipliers_names_them():
    products = "\n".join(f"p{i} = mult(x, x)" for i in range(13))
    text = f"dt = const(0.1)\nx = int(-0.01, dt, 0)\n{products}\n"
    from analogsim.interop import fit_profile

    board = read_dda(text, "/tmp/many.dda", profile="reac")
    with pytest.raises(DiagnosticsError, match=r"needs 13 multiplier elements \(M1, M2, .*\); profile reac has 12"):
        fit_profile(board, "reac")
    assert any("13 multiplier" in d.message for d in board.lint())


def test_reac_profile_realizes_coefficients_as_pots():
    board = load_dda(EXAMPLES / "damped.dda", profile="reac")
    assert board.profile == "reac"
    assert not [d for d in board.lint() if d.severity == "error"]  # every gain is 1 or 10
    assert {i.gain for el in board.elements for i in el.inputs} <= {1.0, 10.0}
    r = board.run(until=10, samples=1001)
    wd = math.sqrt(4 - 0.2**2)
    x = np.exp(-0.2 * r.t) * (0.5 * np.cos(wd * r.t) + 0.5 * 0.2 / wd * np.sin(wd * r.t))
    assert np.max(np.abs(r.traces["x"] - x)) < 1e-3


# -- writing: every shipped board that DDA expresses comes back equal ------------------------------
_EXPRESSIBLE = {"int", "sum", "inv", "pot", "mul", "ref", "res", "hg"}


@pytest.mark.parametrize("path", sorted(BOARDS.glob("*.board")), ids=lambda p: p.stem)
def test_export_import_round_trips_every_shipped_board(path):
    board = analogsim.load(path)
    nets = set(board.drivers())
    lacking = [el.designator for el in board.elements if el.kind not in _EXPRESSIBLE or (el.kind == "int" and el.param("ic") in nets)]
    if lacking or board.tables:
        with pytest.raises(ParseError, match="not expressible in DDA") as err:
            write_dda(board)
        assert all(d in err.value.message for d in lacking)
        return
    text = write_dda(board)
    assert looks_like_dda(text)
    again = read_dda(text, str(path))
    if board.includes:  # written flat: the same elements under new designators, the same run
        assert again.run(until=1.0).final == pytest.approx(board.run(until=1.0).final, abs=1e-12)
        return
    assert again == board


def _strip(text: str) -> tuple[str, dict[str, str]]:
    """The program without its annotations, and its identifier -> board net map."""
    names = {}
    for line in text.splitlines():
        m = re.match(rf"(\w+) = .*{re.escape(MARK)} \S+ (\S+)", line)
        if m:
            names[m.group(1)] = m.group(2)
    return "\n".join(line.split(MARK)[0].rstrip() for line in text.splitlines()) + "\n", names


@pytest.mark.parametrize("stem", ["harmonic_oscillator", "damped_oscillator", "balloon_coupled_ramp"])
def test_exported_code_alone_means_the_board(stem):
    """What another DDA tool reads (the code without the annotations) runs as the board does."""
    board = analogsim.load(BOARDS / f"{stem}.board")
    code, names = _strip(write_dda(board))
    heads = set(re.findall(r"(\w+)\(", code))
    assert heads <= {"const", "int", "sum", "neg", "mult"}  # PyAnalog's elements, nothing else
    until = 20.0
    ours, theirs = board.run(until=until, samples=101), read_dda(code, "/tmp/plain.dda").run(until=until, samples=101)
    for ident, net in names.items():
        if ident in theirs.nets:
            assert theirs.nets[ident][-1] == pytest.approx(ours.nets[net][-1], abs=1e-9), net


def test_an_edited_number_wins_over_the_annotated_formula():
    board = analogsim.load(BOARDS / "damped_oscillator.board")
    text = write_dda(board)
    assert "k=0.4" in text
    edited = text.replace("cx = mult(0.4, xdot)", "cx = mult(0.3, xdot)")
    again = read_dda(edited, str(BOARDS / "damped_oscillator.board"))
    assert again.element("P1").param("k") == "0.3"
    assert again.element("P2").param("k") == "0.4"


def test_export_refuses_an_ic_from_a_net_and_a_bad_dt():
    board = analogsim.loads("R1 ref one\nP1 pot a one k=0.5\nA1 int y a ic=a\nchannel y y\n", "/tmp/icnet.board")
    with pytest.raises(ParseError, match=r"A1 \(IC from net 'a'\)"):
        write_dda(board)
    with pytest.raises(AnalogsimError, match="positive time step"):
        write_dda(analogsim.load(BOARDS / "harmonic_oscillator.board"), dt=0)


# -- the command line -------------------------------------------------------------------------------
def test_run_lint_import_export_from_the_command_line(cli, tmp_path):
    prog = EXAMPLES / "harmonic.dda"
    csv_path = tmp_path / "h.csv"
    status, out, err = cli("run", prog, "--until", "6.283185307179586", "--csv", csv_path)
    assert status == 0, err
    assert csv_path.read_text().splitlines()[0] == "t [s],problem_t [t],v [1],x [1]"
    assert cli("lint", prog)[:2] == (0, "")
    board_path = tmp_path / "h.board"
    status, out, err = cli("import", prog, "-o", board_path)
    assert status == 0, err
    assert "channels v, x" in out
    assert analogsim.load(board_path) == load_dda(prog)
    status, out, err = cli("export", BOARDS / "harmonic_oscillator.board", "--to", "dda")
    assert status == 0 and read_dda(out, str(BOARDS / "harmonic_oscillator.board")) == analogsim.load(BOARDS / "harmonic_oscillator.board")


def test_command_line_errors_are_one_line(cli, tmp_path):
    bad = tmp_path / "bad.dda"
    bad.write_text("y = int(y, 0.1, 0)\nz = abs(y)\n")
    status, out, err = cli("run", bad, "--until", "1")
    assert status == 2 and err.strip().count("\n") == 0
    assert err.startswith(f"{bad}:2:5: error: DDA elements the emulated machines lack: abs (line 2)")
    status, _, err = cli("export", BOARDS / "fig25_system_function_w0p1.board", "--to", "dda")
    assert status == 2 and "F1 (fgen)" in err and "Traceback" not in err
    status, _, err = cli("import", bad, "-o", tmp_path / "x.txt")
    assert status == 2 and "ends in .board" in err


def test_files_are_told_apart_by_extension_then_content(tmp_path):
    plain = tmp_path / "program"
    plain.write_text((EXAMPLES / "harmonic.dda").read_text())
    assert detect_format(plain, plain.read_text()) == "dda"
    assert detect_format(tmp_path / "x.board") == "board"
    assert detect_format(tmp_path / "x.json") == "lucidac"
    assert [ch.name for ch in load_any(plain).channels] == ["v", "x"]
    board_text = tmp_path / "board"
    board_text.write_text((BOARDS / "harmonic_oscillator.board").read_text())
    assert load_any(board_text) == analogsim.load(BOARDS / "harmonic_oscillator.board")


@pytest.mark.parametrize(
    "text, match, line",
    [
        ("# analogsim: frobnicate 1\ny = int(y, 0.1, 0)\n", r"annotation `frobnicate`: expected one of title", 1),
        ("y = int(y, 0.1, 0)  # analogsim: A1\n", r"expected `# analogsim: DESIGNATOR NET", 1),
        ("y = int(y, 0.1, 0)  # analogsim: A1 y ic\n", r"annotation setting 'ic': expected KEY=VALUE", 1),
        ("# analogsim: title t\ny = int(y, 0.1, 0)  # analogsim: A1 y=z\n", r"expected its output net after the kind, found 'y=z'", 2),
        ("# analogsim: param a = 1 +\ny = int(y, 0.1, 0)\n", r"cannot read expression", 1),
    ],
)
def test_annotation_errors_name_their_line(text, match, line):
    with pytest.raises(AnalogsimError, match=match) as err:
        read_dda(text, "/tmp/note.dda")
    assert err.value.location.line == line


def test_a_signal_negated_twice_shares_one_sign_changer():
    board = read_dda("dt = const(0.1)\nv = int(x, dt, 0)\nx = int(neg(v), dt, 0.5)\nw = sum(neg(v), x)\n", "/tmp/n.dda")
    assert [el.output for el in board.elements if el.kind == "inv"] == ["-v"]


# -- sin and cos: the servo resolver --------------------------------------------------------------
def test_sin_and_cos_are_resolvers_and_a_pendulum_swings_with_its_period():
    from scipy.special import ellipk

    # w' = -sin(theta), theta' = w from 150 degrees: the period is 4 K(sin^2 75 deg)
    text = "dt = const(0.01)\nw = int(sin(theta), dt, 0)\ntheta = int(neg(w), dt, 2.6179938779914944)\nc = cos(mult(0.5, theta))\n"
    board = read_dda(text, "/tmp/pendulum.dda")
    s1, s2 = (el for el in board.elements if el.kind == "res")
    assert (s1.designator, s1.param("fn"), s1.param("range")) == ("S1", "sin", "1")
    assert (s2.param("fn"), s2.param("range"), s2.inputs[0].net) == ("cos", "0.5", "theta")
    r = board.run(until=23, samples=23001)
    theta = r.traces["theta"]
    i = np.nonzero((theta[:-1] > 0) & (theta[1:] <= 0))[0]
    down = r.t[i] - theta[i] * (r.t[i + 1] - r.t[i]) / (theta[i + 1] - theta[i])
    assert np.diff(down) == pytest.approx(4 * ellipk(math.sin(math.radians(75)) ** 2), rel=1e-4)
    np.testing.assert_allclose(r.traces["c"], np.cos(0.5 * theta), atol=1e-12)


def test_a_resolvers_excited_rotor_is_written_and_read_as_a_product():
    board = analogsim.loads(
        "title rotor\nR1 ref one\nP1 pot k one k=0.1\nA1 int -h k ic=0\nP2 pot r one k=0.5\n"
        "S1 res c -h r fn=cos range=pi/2\nchannel c c\n", "/tmp/rotor.board")
    text = write_dda(board)
    assert "c = mult(r, cos(mult(1.5707963267948966, neg_h)))" in text
    assert read_dda(text, "/tmp/rotor.board") == board
    code, _ = _strip(text)
    plain = read_dda(code, "/tmp/rotor.dda")
    assert plain.run(until=5).final["c"] == pytest.approx(board.run(until=5).final["c"], abs=1e-12)


# -- a fault deeper in the file is reported where it is ----------------------------------------------
_PROGRAM = "dt = const(0.001)\n\nv = int(mult(0.4, v), mult(4, x), dt, 0)\nx = int(neg(v), dt, 0.5)\n"


@pytest.mark.parametrize(
    "extra, message, line, col",
    [
        ("z = " + "-" * 100_000 + "x", "nested too deeply", 6, None),
        ("z = mult(x, " + "+".join(["1"] * 30_000) + ")", "nested too deeply", 6, None),
        ("z = mult(" + "9" * 5000 + ", x)", "a number of 5000 digits, more than the", 6, 10),
        ("z = neg(x", "'(' was never closed", 6, 8),
    ],
)
def test_a_fault_deep_in_the_file_names_its_line_and_column(extra, message, line, col):
    """DDA errors said line 1 (a program nested too deeply) or column 0 (Python's limit on digits)."""
    with pytest.raises(ParseError) as info:
        read_dda(_PROGRAM + "\n" + extra + "\n", "p.dda")
    err = info.value
    assert message in err.message and "sys.set_int_max_str_digits" not in err.message
    assert (err.line, err.col) == (line, col)


def test_too_many_statements_names_the_first_beyond_the_limit():
    from analogsim.io.grammar import MAX_STATEMENTS

    text = _PROGRAM + "".join(f"z{i} = neg(x)\n" for i in range(MAX_STATEMENTS))
    with pytest.raises(ParseError, match=f"more than {MAX_STATEMENTS} statements") as info:
        read_dda(text, "p.dda")
    assert info.value.line == MAX_STATEMENTS + 2  # the three statements above, the blank line among them


# -- div by a signal and sqrt: high-gain amplifiers -------------------------------------------------
def test_div_by_a_signal_and_sqrt_are_high_gain_amplifiers():
    # y = 0.5 + t/10, z = 0.3/y, r = sqrt(y)
    text = ("dt = const(0.01)\nhalf = const(0.5)\ny = int(neg(mult(0.1, one)), dt, 0.5)\none = const(1)\n"
            "z = div(mult(0.3, one), y)\nr = sqrt(y)\n")
    board = read_dda(text, "/tmp/implicit.dda")
    kinds = sorted(el.kind for el in board.elements)
    assert kinds.count("hg") == 2 and kinds.count("mul") == 2
    r = board.run(until=5, samples=51)
    y = 0.5 + r.t / 10
    np.testing.assert_allclose(r.traces["y"], y, atol=1e-12)
    np.testing.assert_allclose(r.traces["z"], 0.3 / y, atol=1e-12)
    np.testing.assert_allclose(r.traces["r"], np.sqrt(y), atol=1e-12)


def test_a_high_gain_amplifier_dda_cannot_spell_is_refused():
    board = analogsim.loads("R1 ref x\nA1 hg z x z*2\nchannel z z\n", "/tmp/hg.board")
    with pytest.raises(ParseError, match=r"A1 \(hg: its feedback is not one multiplier"):
        write_dda(board)
