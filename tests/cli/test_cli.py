"""The command line: JSON output, exit statuses, one-line errors."""

from __future__ import annotations

import json
import math

import pytest

from tests.support import BOARDS


def test_run_json_harmonic_oscillator(cli):
    status, out, err = cli("run", BOARDS / "harmonic_oscillator.board", "--until", "6.283185307179586", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert abs(data["final"]["x"] - 0.5) < 1e-6
    assert data["overloads"] == []
    assert data["t_end"] == pytest.approx(2 * math.pi)


def test_run_reports_overloads(cli):
    status, out, err = cli("run", BOARDS / "overload_demo.board", "--json")
    data = json.loads(out)
    assert [o["element"] for o in data["overloads"]] == ["A1"]
    assert data["overloads"][0]["time"] == pytest.approx(2 * math.log(10), abs=1e-6)
    assert "OVERLOAD A1" in err


def test_run_text_csv_and_plot(cli, tmp_path):
    csv_path, png = tmp_path / "r.csv", tmp_path / "r.png"
    status, out, err = cli("run", BOARDS / "damped_oscillator.board", "--csv", csv_path, "--plot", png)
    assert status == 0, err
    assert "no overloads" in out
    assert csv_path.read_text().startswith("t [s],problem_t [s],x [m],xdot [m/s]\n")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_run_with_hold_and_set(cli):
    status, out, err = cli("run", BOARDS / "harmonic_oscillator.board", "--until", "3", "--hold", "1:2", "--json")
    data = json.loads(out)
    # 3 s of machine time with 2 s held: the oscillator has run for 1 s only
    assert data["final"]["x"] == pytest.approx(0.5 * math.cos(1.0), abs=1e-8)


def test_lint_exit_statuses(cli):
    status, out, _ = cli("lint", BOARDS / "harmonic_oscillator.board", BOARDS / "damped_oscillator.board")
    assert (status, out) == (0, "")
    status, out, _ = cli("lint", BOARDS / "overload_demo.board")
    assert status in (0, 1)


def test_shipped_boards_lint_clean(cli):
    for path in sorted(BOARDS.glob("*.board")):
        status, out, _ = cli("lint", path)
        if path.stem == "overload_demo":
            assert status in (0, 1), out
        else:
            assert (status, out) == (0, ""), f"{path.name}: {out}"


def test_the_data_tables_and_problems_beside_the_boards_lint_clean(cli):
    files = sorted(BOARDS.glob("*.csv")) + sorted(BOARDS.glob("*.problem"))
    assert len(files) > 20
    status, out, err = cli("lint", *files)
    assert (status, out, err) == (0, "", "")


@pytest.mark.parametrize(
    "text, message",
    [
        ("# a\nx,y\n1,2\n2,3,4\n", "t.csv:4: error: table 't': 3 column(s) on this line, expected 2 (as the header has)"),
        ("1,2\n2\n", "t.csv:2: error: table 't': 1 column(s) on this line, expected 2 (as the first row has)"),
        ("x,y\n1,2\n2,abc\n", "t.csv:3:3: error: table 't': column 'y' is 'abc', expected a number"),
        ("1,2\nnan,3\n", "t.csv:2:1: error: table 't': column 1 is 'nan': NaN and infinite values are not allowed in tables"),
        ("x,y\n", "t.csv: error: table 't': 't.csv' has a header but no rows of numbers"),
        ("# nothing\n", "t.csv: error: table 't': 't.csv' has no rows"),
    ],
)
def test_a_bad_csv_table_is_one_line_and_exit_2(cli, tmp_path, text, message):
    path = tmp_path / "t.csv"
    path.write_text(text)
    status, out, _ = cli("lint", path)
    assert status == 2
    assert out.strip() == str(tmp_path / message)


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "missing.board"], "missing.board: error: no such board file"),
        (["run", str(BOARDS / "harmonic_oscillator.board"), "--set", "x"], "--set 'x': expected NAME=VALUE"),
        (["run", str(BOARDS / "harmonic_oscillator.board"), "--freeze", "x=abc"], "--freeze x=abc: 'abc' is not a number"),
        (["run", str(BOARDS / "harmonic_oscillator.board"), "--hold", "5"], "--hold '5': expected AT:DURATION"),
        (["run", str(BOARDS / "harmonic_oscillator.board"), "--profile", "eniac"], "--profile eniac: unknown machine profile"),
        (["run", str(BOARDS / "harmonic_oscillator.board"), "--until", "-1"], "error: --until -1.0: expected a positive number of machine seconds"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(cli, args, message):
    status, out, err = cli(*args)
    assert status == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_a_reader_that_stops_reading_gets_no_traceback(tmp_path):
    # `analogsim run ... | head -1`: the pipe closes under the writer
    import subprocess
    import sys

    board = BOARDS / "sysfun_sweep.board"
    code = "import sys; from analogsim.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "run", str(board), "--sweep", "omega=0.01:1:3000", "--quiet", "--samples", "11"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
    )
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0 and first.startswith(b"final values at t = ")
    assert "Traceback" not in err and "BrokenPipe" not in err


@pytest.mark.parametrize("setting", ["ic=2else", "ic=1if 1 else 0", "ic=0x1for"])
def test_text_python_warns_about_is_still_one_line(cli, tmp_path, setting):
    import warnings

    path = tmp_path / "w.board"
    path.write_text(f"title w\noperate 1\nR1 ref r value=-1\nP1 pot p r k=0.5\nA1 int x p {setting}\n")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        status, _, err = cli("run", path)
    assert status == 2 and "w.board:5:" in err and "cannot read expression" in err
    assert len(err.strip().splitlines()) == 1 and seen == []
