"""The one CSV table reader (analogsim.io.tables): board tables, problem tables, `lint` of a .csv."""

from __future__ import annotations

import pytest

import analogsim
from analogsim.errors import Location, ParseError
from analogsim.io.tables import CsvRules, check_csv_file, csv_rows, is_number, read_csv_table
from analogsim.problem import load_problem


def test_rows_skip_blank_and_comment_lines_and_keep_their_line_numbers():
    table = csv_rows("# a comment\nh,a\n\n0,1\r\n  \n1,2\r3,4\n", "t.csv", name="t", file="t.csv")
    assert table.header == ("h", "a")
    assert table.rows == ((4, ("0", "1")), (6, ("1", "2")), (7, ("3", "4")))


def test_a_first_row_of_numbers_is_no_header():
    table = csv_rows("0, 1\n-1e3,nan\n", "t.csv", name="t", file="t.csv")
    assert table.header is None and table.first() == ("0", "1") and len(table.rows) == 2
    assert is_number(" 1.5e-3 ") and is_number("-inf") and not is_number("1_0") and not is_number("x")
    python = CsvRules("bad", "empty", is_number=lambda c: c.strip().replace("_", "").isdigit())
    assert csv_rows("1_0,2\n", "t.csv", python).header is None


def test_errors_lie_in_the_file_or_at_the_statement_that_names_it():
    with pytest.raises(ParseError, match=r"t.csv: error: table 't': 'data/t.csv' has no rows"):
        csv_rows("# only\n\n", "t.csv", name="t", file="data/t.csv")
    stated = Location("b.board", 5, 9)
    rules = CsvRules("cannot split {target}: {err}", "{target} is empty")
    with pytest.raises(ParseError, match=r"b.board:5:9: error: x.csv is empty"):
        csv_rows("\n", "x.csv", rules, where=stated, target="x.csv")
    with pytest.raises(ParseError, match=r"b.board:5:9: error: cannot split x.csv: field larger"):
        csv_rows("a" * 200_000 + "\n", "x.csv", rules, where=stated, target="x.csv")


def test_a_table_reads_two_columns_by_name_or_number(tmp_path):
    (tmp_path / "c.csv").write_text("h,a,b\n0,1,5\n1,2,6\n")
    here = Location(str(tmp_path / "p.problem"), 2, 1)
    assert read_csv_table("a", "c.csv", "h", "3", tmp_path, here)[:2] == ((0.0, 1.0), (5.0, 6.0))
    with pytest.raises(ParseError, match=r"p.problem:2:1: error: table 'a': no column 'q' in 'c.csv'; expected one of h, a, b"):
        read_csv_table("a", "c.csv", "q", None, tmp_path, here)
    (tmp_path / "c.csv").write_text("h,a\n0,1\n1,oops\n")
    with pytest.raises(ParseError, match=r"c.csv:3:3: error: table 'a': y is 'oops', expected a number"):
        read_csv_table("a", "c.csv", None, None, tmp_path, here)


def test_check_csv_file_checks_every_column(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("alt,a0\n0,1\n1,2\n")
    assert check_csv_file(path).header == ("alt", "a0")
    path.write_text("alt,a0\n0,1\n1,inf\n")
    with pytest.raises(ParseError, match=r"w.csv:3:3: error: table 'w': column 'a0' is 'inf': NaN and infinite"):
        check_csv_file(path)


def test_boards_and_problems_read_the_same_file_to_the_same_points(tmp_path):
    (tmp_path / "t.csv").write_text("# wind\nalt,a0\n0,0.5\n\n10,1.5\n20,-2\n")
    (tmp_path / "b.board").write_text("table t file=t.csv x=alt y=a0\nR1 ref one\n")
    (tmp_path / "p.problem").write_text("independent h from=0 to=20\ntable t file=t.csv x=alt y=a0\nvar x\neq x' = t(h)\n")
    board = analogsim.load(tmp_path / "b.board").table("t")
    problem = load_problem(tmp_path / "p.problem").tables["t"]
    assert board.x == tuple(problem.x) == (0.0, 10.0, 20.0)
    assert board.y == tuple(problem.y) == (0.5, 1.5, -2.0)
