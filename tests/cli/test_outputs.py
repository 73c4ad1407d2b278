"""Nothing a user owns is lost: an output never replaces a file the board or
problem reads, and a write that fails leaves the old file as it was
(docs/reliability.md, "Files")."""

from __future__ import annotations

import csv
import os
import shutil

import pytest

from analogsim.io import output

from tests.support import BOARDS, ROOT


@pytest.fixture
def boards(tmp_path):
    """A copy of the shipped boards, tables and problems, and of the example with blocks."""
    shutil.copytree(BOARDS, tmp_path / "pb")
    shutil.copytree(ROOT / "examples" / "subcircuits", tmp_path / "sub")
    return tmp_path


def _snapshot(folder):
    return {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize(
    "board, victim, option, named",
    [
        ("pb/sysfun_sweep.board", "pb/wind_coefficients.csv", "--csv", "a table CSV file this command reads"),
        ("pb/sysfun_sweep.board", "pb/wind_coefficients.csv", "--plot", "a table CSV file this command reads"),
        ("sub/two_oscillators.board", "sub/blocks/oscillator.board", "--csv", "a block file this command reads"),
        ("pb/harmonic_oscillator.board", "pb/harmonic_oscillator.problem", "--csv", "a problem file the board names"),
        ("pb/harmonic_oscillator.board", "pb/harmonic_oscillator.board", "--csv", "a board file this command reads"),
    ],
)
def test_an_output_aimed_at_an_input_is_refused(boards, cli, board, victim, option, named):
    before = _snapshot(boards)
    status, out, err = cli("run", boards / board, option, boards / victim)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and "would overwrite" in err and named in err and victim.split("/")[-1] in err
    assert _snapshot(boards) == before  # byte-identical, and nothing new beside them


def test_an_input_reached_through_another_name_is_refused(boards, cli):
    """A symbolic link to the table, or the table by a path with `..` in it, is the table."""
    before = (boards / "pb" / "wind_coefficients.csv").read_bytes()
    os.symlink(boards / "pb" / "wind_coefficients.csv", boards / "link.csv")
    for target in (boards / "link.csv", boards / "sub" / ".." / "pb" / "wind_coefficients.csv"):
        status, _, err = cli("run", boards / "pb" / "sysfun_sweep.board", "--csv", target)
        assert status == 2 and "wind_coefficients.csv" in err
    assert (boards / "pb" / "wind_coefficients.csv").read_bytes() == before


def test_outputs_of_scale_sysfun_and_export_are_checked_against_the_problems_tables(boards, cli):
    problem = boards / "pb" / "sysfun_sweep.problem"
    table = boards / "pb" / "wind_coefficients.csv"
    before = table.read_bytes()
    status, _, err = cli("export", boards / "pb" / "sysfun_sweep.board", "--to", "board", "-o", table)
    assert status == 2 and "would overwrite" in err
    status, _, err = cli("export", problem, "--to", "problem", "-o", table)
    assert status == 2 and "would overwrite" in err, err
    assert table.read_bytes() == before


def test_a_board_whose_problem_lies_outside_is_refused_by_every_command(tmp_path, cli):
    """`check` refused `problem /etc/passwd`; `lint`, `run` and `draw` accepted it without a word."""
    board = tmp_path / "p.board"
    board.write_text((BOARDS / "harmonic_oscillator.board").read_text().replace(
        "problem harmonic_oscillator.problem", "problem /etc/passwd"))
    for args in (("lint",), ("run",), ("check",), ("draw", "-o", tmp_path / "p.svg")):
        status, out, err = cli(args[0], board, *args[1:])
        assert status == 2, args
        assert "p.board:11:9: error: file '/etc/passwd' lies outside the board's folder" in out + err, args
    assert not (tmp_path / "p.svg").exists()
    status, out, err = cli("draw", board, "-o", tmp_path / "p.svg", "--allow-outside")  # the user's word lifts it
    assert status == 0 and (tmp_path / "p.svg").is_file()


# -- atomic writes ------------------------------------------------------------------------------------


def _failing_writerow(monkeypatch, after: int):
    """csv writers that fail (as a full disk would) after ``after`` rows."""
    real = csv.writer

    class Failing:
        def __init__(self, *args, **kwargs):
            self.inner, self.rows = real(*args, **kwargs), 0

        def writerow(self, row):
            self.rows += 1
            if self.rows > after:
                raise OSError(28, "No space left on device")
            return self.inner.writerow(row)

    monkeypatch.setattr(csv, "writer", Failing)


def test_a_csv_write_that_fails_midway_leaves_the_old_file_and_no_partial_file(boards, cli, monkeypatch):
    target = boards / "out.csv"
    target.write_text("the old record\n")
    listing = sorted(os.listdir(boards))
    _failing_writerow(monkeypatch, after=40)
    status, _, err = cli("run", boards / "pb" / "harmonic_oscillator.board", "--csv", target)
    assert status == 2 and "cannot write the CSV file (--csv): No space left on device" in err
    assert target.read_text() == "the old record\n"
    assert sorted(os.listdir(boards)) == listing  # no temporary file left beside it


def test_a_plot_that_fails_midway_leaves_the_old_file(boards, cli, monkeypatch):
    import matplotlib.figure

    target = boards / "chart.png"
    target.write_bytes(b"old picture")
    listing = sorted(os.listdir(boards))

    def failing(self, fname, **kwargs):
        with open(fname, "wb") as fh:
            fh.write(b"\x89PNG half a pict")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", failing)
    status, _, err = cli("run", boards / "pb" / "harmonic_oscillator.board", "--plot", target)
    assert status == 2 and "No space left on device" in err
    assert target.read_bytes() == b"old picture" and sorted(os.listdir(boards)) == listing


def test_a_board_write_that_fails_leaves_the_old_board(boards, cli, monkeypatch):
    target = boards / "scaled.board"
    target.write_text("# the user's board\n")
    real_write = output.write_text

    def failing(path, text, *args, **kwargs):
        with output.open_replacing(path) as fh:
            fh.write(text[: len(text) // 2])
            raise OSError(5, "Input/output error")

    import analogsim.cli.commands.scale as scale

    monkeypatch.setattr(scale, "write_text", failing)
    status, _, err = cli("scale", boards / "pb" / "harmonic_oscillator.problem", "-o", target)
    assert status == 2 and "Input/output error" in err
    assert target.read_text() == "# the user's board\n"
    assert not [p for p in boards.iterdir() if p.name.startswith(".scaled")]
    monkeypatch.setattr(scale, "write_text", real_write)
    assert cli("scale", boards / "pb" / "harmonic_oscillator.problem", "-o", target)[0] == 0
    assert target.read_text().startswith("title Harmonic oscillator")


def test_a_complete_write_keeps_the_permissions_and_a_link(tmp_path):
    target = tmp_path / "data.csv"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "link.csv"
    os.symlink(target, link)
    output.write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert (target.stat().st_mode & 0o777) == 0o640
    fresh = tmp_path / "fresh.txt"
    output.write_text(fresh, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert (fresh.stat().st_mode & 0o777) == 0o666 & ~mask


def test_every_writer_goes_through_the_one_helper():
    """No module writes a file but through analogsim.io.output (a structural check of the source)."""
    import re

    pattern = re.compile(r"\.savefig\(|\.write_text\(|\.write_bytes\(|open\([^)]*[\"'][wax]b?[\"']|\.open\([\"'][wax]")
    offenders = []
    for path in (ROOT / "analogsim").rglob("*.py"):
        if path.name == "output.py" and path.parent.name == "io":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line) and not line.lstrip().startswith("#"):
                offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert offenders == []


def test_a_file_name_the_system_refuses_is_one_line(tmp_path, cli):
    status, _, err = cli("run", BOARDS / "harmonic_oscillator.board", "--csv", tmp_path / ("a" * 300 + ".csv"))
    assert status == 2 and err.count("\n") == 1 and "cannot write the CSV file (--csv): File name too long" in err
    assert os.listdir(tmp_path) == []
