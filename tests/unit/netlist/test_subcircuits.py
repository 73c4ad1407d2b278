"""Subcircuits: `include PREFIX BLOCK.board NET=NET PARAM=FORMULA`, flattened when read."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim
from analogsim.errors import AnalogsimError, ParseError
from analogsim.netlist import grammar as g

from tests.support import ROOT

EXAMPLE = ROOT / "examples" / "subcircuits" / "two_oscillators.board"

OSCILLATOR = """\
title oscillator block x'' = -w^2 x
param w = 1
param x0 = 0.5
P1  pot  wx    x      k=w
A1  int  v     wx     ic=0
P2  pot  wv    v      k=w
A2  int  -x    wv     ic=-x0
A3  inv  x     -x
channel x x
"""


def write(folder, name, text):
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_two_instances_of_one_block_against_the_closed_forms():
    board = analogsim.load(EXAMPLE)
    r = board.run(samples=801)
    assert np.max(np.abs(r.traces["x1"] - 0.5 * np.cos(r.t))) < 1e-6
    assert np.max(np.abs(r.traces["x2"] - 0.25 * np.cos(0.5 * r.t))) < 1e-6
    assert np.max(np.abs(r.traces["s"] * -1 - (r.traces["x1"] + r.traces["x2"]))) < 1e-9
    assert np.max(np.abs(r.traces["v1"] + 0.5 * np.sin(r.t))) < 1e-6  # a block's inner net, X1.v
    assert board.lint() == []  # no letter warning for X1.A1, nothing unread


def test_flattened_names_params_and_set():
    board = analogsim.load(EXAMPLE)
    assert [el.designator for el in board.elements][:5] == ["X1.P1", "X1.A1", "X1.P2", "X1.A2", "X1.A3"]
    assert board.element("X1.A3").output == "x1" and board.element("X1.A1").output == "X1.v"
    assert board.element("X2.A2").param("ic") == "-X2_x0"
    assert {p.name: p.expr.text for p in board.params} == {"slow": "0.5", "X1_w": "1", "X1_x0": "0.5", "X2_w": "slow", "X2_x0": "0.25"}
    r = board.run(until=math.pi, params={"X2_w": 1.0})  # --set X2_w=1
    assert r.final["x2"] == pytest.approx(0.25 * math.cos(math.pi), abs=1e-8)


def test_load_write_load_keeps_the_include_statement():
    board = analogsim.load(EXAMPLE)
    text = board.write()
    assert "include X1 blocks/oscillator.board x=x1" in text
    assert "include X2 blocks/oscillator.board x=x2 w=slow x0=0.25" in text
    assert "X1.A1" not in text and "pot" not in text  # the flattened elements are not written
    assert analogsim.loads(text, str(EXAMPLE)) == board


def test_blocks_nest_and_prefixes_compose(tmp_path):
    write(tmp_path, "blocks/osc.board", OSCILLATOR)
    write(tmp_path, "blocks/pair.board", "include Y1 osc.board x=a w=0.5\ninclude Y2 osc.board x=b\nA1 sum s a b\n")
    top = write(tmp_path, "top.board", "include X1 blocks/pair.board s=s\nA1 inv ms s\nchannel ms ms\n")
    board = analogsim.load(top)
    assert "X1.Y1.A2" in {el.designator for el in board.elements}
    assert {"X1_Y1_w", "X1_Y2_x0"} <= {p.name for p in board.params}
    r = board.run(until=1.0)
    assert r.final["ms"] == pytest.approx(0.5 * math.cos(0.5) + 0.5 * math.cos(1.0), abs=1e-8)


@pytest.mark.parametrize(
    "top, match",
    [
        ("include X1 blocks/osc.board\nA1 inv y X1.x\n", None),  # fine: every block net is its own
        ("include X1 nowhere.board\nA1 inv y X1.x\n", r"include X1: no such block file \(nowhere.board\)"),
        ("include X1 ../outside.board\nA1 inv y X1.x\n", r"lies outside the board's folder"),
        ("include X1 blocks/osc.board q=y\nA1 inv y X1.x\n", r"has no param or net 'q' \(params: w, x0; nets: "),
        ("include X1 blocks/osc.board\ninclude X1 blocks/osc.board\nA1 inv y X1.x\n", r"prefix X1 used twice \(first at line 1\)"),
        ("include 1X blocks/osc.board\nA1 inv y x\n", r"prefix '1X' is not a name"),
        ("include X1\nA1 inv y x\n", r"needs a prefix and a block file"),
        ("include X1 blocks/osc.board w\nA1 inv y X1.x\n", r"expected NET=NET or PARAM=FORMULA"),
        ("include X1 blocks/osc.board w=1 w=2\nA1 inv y X1.x\n", r"w= given twice"),
        ("param X1_w = 3\ninclude X1 blocks/osc.board\nA1 inv y X1.x\n", r"param 'X1_w' is already defined"),
        ("include X1 blocks/osc.board w=2*(\nA1 inv y X1.x\n", r"cannot read expression"),
    ],
)
def test_include_errors_name_the_line(tmp_path, top, match):
    write(tmp_path, "blocks/osc.board", OSCILLATOR)
    write(tmp_path, "../outside.board", OSCILLATOR)
    path = write(tmp_path, "top.board", top)
    if match is None:
        analogsim.load(path)
        return
    with pytest.raises(AnalogsimError, match=match) as err:  # ParseError, or ExpressionError for a formula
        analogsim.load(path)
    assert err.value.location.path == str(path)


def test_a_block_input_must_be_connected(tmp_path):
    write(tmp_path, "gain.board", "P1 pot y u k=g\nparam g = 0.5\n")
    path = write(tmp_path, "top.board", "R1 ref one\ninclude X1 gain.board\nchannel y X1.y\n")
    with pytest.raises(ParseError, match=r"reads 'u', which it does not drive; connect it .*\(u=NET\)") as err:
        analogsim.load(path)
    assert err.value.location.line == 2
    path.write_text("R1 ref one\ninclude X1 gain.board u=one g=0.25\nchannel y X1.y\n")
    assert analogsim.load(path).run(until=1.0).final["y"] == pytest.approx(0.25)


def test_include_cycles_and_depth_are_refused(tmp_path):
    write(tmp_path, "a.board", "include B b.board\nA1 inv y x\nR1 ref x\n")
    write(tmp_path, "b.board", "include A a.board\nR1 ref z\n")
    with pytest.raises(ParseError, match=r"include cycle a.board -> b.board -> a.board"):
        analogsim.load(tmp_path / "a.board")
    for n in range(g.MAX_INCLUDE_DEPTH + 2):
        write(tmp_path, f"d{n}.board", f"include D d{n + 1}.board\nR1 ref x\n")
    write(tmp_path, f"d{g.MAX_INCLUDE_DEPTH + 2}.board", "R1 ref x\n")
    with pytest.raises(ParseError, match=rf"nested more than {g.MAX_INCLUDE_DEPTH} deep"):
        analogsim.load(tmp_path / "d0.board")


def test_an_error_inside_a_block_names_the_block_file(tmp_path):
    write(tmp_path, "bad.board", "A1 int y x ic=0\nA2 frob z y\n")
    path = write(tmp_path, "top.board", "R1 ref x\ninclude X1 bad.board x=x\n")
    with pytest.raises(ParseError, match="unknown kind 'frob'") as err:
        analogsim.load(path)
    assert err.value.location.path == str(tmp_path / "bad.board") and err.value.location.line == 2


def test_a_check_finding_in_a_block_names_the_instance(tmp_path):
    write(tmp_path, "blocks/osc.board", OSCILLATOR)
    path = write(tmp_path, "top.board", "include X1 blocks/osc.board w=3\nA1 inv y X1.x\nchannel y y\n")
    messages = [d.message for d in analogsim.load(path).lint() if d.severity == "error"]
    assert any("pot X1.P1 setting k=3 is above 1" in m for m in messages)


def test_the_grammar_table_has_the_include_row():
    rule = g.STATEMENTS["include"]
    assert rule.form == "include PREFIX PATH [BINDINGS…]"
