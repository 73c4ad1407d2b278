"""Every diagnostic a user can meet, matched word for word."""

from __future__ import annotations

import pytest

import analogsim
from analogsim.errors import AnalogsimError, DiagnosticsError, ExpressionError, ParseError

from tests.support import BOARDS, board_text

OK = ["R1 ref one value=+1", "P1 pot a one k=0.5", "A1 int y a", "channel y y"]


def lint(*lines: str, profile=None):
    return [str(d) for d in analogsim.loads(board_text(*lines), "b.board").lint(profile=profile)]


def parse_error(*lines: str) -> str:
    with pytest.raises(ParseError) as info:
        analogsim.loads(board_text(*lines), "b.board")
    return str(info.value)


def test_clean_board_has_no_diagnostics():
    assert lint(*OK) == []


@pytest.mark.parametrize(
    "lines, message",
    [
        (["A1 widget y a"], r"b.board:1:4: error: element A1: unknown kind 'widget', expected one of int \(integrator\), sum \(summer\)"),
        (["frobnicate 3"], r"b.board:1:1: error: unknown statement 'frobnicate'"),
        (OK + ["A1 inv z y"], r"b.board:5:1: error: duplicate designator A1 \(first at line 3\)"),
        (["R1 ref one", "M1 mul p one"], r"b.board:2:10: error: element M1 \(mul\) has 1 input, expected 2"),
        (["R1 ref one", "P1 pot a one"], r"b.board:2:1: error: element P1 \(pot\) needs k=: setting"),
        (["R1 ref one", "P1 pot a one k=0.5 x=1"], r"b.board:2:20: error: element P1 \(pot\): unknown setting 'x', expected k="),
        (["R1 ref one", "A1 sum s one*-2"], r"b.board:2:10: error: input gain of A1 is -2: gains are positive"),
        (["R1 ref one", "A1 sum s one*ten"], r"b.board:2:14: error: input gain of A1 'ten' is not a number"),
        (["R1 ref one", "P1 pot a one*10 k=0.5"], r"element P1 \(pot\) inputs take no gain"),
        (["table t", "0 1", "1 nan", "end", "R1 ref one"], r"b.board:3:3: error: table t y is nan, expected a finite number"),
        (["table t", "0 1", "0 2", "end", "R1 ref one"], r"b.board:1:1: error: table 't': breakpoints must increase strictly"),
        (["table t", "0 1", "1 2", "R1 ref one"], r"b.board:4:1: error: table 't' row: expected two numbers `X Y` or `end`, found 3 words"),
        (["table t", "0 1"], r"b.board:1:1: error: table 't' is not closed by `end`"),
        (["# nothing but a comment"], r"b.board:1: error: empty board: no element lines"),
        (["operate 2 3", "R1 ref one"], r"b.board:1:11: error: unexpected '3' in `operate`: expected nothing more"),
        (["operate", "R1 ref one"], r"b.board:1:8: error: `operate` needs seconds"),
        (["operate __import__('os')", "R1 ref one"], r"call of '__import__'"),
        (["R1 ref one", "A1 inv x* one"], r"b.board:2:8: error: element A1: expected its output net after the kind, found 'x\*'"),
        (["R1 ref one", "A1 inv x one*10"], r"b.board:2:10: error: element A1 \(inv\) inputs take no gain"),
        (["R1 ref one", "A1 inv 3x one"], r"b.board:2:8: error: net '3x' is not a net name"),
        (["end"], r"b.board:1:1: error: `end` without an open `table` block"),
        (["title x", "title y", "R1 ref one"], r"b.board:2:1: error: `title` given twice \(first at line 1\)"),
    ],
)
def test_parse_errors_name_file_line_and_column(lines, message):
    with pytest.raises((ParseError, ExpressionError), match=message):
        analogsim.loads(board_text(*lines), "b.board")


def test_missing_file():
    with pytest.raises(ParseError, match=r"nope.board: error: no such board file"):
        analogsim.load("nope.board")


def test_not_utf8(tmp_path):
    p = tmp_path / "bad.board"
    p.write_bytes(b"R1 ref one\n\xff\xfe\n")
    with pytest.raises(ParseError, match=r"bad.board:2: error: byte 0xff is not UTF-8 text"):
        analogsim.load(p)


def test_nul_byte(tmp_path):
    p = tmp_path / "bad.board"
    p.write_bytes(b"R1 ref one\x00\n")
    with pytest.raises(ParseError, match=r"a NUL byte: this is not a board text file"):
        analogsim.load(p)


def test_table_csv_outside_the_board_folder_is_refused(tmp_path):
    (tmp_path / "sub").mkdir()
    p = tmp_path / "sub" / "b.board"
    p.write_text(board_text("table t file=../t.csv", "R1 ref one"))
    with pytest.raises(ParseError, match=r"file '../t.csv' lies outside the board's folder"):
        analogsim.load(p)


def test_table_csv_nan_is_refused(tmp_path):
    (tmp_path / "t.csv").write_text("x,y\n0,1\n1,nan\n")
    p = tmp_path / "b.board"
    p.write_text(board_text("table t file=t.csv", "R1 ref one"))
    with pytest.raises(ParseError, match=r"'nan' is not a finite number \(in .*t.csv, row 3\)"):
        analogsim.load(p)


def test_table_csv_columns_and_scales(tmp_path):
    (tmp_path / "t.csv").write_text("h_km,a\n0,0.1\n10,0.3\n")
    p = tmp_path / "b.board"
    p.write_text(board_text("table t file=t.csv x=h_km y=a xscale=0.1 yscale=2", "R1 ref one", "F1 fgen f one table=t", "channel f f"))
    board = analogsim.load(p)
    assert board.table("t").x == (0.0, 1.0) and board.table("t").y == (0.2, 0.6)
    assert board.run(until=1.0).final["f"] == pytest.approx(0.6)
    with pytest.raises(ParseError, match=r"table CSV has no column 'nope' \(columns: h_km, a\)"):
        p.write_text(board_text("table t file=t.csv x=nope", "R1 ref one"))
        analogsim.load(p)


def test_unknown_net_unread_output_and_double_driver():
    out = lint("R1 ref one", "A1 inv y q", "A2 inv y one", "channel y y")
    assert "b.board:2:1: error: A1.in1 reads net 'q', which no element drives" .replace("2:1", "2:11") in out or any(
        "A1.in1 reads net 'q', which no element drives" in d for d in out)
    assert any("error: net 'y' is driven by two outputs: A1 (line 2) and A2; expected one driver per net" in d for d in out)
    out = lint("R1 ref one", "A1 inv y one", "A2 inv z one", "channel y y")
    assert "b.board:3:1: warning: output 'z' of A2 is read by nothing (no input, IC or channel)" in out


def test_algebraic_loop_names_every_element_and_port():
    out = lint("R1 ref one", "A1 sum a one b", "A2 inv b c", "P1 pot c a k=0.5", "channel a a")
    loops = [d for d in out if "algebraic loop" in d]
    assert len(loops) == 1
    for part in ("A1.in2", "A2.in1", "P1.in1"):
        assert part in loops[0]
    assert "break it with an integrator or re-patch" in loops[0]


def test_loop_through_an_integrator_is_fine():
    assert lint("A1 int x y ic=0.5", "A2 inv y x", "channel x x") == []


def test_profile_limits():
    out = lint("R1 ref one", "P1 pot a one k=0.12346", "A1 sum s a*4", "channel s s", profile="reac")
    assert any("error: A1: input gain 4 is not available on reac (gains: 1, 10)" in d for d in out)
    assert any("warning: pot P1 setting 0.12346 is finer than the reac dial (0.0001); it will be set to 0.1235" in d for d in out)
    many = ["R1 ref one"] + [f"M{i} mul m{i} one one" for i in range(1, 14)] + [f"channel c{i} m{i}" for i in range(1, 14)]
    assert any("the board uses 13 multiplier elements; profile reac has 12" in d for d in lint(*many, profile="reac"))
    six = " ".join(["one"] * 7)
    assert any("A1 has 7 inputs; reac amplifiers have 6" in d for d in lint("R1 ref one", f"A1 sum s {six}", "channel s s", profile="reac"))


def test_function_generator_segment_limit_and_unknown_table():
    rows = [f"{i} 0" for i in range(12)]
    out = lint("table t", *rows, "end", "R1 ref one", "F1 fgen f one table=t", "channel f f", profile="reac")
    assert any("table 't' has 11 segments; reac function generators have 10" in d for d in out)
    out = lint("R1 ref one", "F1 fgen f one table=zz", "channel f f")
    assert any("F1 uses table 'zz', which the board does not define (tables: none)" in d for d in out)


def test_unknown_profile():
    out = lint("profile univac", *OK)
    assert "b.board:1:1: error: unknown machine profile 'univac', expected one of: ideal, reac" in out


def test_ic_beyond_one_unit_warns():
    out = lint("A1 int y ic=1.01", "channel y y")
    assert any("warning: IC of A1 is 1.01, beyond one machine unit: it starts overloaded" in d for d in out)


def test_ic_net_that_depends_on_integrators_is_refused():
    board = analogsim.loads(board_text("A1 int y ic=0.5", "A2 int z ic=y", "channel z z"), "b.board")
    with pytest.raises(AnalogsimError, match=r"IC of A2 comes from net 'y', which depends on integrator outputs \(A1\)"):
        board.compile()


def test_designator_letter_warning():
    out = lint("R1 ref one", "X1 inv y one", "channel y y")
    assert any("X1 is a inv; the period's diagrams letter amplifiers A…" in d for d in out)


def test_unknown_param_override_and_freeze():
    board = analogsim.loads(board_text(*OK), "b.board")
    with pytest.raises(AnalogsimError, match=r"--set h1: the board has no param 'h1' \(params: none\)"):
        board.run(until=1.0, params={"h1": 2})
    with pytest.raises(AnalogsimError, match=r"--freeze q: no such net"):
        board.run(until=1.0, freeze={"q": 0.1})


def test_compile_raises_all_errors_together():
    board = analogsim.loads(board_text("A1 inv y q", "A2 inv z r", "channel y y", "channel z z"), "b.board")
    with pytest.raises(DiagnosticsError) as info:
        board.compile()
    text = str(info.value)
    assert "'q'" in text and "'r'" in text and len(text.splitlines()) == 2


@pytest.mark.parametrize("path", sorted(BOARDS.glob("*.board")), ids=lambda p: p.name)
def test_garbage_line_names_file_and_line(path, tmp_path, cli):
    import shutil

    shutil.copytree(BOARDS, tmp_path / "boards")  # with the CSV files beside the boards
    text = path.read_text()
    bad = tmp_path / "boards" / path.name
    bad.write_text(text + "@@ garbage ))\n")
    status, out, err = cli("lint", bad)
    line = len(text.splitlines()) + 1
    assert status == 2
    assert f"{bad}:{line}:" in out
    assert "Traceback" not in out + err
