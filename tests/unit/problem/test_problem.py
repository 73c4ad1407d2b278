"""Problem files: the grammar, the checks across statements, tables, the right-hand side."""

from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analogsim.errors import AnalogsimError, ExpressionError, ParseError, ProblemError
from analogsim.problem import (
    STATEMENTS,
    format_problem,
    load_problem,
    parse_problem,
)
from analogsim.problem.grammar import FIELD_TYPES, field_types_markdown, rules_markdown
from analogsim.problem.names import call_name, derivative_name, display_name, split_name

ROOT = Path(__file__).resolve().parents[3]
BOARDS = ROOT / "patchboards"
DOC = ROOT / "docs" / "problem-format.md"

HEAD = "independent t unit=s from=0 to=1\n"


def parse(body: str, head: str = HEAD, **kw):
    return parse_problem(head + body, "p.problem", **kw)


# -- the shipped problems -----------------------------------------------------


def test_harmonic_oscillator_file():
    p = load_problem(BOARDS / "harmonic_oscillator.problem")
    ind = p.independent
    assert (ind.name, ind.unit, ind.start) == ("t", "s", 0.0)
    assert ind.stop == pytest.approx(20 * math.pi, rel=1e-15)
    x = p.variables["x"]
    assert x.order == 2 and x.unit == "m"
    assert x.maxima[0] == 1.0 and x.maxima[1] == 1.0
    assert x.initial == (0.5, 0.0)
    assert p.state_names() == ["x", "x'"]
    assert p.equations["x"].text == "-x"


def test_damped_oscillator_file():
    p = load_problem(BOARDS / "damped_oscillator.problem")
    assert dict(p.params) == {"m": 1.0, "c": 0.4, "k": 4.0}
    x = p.variables["x"]
    assert dict(x.maxima) == {0: 1.0, 1: 1.0, 2: 2.0}
    assert x.initial == (0.5, 0.0)
    assert (p.independent.start, p.independent.stop) == (0.0, 20.0)
    assert p.units() == {"t": "s", "x": "m", "x'": "m/s", "x''": "m/s^2"}
    assert p.title == "Damped mass-spring oscillator"


# -- the grammar table and its documentation ----------------------------------


def test_doc_shows_the_grammar_table():
    text = DOC.read_text(encoding="utf-8")
    block = re.search(r"<!-- rules:begin -->\n(.*?)\n<!-- rules:end -->", text, re.S).group(1)
    assert block == rules_markdown()
    assert field_types_markdown() in text


def test_every_rule_documented_and_typed():
    for keyword, rule in STATEMENTS.items():
        assert rule.keyword == keyword and rule.doc and rule.example.startswith(keyword)
        for f in (*rule.head, *rule.options, *([rule.value] if rule.value else [])):
            assert f.type in FIELD_TYPES and f.doc


def test_every_rule_example_parses():
    # each example, completed into a whole problem
    fill = {
        "title": HEAD + "var x\neq x' = 1\n",
        "independent": "var x\neq x' = 1\n",
        "param": HEAD + "var x\neq x' = w\n",
        "var": HEAD + "eq x' = 1\n",
        "max": HEAD + "var x\neq x'' = -x\n",
        "init": HEAD + "var x\neq x'' = -x\n",
        "function": HEAD + "var x\neq x' = u(t)\n",
        "eq": HEAD + "param zeta = 0.1\nparam w = 1\nfunction u(t) = 0\nvar x\n",
        "output": HEAD + "var x\neq x'' = -x\n",
    }
    for keyword, rule in STATEMENTS.items():
        if keyword == "table":
            continue  # needs its CSV file; see test_csv_table_by_column_names
        parse_problem(rule.example + "\n" + fill[keyword], "example.problem")


def test_full_example_in_doc_parses():
    text = DOC.read_text(encoding="utf-8")
    example = re.search(r"```problem\n(.*?)```", text, re.S).group(1)
    p = parse_problem(example, "example.problem")
    assert list(p.tables) == ["ks"] and list(p.functions) == ["u"]
    assert p.breakpoints().tolist() == [4.0, 8.0]
    assert p.params["c"] == pytest.approx(2 * 0.05 * math.sqrt(16))


# -- statements ----------------------------------------------------------------


def test_statements_are_frozen_and_located():
    p = parse("param k = 2   # comment\n\n  var x unit=m max=2*k\neq x' = -k*x\n")
    param, var, eq = p.statements[1:]
    with pytest.raises(dataclasses.FrozenInstanceError):
        param.name = "j"
    assert (param.path, param.line, param.col) == ("p.problem", 2, 1)
    assert (var.line, var.col) == (4, 3)
    assert var.at("max").col == 20
    assert eq.value.location.col == 9
    assert p.variables["x"].max == 4.0


def test_comments_spaces_and_order_are_free():
    p = parse_problem(
        "eq x'' = -w**2 * x   # any order\n"
        "var x max = 1\n"
        "init x'=1\n"
        "param w=3\n"
        "independent t from = 0 to = 2 * pi\n",
        "p.problem",
    )
    assert p.independent.stop == pytest.approx(2 * math.pi)
    assert p.variables["x"].initial == (0.0, 1.0)
    assert p.params["w"] == 3.0


def test_equal_statements_compare_equal_whatever_their_place():
    a = parse("var x\neq x' = -x\n").statements
    b = parse_problem("\n\n# moved\n" + HEAD + "var x\neq x' =   -x\n", "q.problem").statements
    assert a == b


def test_title_default_empty():
    assert parse("var x\neq x' = 1\n").title == ""
    assert parse("title  A  problem # note\nvar x\neq x' = 1\n").title == "A  problem"


def test_any_order_and_several_variables():
    p = parse("var x\nvar y\nvar z\neq z' = x\neq x''' = -y - x''\neq y' = x' - t\ninit x'' = 2\n")
    assert [v.order for v in p.variables.values()] == [3, 1, 1]
    assert p.state_names() == ["x", "x'", "x''", "y", "z"]
    assert p.state_keys() == ["x", "x__d1", "x__d2", "y", "z"]
    assert p.trace_names() == ["x", "x'", "x''", "x'''", "y", "y'", "z", "z'"]
    assert p.initial_state().tolist() == [0.0, 0.0, 2.0, 0.0, 0.0]
    assert p.state_index("y") == 3
    assert p.variables["x"].maxima == {0: None, 1: None, 2: None, 3: None}


def test_equations_use_rewritten_names():
    p = parse("param a = 2\ntable g\n0 0\n1 1\nend\nvar x\neq x'' = -a*x' - x + g(t) + sin(t)\n")
    e = p.equations["x"]
    assert e.names == {"a", "x__d1", "x", "g__call", "t"}
    assert p.formulas["x"].text == "-a*x' - x + g(t) + sin(t)"
    assert split_name("x__d1") == ("derivative", "x", 1)
    assert split_name("g__call") == ("call", "g", 0)
    assert split_name("a") == ("name", "a", 0)
    assert derivative_name("x", 0) == "x" and derivative_name("x", 2) == "x__d2"
    assert call_name("g") == "g__call"
    assert display_name("x__d2") == "x''" and display_name("g__call", "h") == "g(h)"


def test_name_with_underscores_does_not_collide():
    p = parse("param x_d1 = 3\nvar x_\nvar x\neq x_' = x_d1\neq x' = x_\n")
    assert p.state_keys() == ["x_", "x"]
    assert split_name(derivative_name("x_", 1)) == ("derivative", "x_", 1)


def test_params_use_earlier_params_and_constants():
    p = parse("param a = 2\nparam b = a*pi + e\nvar x\neq x' = b\n")
    assert p.params["b"] == pytest.approx(2 * math.pi + math.e)


def test_with_params_recomputes_dependents():
    p = parse("param w = 2\nparam w2 = w**2\nvar x max=w\ninit x = w/2\neq x'' = -w2*x\n", head="independent t from=0 to=w\n")
    q = p.with_params(w=3)
    assert (q.params["w"], q.params["w2"]) == (3.0, 9.0)
    assert q.variables["x"].max == 3.0 and q.variables["x"].initial == (1.5, 0.0)
    assert q.independent.stop == 3.0
    assert p.params["w2"] == 4.0  # the original is unchanged
    assert q.with_params(w2=1).params == {"w": 3.0, "w2": 1.0}


@pytest.mark.parametrize(
    "override, match",
    [({"nope": 1.0}, r"cannot override 'nope': it is not a param \(the params are: w\)"),
     ({"w": float("nan")}, r"override w=nan: expected a finite number"),
     ({"w": "3"}, r"override w='3': expected a finite number")],
)
def test_with_params_refuses(override, match):
    p = parse("param w = 2\nvar x\neq x' = w\n")
    with pytest.raises(ProblemError, match=match):
        p.with_params(**override)


def test_mappings_are_read_only():
    p = parse("param w = 2\nvar x\neq x' = w\n")
    with pytest.raises(TypeError):
        p.params["w"] = 3
    with pytest.raises(TypeError):
        p.variables["x"].maxima[0] = 3


# -- tables and functions ------------------------------------------------------


def test_inline_table_constant_beyond_ends():
    p = parse("table a unit=1/s\n  0 1   # first\n  1, 3\n\n  2 0.5\nend\nvar x\neq x' = a(t)\n", head="independent t from=-1 to=1.5\n")
    a = p.tables["a"]
    x, y = a
    assert x.tolist() == [0.0, 1.0, 2.0] and y.tolist() == [1.0, 3.0, 0.5]
    assert a.corners.tolist() == [0.0, 1.0, 2.0] and a.unit == "1/s"
    assert a(np.array([-5.0, 0.5, 1.5, 9.0])).tolist() == [1.0, 2.0, 1.75, 0.5]
    assert p.breakpoints().tolist() == [0.0, 1.0]  # corners strictly inside -1 .. 1.5
    with pytest.raises(ValueError):
        x[0] = 7.0
    assert p.coefficient("a", 0.25) == pytest.approx(1.5)


def test_breakpoints_merge_tables():
    p = parse("table a\n0 1\n0.5 1\n2 1\nend\ntable b\n0.5 0\n0.7 1\nend\nvar x\neq x' = a(t) + b(t)\n")
    assert p.breakpoints().tolist() == [0.5, 0.7]


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def test_csv_table_by_column_names(tmp_path):
    _write(tmp_path, "coeffs.csv", "\ufeff# wind coefficients\naltitude_km,a0,a1\n2,0.5,0.1\n3,0.7,0.2\n5,0.6,0.3\n")
    prob = _write(tmp_path, "w.problem", "independent h unit=km from=2 to=5\ntable a0 file=coeffs.csv x=altitude_km y=a0\n"
                  "table a1 file=coeffs.csv x=1 y=3\ntable a2 file=coeffs.csv\nvar y\neq y' = -a0(h)*y + a1(h) + a2(h)\n")
    p = load_problem(prob)
    assert p.tables["a0"].y.tolist() == [0.5, 0.7, 0.6]
    assert p.tables["a1"].y.tolist() == [0.1, 0.2, 0.3]
    assert p.tables["a2"].y.tolist() == [0.5, 0.7, 0.6]  # default: first two columns
    assert p.tables["a0"].source == str((tmp_path / "coeffs.csv").resolve())
    assert p.breakpoints().tolist() == [3.0]


def test_csv_table_without_header_in_subfolder(tmp_path):
    (tmp_path / "data").mkdir()
    _write(tmp_path / "data", "g.csv", "0,1\n1,2\n")
    prob = _write(tmp_path, "g.problem", HEAD + "table g file=data/g.csv\nvar x\neq x' = g(t)\n")
    assert load_problem(prob).tables["g"].y.tolist() == [1.0, 2.0]


@pytest.mark.parametrize(
    "csv, spec, match, where",
    [
        ("h,a\n0,1\n1,nan\n", "x=h y=a", r"table 'a': y is 'nan': NaN and infinite values are not allowed", "c.csv:3:3"),
        ("h,a\n0,1\n1,inf\n", "", r"y is 'inf': NaN and infinite", "c.csv:3:3"),
        ("h,a\n0,1\n0,2\n", "", r"x = 0.0 after x = 0.0; expected strictly increasing x", "c.csv:3"),
        ("h,a\n0,1\n", "", r"table 'a' has 1 point\(s\), expected at least 2", "c.csv"),
        ("h,a\n", "", r"has no rows|has 0 point", "c.csv"),
        ("# only comments\n", "", r"'c.csv' has no rows", "c.csv"),
        ("h,a\n0,1\n1,x\n", "", r"y is 'x', expected a number", "c.csv:3:3"),
        ("h,a\n0,1\n1\n", "", r"1 column\(s\) on this line, expected at least 2", "c.csv:3"),
        ("h,a\n0,1\n1,2\n", "x=alt", r"no column 'alt' in 'c.csv'; expected one of h, a", "p.problem:2:1"),
        ("0,1\n1,2\n", "y=a", r"y=a names a column, but 'c.csv' has no header row", "p.problem:2:1"),
        ("h,a\n0,1\n1,2\n", "x=0", r"x=0: columns are numbered from 1", "p.problem:2:1"),
    ],
)
def test_csv_table_errors(tmp_path, csv, spec, match, where):
    _write(tmp_path, "c.csv", csv)
    text = HEAD + f"table a file=c.csv {spec}\nvar x\neq x' = a(t)\n"
    with pytest.raises(ParseError, match=match) as info:
        parse_problem(text, str(tmp_path / "p.problem"))
    assert str(info.value).startswith(str(tmp_path / where))


def test_csv_table_file_errors(tmp_path):
    (tmp_path / "inner").mkdir()
    _write(tmp_path, "outside.csv", "0,1\n1,2\n")
    prob = str(tmp_path / "inner" / "p.problem")
    cases = [
        ("file=missing.csv", r"table 'a': file 'missing.csv' not found"),
        ("file=../outside.csv", r"file=../outside.csv lies outside the problem file's folder"),
        ("file=/etc/hosts", r"absolute paths are not allowed"),
        ("file=.", r"file '.' not found"),
    ]
    for spec, match in cases:
        with pytest.raises(ParseError, match=match) as info:
            parse_problem(HEAD + f"table a {spec}\nvar x\neq x' = a(t)\n", prob)
        assert str(info.value).startswith(prob + ":2:1: error:")


def test_csv_symlink_out_of_folder_refused(tmp_path):
    (tmp_path / "inner").mkdir()
    _write(tmp_path, "outside.csv", "0,1\n1,2\n")
    try:
        os.symlink(tmp_path / "outside.csv", tmp_path / "inner" / "link.csv")
    except OSError:
        pytest.skip("no symbolic links here")
    with pytest.raises(ParseError, match="lies outside the problem file's folder"):
        parse_problem(HEAD + "table a file=link.csv\nvar x\neq x' = a(t)\n", str(tmp_path / "inner" / "p.problem"))


def test_csv_too_big_and_not_text(tmp_path):
    _write(tmp_path, "big.csv", "0,1\n" * 300_000)
    _write(tmp_path, "bin.csv", b"0,1\n1,\xff\n")
    prob = str(tmp_path / "p.problem")
    with pytest.raises(ParseError, match=r"'big.csv' is 1200000 bytes, more than the 1000000 allowed"):
        parse_problem(HEAD + "table a file=big.csv\nvar x\neq x' = a(t)\n", prob)
    with pytest.raises(ParseError, match=r"'bin.csv' is not UTF-8 text \(byte 0xff\)") as info:
        parse_problem(HEAD + "table a file=bin.csv\nvar x\neq x' = a(t)\n", prob)
    assert str(info.value).startswith(str(tmp_path / "bin.csv") + ":2:")


def test_functions_call_tables_and_earlier_functions():
    p = parse("table g\n0 0\n1 2\nend\nfunction u(t) = 3*g(t)\nfunction v(t) = u(t) + t\nvar x\neq x' = v(t)\n")
    assert p.coefficient("v", 0.5) == pytest.approx(3.5)
    assert p.coefficient("u", np.array([0.0, 1.0])).tolist() == [0.0, 6.0]
    assert p.functions["v"].argument == "t" and p.functions["v"].expr.names == {"u__call", "t"}
    with pytest.raises(ProblemError, match=r"no table or function 'w' \(there are: g, u, v\)"):
        p.coefficient("w", 0.0)


# -- errors: every message, with its place ---------------------------------------

ERRORS = [
    # (text after HEAD, error class, message pattern, "line:col")
    ("var x\neq x' = -x\nfoo bar\n", ParseError, r"unknown statement 'foo': expected one of title, independent, param, var, max, init, table, function, eq", "4:1"),
    ("vra x\n", ParseError, r"unknown statement 'vra' \(did you mean 'var'\?\)", "2:1"),
    ("end\n", ParseError, r"'end' without an inline table to close", "2:1"),
    ("var x\neq x' = -y*x\n", ExpressionError, r"unknown name 'y' in eq x': expected params, t, variables", "3:10"),
    ("param zeta = 1\nvar x\neq x' = -zeta2*x\n", ExpressionError, r"unknown name 'zeta2' in eq x' \(did you mean 'zeta'\?\)", "4:10"),
    ("var x\neq x' = y'\n", ExpressionError, r"unknown variable 'y' \(in y'\) in eq x'", "3:9"),
    ("var x\nvar y\neq x' = -x\n", ProblemError, r"variable 'y' has no eq: expected a line such as eq y' = \.\.\. or eq y'' = \.\.\.", "3:5"),
    ("var x\neq x' = -x\neq y' = 1\n", ProblemError, r"eq for undeclared variable 'y': expected a 'var y' statement", "4:4"),
    ("param k = 1\nvar x\neq k' = 1\neq x' = 1\n", ProblemError, r"eq for 'k', which is a param \(line 2\), not a variable", "4:4"),
    ("var x\neq x = 1\n", ProblemError, r"eq x = \.\.\.: the left side must be the highest derivative, x' or higher", "3:4"),
    ("var x\neq x'' = -x''\n", ProblemError, r"x'' on the right of eq x'': 'x' is of order 2 \(its eq gives x''\), so a right side may use x, x' only", "3:11"),
    ("var x\neq x'' = x'''\n", ProblemError, r"x''' on the right of eq x''", "3:10"),
    ("var x\nvar y\neq x'' = -y'\neq y' = x\n", ProblemError, r"y' on the right of eq x'': 'y' is of order 1 \(its eq gives y'\), so a right side may use y only", "4:11"),
    ("var x\neq x' = 1\neq x' = 2\n", ProblemError, r"second eq for 'x' \(the first is at line 3\); expected one eq per variable", "4:1"),
    ("param x = 1\nvar x\neq x' = 1\n", ProblemError, r"'x' is already declared as a param at line 2; the independent variable, params, variables, tables and functions need distinct names", "3:5"),
    ("param t = 1\n", ProblemError, r"'t' is already declared as the independent variable at line 1", "2:7"),
    ("var x\ntable x\n0 0\n1 1\nend\neq x' = 1\n", ProblemError, r"'x' is already declared as a variable at line 2", "3:7"),
    ("title a\ntitle b\nvar x\neq x' = 1\n", ProblemError, r"second title \(the first is at line 2\); expected at most one", "3:1"),
    ("independent s from=0 to=1\nvar x\neq x' = 1\n", ProblemError, r"second independent statement \(the first is at line 1\); expected exactly one", "2:1"),
    ("", ProblemError, r"no variables: expected at least one 'var NAME' with its 'eq'", "1:1"),
    ("param k 3\n", ParseError, r"expected '=' after param k, found '3'; form: param NAME = EXPR", "2:9"),
    ("param k =  \n", ParseError, r"expected an expression after '='; form: param NAME = EXPR", "2:9"),
    ("param = 3\n", ParseError, r"expected a name after 'param'; form: param NAME = EXPR", "2:7"),
    ("param k' = 1\n", ParseError, r"param declares a name; \"k'\" has primes, expected just 'k'", "2:7"),
    ("param 2k = 1\n", ParseError, r"bad param name '2k': expected an ASCII letter followed by letters, digits or _", "2:7"),
    ("var x__d1\n", ParseError, r"var name 'x__d1' contains '__', which is reserved for derivatives and calls", "2:5"),
    ("var a__call\n", ParseError, r"var name 'a__call' contains '__'", "2:5"),
    ("param lambda = 1\n", ParseError, r"param name 'lambda' is a reserved word", "2:7"),
    ("param sin = 1\n", ParseError, r"param name 'sin' is a built-in function", "2:7"),
    ("param pi = 3\n", ParseError, r"param name 'pi' is a built-in constant", "2:7"),
    ("var x(3)\n", ParseError, r"bad var name 'x\(3\)': expected an ASCII letter followed by letters, digits or _", "2:5"),
    ("var unit=m\n", ParseError, r"expected a name before the options of 'var', found unit=; form: var NAME \[unit=UNIT\] \[max=EXPR\]", "2:5"),
    ("var x unit=m step=1\n", ParseError, r"unknown option step= for var: expected unit=, max=", "2:14"),
    ("var x mx=1\n", ParseError, r"unknown option mx= \(did you mean max=\?\)", "2:7"),
    ("var x junk max=1\n", ParseError, r"unexpected 'junk': expected options unit= max=", "2:7"),
    ("var x max=1 max=2\n", ParseError, r"option max= given twice", "2:13"),
    ("var x max=\n", ParseError, r"empty value for max=; expected an expression", "2:11"),
    ("var x unit=N s\n", ParseError, r"unit='N s' contains spaces; write units like N\*s/m", "2:12"),
    ("title\n", ParseError, r"expected text after 'title'", "2:6"),
    ("function u = 3\n", ParseError, r"expected NAME\(ARG\) after 'function', e\.g\. 'function u\(t\) = sin\(2\*t\)'", "2:10"),
    ("var x\neq x' = -x +* 2\n", ExpressionError, r"cannot read expression '-x \+\* 2'", "3:13"),
    ("var x\neq x' = x' +\n", ExpressionError, r"cannot read expression \"x' \+\"", "3:9"),
    ("var x\neq x' = x.real\n", ExpressionError, r"attribute access not allowed in expressions", "3:9"),
    ("var x\neq x' = x < 1\n", ExpressionError, r"comparisons not allowed in expressions", "3:9"),
    ("var x\neq x' = 'a'\n", ExpressionError, r"cannot read expression", "3:9"),
    ("var x\neq x' = -\u03c9*x\n", ExpressionError, r"character '\u03c9' in expression: expected ASCII", "3:10"),
    ("var x\neq x' = x__d1\n", ExpressionError, r"name 'x__d1' contains '__', which is reserved; write x' for a derivative", "3:9"),
    ("var x\neq x' = _x\n", ExpressionError, r"name '_x' \(leading underscore\) not allowed", "3:9"),
    ("var x\neq x' = t" + "'" * 21 + "\n", ExpressionError, r"derivative of order 21 of 't': at most 20 primes", "3:9"),
    ("var x\neq x' = foo(t)\n", ExpressionError, r"unknown table or function 'foo' in eq x': expected a table, a function, or a built-in function", "3:9"),
    ("param k = 1\nvar x\neq x' = k(t)\n", ExpressionError, r"k\(t\) in eq x': 'k' is a param, not a table or function", "4:9"),
    ("param k = 1\nvar x\neq x' = k'\n", ExpressionError, r"k' in eq x': 'k' is a param, and only variables have derivatives", "4:9"),
    ("var x\neq x' = t'\n", ExpressionError, r"t' in eq x': 't' is the independent variable, and only variables have derivatives", "3:9"),
    ("var x\ntable a\n0 1\n1 2\nend\neq x' = 2*a(x)\n", ExpressionError, r"a\(x\) in eq x': tables and functions take only the independent variable; write a\(t\)", "7:11"),
    ("var x\ntable a\n0 1\n1 2\nend\neq x' = a(2*t)\n", ExpressionError, r"a\(\.\.\.\) must be called with the independent variable alone, e\.g\. a\(t\)", "7:9"),
    ("var x\ntable a\n0 1\n1 2\nend\neq x' = a*x\n", ExpressionError, r"table 'a' used without its argument in eq x': write a\(t\)", "7:9"),
    ("var x\nfunction u(t) = t\neq x' = u'(t)\n", ExpressionError, r"u'\(\.\.\.\): derivatives of tables and functions are not available", "4:9"),
    ("var x\nfunction u(s) = s\neq x' = u(t)\n", ProblemError, r"function u\(s\): the argument must be the independent variable, u\(t\)", "3:12"),
    ("var x\nfunction u(t) = x\neq x' = u(t)\n", ExpressionError, r"x \(a variable\) cannot be used in function 'u'", "3:17"),
    ("var x\nfunction u(t) = v(t)\nfunction v(t) = t\neq x' = u(t)\n", ExpressionError, r"function 'u' calls 'v', which is declared below it \(line 4\)", "3:17"),
    ("var x\nfunction u(t) = 1 + u(t)\neq x' = u(t)\n", ExpressionError, r"function 'u' calls itself", "3:21"),
    ("param a = b\nparam b = 1\nvar x\neq x' = a\n", ExpressionError, r"param 'a' uses 'b', which is declared below it \(line 3\)", "2:11"),
    ("param a = 1 + a\nvar x\neq x' = a\n", ExpressionError, r"param 'a' uses itself", "2:15"),
    ("param a = x\nvar x\neq x' = a\n", ExpressionError, r"x \(a variable\) cannot be used in param 'a': expected numbers, pi, e and params declared above it", "2:11"),
    ("param a = 1/0\nvar x\neq x' = a\n", ExpressionError, r"param 'a': '1/0' evaluates to inf, expected a finite number", "2:11"),
    ("param a = 10**400\nvar x\neq x' = a\n", ExpressionError, r"evaluates to inf", "2:11"),
    ("var x max=t\neq x' = 1\n", ExpressionError, r"t \(the independent variable\) cannot be used in max= of 'x'", "2:11"),
    ("var x max=-1\neq x' = 1\n", ProblemError, r"max= of 'x' is -1\.0: expected a positive number", "2:11"),
    ("var x\nmax x' = 0\neq x'' = 1\n", ProblemError, r"max x' is 0\.0: expected a positive number", "3:10"),
    ("var x\nmax x'' = 1\neq x' = 1\n", ProblemError, r"max x'': 'x' is of order 1 \(its eq gives x'\), so maxima go up to x'", "3:5"),
    ("var x max=1\nmax x = 2\neq x' = 1\n", ProblemError, r"second maximum for x \(the first is at line 2\)", "3:1"),
    ("var x\nmax y = 1\neq x' = 1\n", ProblemError, r"max for undeclared variable 'y': expected a variable declared with 'var'", "3:5"),
    ("var x\ninit x' = 1\neq x' = 1\n", ProblemError, r"init x': 'x' is of order 1 \(its eq gives x'\), so its initial values are x only", "3:6"),
    ("var x\ninit x = 1\ninit x = 2\neq x' = 1\n", ProblemError, r"second init for x \(the first is at line 3\)", "4:1"),
    ("param k = 1\nvar x\ninit k = 1\neq x' = 1\n", ProblemError, r"init for 'k', which is a param: expected a variable declared with 'var'", "4:6"),
    ("var x\ninit x = y\neq x' = 1\n", ExpressionError, r"unknown name 'y' in init x: expected numbers, pi, e and params", "3:10"),
    ("var x\ntable a\n0 1\n1 nan\nend\neq x' = a(t)\n", ParseError, r"table 'a': y is 'nan': NaN and infinite values are not allowed in tables", "5:3"),
    ("var x\ntable a\n0 1\n-inf 2\nend\neq x' = a(t)\n", ParseError, r"table 'a': x is '-inf': NaN and infinite", "5:1"),
    ("var x\ntable a\n0 1\n1 1e999\nend\neq x' = a(t)\n", ParseError, r"y is '1e999', which overflows; NaN and infinite values are not allowed", "5:3"),
    ("var x\ntable a\n0 1\n2 1\n1 2\nend\neq x' = a(t)\n", ParseError, r"table 'a': x = 1\.0 after x = 2\.0; expected strictly increasing x", "6:1"),
    ("var x\ntable a\n0 1\nend\neq x' = a(t)\n", ParseError, r"table 'a' has 1 point\(s\), expected at least 2 \(x y\) points", "3:1"),
    ("var x\ntable a\nend\neq x' = a(t)\n", ParseError, r"table 'a' has 0 point\(s\)", "3:1"),
    ("var x\ntable a\n0 1 2\nend\n", ParseError, r"table 'a': 3 values on a line, expected two \(x y\), or 'end'", "4:1"),
    ("var x\ntable a\n0 1x\nend\n", ParseError, r"table 'a': y is '1x', expected a number", "4:3"),
    ("var x\ntable a\n0 1\n1 2\n", ParseError, r"inline table 'a' has no 'end': expected lines 'x y' and then 'end'", "3:1"),
    ("var x\ntable a\n0 1\n1 2\neq x' = a(t)\n", ParseError, r"inline table 'a' \(line 3\) is not closed: expected 'end' before this statement", "6:1"),
    ("var x\ntable a\n0 1\n1 2\nend now\n", ParseError, r"unexpected text after 'end'", "6:4"),
    ("var x\ntable a x=1\n0 1\n1 2\nend\n", ParseError, r"x= and y= select CSV columns and need file=", "3:11"),
    ("var x\x01\n", ParseError, r"control character '\\x01' in a problem file", "2:6"),
]


@pytest.mark.parametrize("body, cls, match, where", ERRORS, ids=[f"{i}:{e[2][:30]}" for i, e in enumerate(ERRORS)])
def test_error_messages(body, cls, match, where):
    with pytest.raises(cls, match=match) as info:
        parse(body)
    err = info.value
    assert isinstance(err, AnalogsimError)
    assert str(err).startswith(f"p.problem:{where}: error: "), str(err)
    assert f"{err.line}:{err.col}" == where


@pytest.mark.parametrize(
    "text, match, where",
    [
        ("var x\neq x' = 1\n", r"no independent statement: expected one such as 'independent t unit=s from=0 to=10'", "1:1"),
        ("independent t to=1\n", r"independent needs from=; form: independent NAME \[unit=UNIT\] from=EXPR to=EXPR", "1:1"),
        ("independent t from=1 to=0\nvar x\neq x' = 1\n", r"the range of 't' is from=1\.0 to=0\.0: expected to= greater than from=", "1:25"),
        ("independent t from=0 to=k\nvar x\neq x' = 1\n", r"unknown name 'k' in to=: expected numbers, pi, e and params", "1:25"),
        ("# nothing but comments\n\n", r"empty problem file: expected statements", "1:1"),
    ],
)
def test_whole_file_errors(text, match, where):
    with pytest.raises(AnalogsimError, match=match) as info:
        parse_problem(text, "p.problem")
    assert str(info.value).startswith(f"p.problem:{where}: error: ")


def test_file_errors(tmp_path):
    with pytest.raises(ProblemError, match=r"problem file not found: '.*nope.problem'"):
        load_problem(tmp_path / "nope.problem")
    with pytest.raises(ProblemError, match=r"is not a file"):
        load_problem(tmp_path)
    empty = _write(tmp_path, "empty.problem", "")
    with pytest.raises(ProblemError, match=r"empty problem file") as info:
        load_problem(empty)
    assert str(info.value).startswith(str(empty) + ": error: ")
    big = _write(tmp_path, "big.problem", "# padding\n" * 100_001)
    with pytest.raises(ProblemError, match=r"file is 1000010 bytes, more than the 1000000 allowed"):
        load_problem(big)
    with pytest.raises(ProblemError, match=r"longer than the 1000000 bytes allowed"):
        parse_problem("#" * 1_000_001)
    binary = _write(tmp_path, "bin.problem", b"independent t from=0 to=1\nvar x \xff\xfe\n")
    with pytest.raises(ParseError, match=r"byte 0xff is not UTF-8 text; a problem file is plain UTF-8 text") as info:
        load_problem(binary)
    assert str(info.value).startswith(f"{binary}:2:7: error: ")
    with pytest.raises(ParseError, match=r"byte 0x80"):
        parse_problem(b"\x80abc", "b.problem")
    with pytest.raises(ProblemError, match=r"problem text must be str or bytes, not int"):
        parse_problem(3)


_TOKENS = [
    "title", "independent", "param", "var", "max", "init", "table", "function", "eq", "end",
    "t", "x", "x'", "x''", "y", "a0", "u(t)", "a0(t)", "=", "unit=s", "from=0", "to=1", "max=1",
    "file=a.csv", "x=1", "y=2", "(", ")", "+", "-", "*", "/", "**", "1", "0", "nan", "1e999",
    "#", "\n", " ", "sin(", ",", "'", "__", "_x", "k", "2*pi", "\t", "\u03c9", "\x00",
]


def _never_a_traceback(text):
    try:
        parse_problem(text, "f.problem")
    except AnalogsimError as err:
        assert str(err).startswith("f.problem") and "\n" not in str(err)


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.binary(max_size=200))
def test_random_bytes_give_one_clear_error(data):
    _never_a_traceback(data)


@settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(st.sampled_from(_TOKENS), max_size=40))
def test_token_soup_gives_one_clear_error(tokens):
    _never_a_traceback(" ".join(tokens))


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.text(max_size=80))
def test_random_right_sides_give_one_clear_error(rhs):
    _never_a_traceback(HEAD + "var x\neq x' = " + rhs)


# -- the right-hand side -------------------------------------------------------

SYSTEM = (
    "param w = 3\n"
    "table a\n0 1\n0.5 2\n1 0\nend\n"
    "function u(t) = sin(2*t)\n"
    "var x\nvar y\n"
    "eq x'' = -w**2*x - a(t)*x' + u(t) + y\n"
    "eq y' = -y*x + t\n"
)


def test_rhs_values():
    p = parse(SYSTEM)
    assert p.state_names() == ["x", "x'", "y"]
    t, (x, xd, y) = 0.25, (0.3, -0.2, 0.7)
    expected = [xd, -9 * x - 1.5 * xd + math.sin(0.5) + y, -y * x + t]
    assert p.rhs(t, np.array([x, xd, y])) == pytest.approx(expected, rel=1e-15)


def test_vectorized_rhs_equals_scalar_rhs():
    p = parse(SYSTEM)
    rng = np.random.default_rng(1)
    ys = rng.normal(size=(3, 7))
    ts = np.linspace(-0.2, 1.3, 7)
    batched = p.rhs(0.4, ys)
    assert batched.shape == (3, 7)
    for k in range(7):
        np.testing.assert_array_equal(batched[:, k], p.rhs(0.4, ys[:, k]))
    along = p.rhs(ts, ys)  # one time per column, as along a solution
    for k in range(7):
        np.testing.assert_array_equal(along[:, k], p.rhs(ts[k], ys[:, k]))


def test_rhs_of_constant_equation_broadcasts():
    p = parse("var x\neq x' = 2\n")
    assert p.rhs(0.0, np.zeros((1, 4))).tolist() == [[2.0] * 4]
    assert p.rhs(0.0, [0.0]).tolist() == [2.0]


def test_rhs_refuses_wrong_shape():
    p = parse(SYSTEM)
    with pytest.raises(ProblemError, match=r"state of shape \(2,\), expected \(3,\) or \(3, k\) for x, x', y"):
        p.rhs(0.0, np.zeros(2))


def test_rhs_with_params_override():
    p = parse(SYSTEM).with_params(w=1)
    assert p.rhs(0.0, np.array([1.0, 0.0, 0.0]))[1] == pytest.approx(-1.0)


# -- writing and reading back --------------------------------------------------


def _content(p):
    return (
        p.title, p.independent, dict(p.params),
        [(v.name, v.unit, v.order, dict(v.maxima), v.initial) for v in p.variables.values()],
        {k: e.text for k, e in p.equations.items()},
        {k: (t.x.tolist(), t.y.tolist(), t.unit) for k, t in p.tables.items()},
        {k: (f.argument, f.formula.text) for k, f in p.functions.items()},
    )


@pytest.mark.parametrize("name", ["harmonic_oscillator.problem", "damped_oscillator.problem"])
def test_round_trip_shipped(name):
    p = load_problem(BOARDS / name)
    text = format_problem(p)
    q = parse_problem(text, "copy.problem")
    assert _content(q) == _content(p)
    assert q.statements == p.statements
    assert format_problem(q) == text


def test_round_trip_tables_functions_and_overrides(tmp_path):
    _write(tmp_path, "g.csv", "x,g\n0,0.25\n0.5,1.0\n1,0.125\n")
    prob = _write(tmp_path, "f.problem", HEAD + "title Round trip\nparam k = 2\nparam k2 = k*k\ntable g file=g.csv unit=1/s\n"
                  + SYSTEM.replace("param w = 3\n", "param w = 0.1\n") + "max x' = k2\ninit y = -k\n")
    p = load_problem(prob).with_params(k=3.0)
    q = parse_problem(format_problem(p), "elsewhere.problem")  # self-contained: the CSV is written inline
    assert _content(q) == _content(p)
    assert q.params["k2"] == 9.0 and q.variables["y"].initial == (-3.0,)
    y0 = np.array([0.1, 0.2, 0.3])
    for t in (0.0, 0.3, 0.77):
        np.testing.assert_array_equal(q.rhs(t, y0), p.rhs(t, y0))
