"""The registry of formats (analogsim.io.formats) and what is derived from it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import analogsim
from analogsim.cli import build_parser
from analogsim.errors import AnalogsimError, ParseError
from analogsim.interop import read_dda
from analogsim.io import formats as registry
from analogsim.io.formats import BOARD, PROBLEM, TABLE, Format
from analogsim.netlist import Board, parse_board
from analogsim.problem import Problem, parse_problem

from tests.support import BOARDS, ROOT

EXAMPLES = ROOT / "examples" / "interop"


def test_every_format_is_listed_once():
    listed = registry.formats()
    names = [f.name for f in listed]
    assert sorted(names) == ["board", "csv", "dda", "lucidac", "problem"]
    assert len(set(names)) == len(names)
    suffixes = [s for f in listed for s in f.suffixes]
    assert len(set(suffixes)) == len(suffixes)  # a suffix tells one format
    assert [f.name for f in listed if f.fallback] == ["board"]
    assert all(f.makes in (BOARD, PROBLEM, TABLE) for f in listed)
    assert not listed[-1].standalone  # tables listed last


@pytest.mark.parametrize(
    "path, name",
    [("a.board", "board"), ("A.BOARD", "board"), ("p.problem", "problem"), ("t.csv", "csv"), ("x.dda", "dda"), ("c.json", "lucidac"), ("x.txt", None)],
)
def test_a_file_is_known_by_its_suffix(path, name):
    fmt = registry.format_for(path)
    assert (fmt.name if fmt else None) == name


def test_content_tells_when_the_suffix_does_not():
    assert registry.detect("x", (EXAMPLES / "harmonic.dda").read_text()).name == "dda"
    assert registry.detect("x.txt", (EXAMPLES / "harmonic.json").read_text()).name == "lucidac"
    assert registry.detect("x.txt", "R1 ref one\n").name == "board"
    assert registry.detect("t.csv", "a,b\n").name == "board"  # a table is never read on its own


@pytest.mark.parametrize(
    "path, kind",
    [
        (BOARDS / "harmonic_oscillator.board", Board),
        (BOARDS / "harmonic_oscillator.problem", Problem),
        (EXAMPLES / "harmonic.dda", Board),
        (EXAMPLES / "harmonic.json", Board),
    ],
)
def test_load_reads_every_format_read_on_its_own(path, kind):
    assert isinstance(analogsim.load(path), kind)
    assert isinstance(registry.load_checked(path), kind)  # fully checked, too


def test_a_board_is_refused_of_a_problem_file_and_an_unknown_suffix_has_no_reader():
    with pytest.raises(ParseError, match="a problem file: `analogsim scale` makes a board of it"):
        registry.read_board(BOARDS / "harmonic_oscillator.problem")
    with pytest.raises(ParseError, match=r"no reader for this kind of file \(known: .board, .problem, .dda, .json, .csv\)"):
        registry.load_checked("x.txt")
    with pytest.raises(AnalogsimError, match="no format 'xyz'"):
        registry.named("xyz")


def test_register_adds_or_replaces_a_format_in_place():
    before = registry.formats()
    try:
        extra = registry.register(Format("note", (".note",), TABLE, "note", read=lambda path: Path(path).read_text()))
        assert registry.formats()[-1] is extra and registry.format_for("a.NOTE") is extra
        board = registry.named("board")
        again = registry.register(Format(**{**board.__dict__, "what": "patchboard"}))
        assert registry.formats().index(again) == before.index(board)
    finally:
        registry.register(board)
        registry._FORMATS.remove(extra)  # noqa: SLF001 - the test leaves the registry as it found it
    assert registry.formats() == before


def test_io_imports_nothing_above_it():
    """io/ is the bottom layer: the formats register themselves with it."""
    package = ROOT / "analogsim"
    for path in (package / "io").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level >= 2:
                assert node.module in ("errors",), f"{path.name}:{node.lineno} imports analogsim.{node.module}"
            elif isinstance(node, ast.ImportFrom | ast.Import):
                names = [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                assert not any(n.startswith("analogsim") for n in names), f"{path.name}:{node.lineno}"


def test_the_command_lines_choices_come_from_the_registry():
    parser = build_parser()
    commands = {a.dest: a for a in parser._subparsers._group_actions}["command"].choices  # noqa: SLF001
    fmt = {a.dest: a for a in commands["import"]._actions}["format"]  # noqa: SLF001
    assert fmt.choices == [f.name for f in registry.formats() if f.imported] == ["dda", "lucidac"]
    to = {a.dest: a for a in commands["export"]._actions}["to"]  # noqa: SLF001
    assert all(f.name in to.help for f in registry.formats())


# -- export --to each format ---------------------------------------------------------------------


@pytest.mark.parametrize("to", [f.name for f in registry.writable()])
def test_export_writes_every_format_that_has_a_writer(cli, tmp_path, to):
    source = BOARDS / ("harmonic_oscillator.problem" if registry.named(to).makes == PROBLEM else "harmonic_oscillator.board")
    status, out, err = cli("export", source, "--to", to)
    assert (status, err) == (0, "")
    fmt = registry.named(to)
    again = {"board": parse_board, "dda": read_dda, "problem": parse_problem}[to](out, str(tmp_path / source.name))
    assert fmt.write(again) == out  # what is written reads back to itself
    if fmt.makes == BOARD:
        assert again == analogsim.load(source)
    target = tmp_path / f"out{registry.named(to).suffixes[0]}"
    assert cli("export", source, "--to", to, "-o", target)[:2] == (0, f"wrote {target}\n")
    assert target.read_text() == out


def test_export_of_a_dda_program_to_a_board(cli):
    status, out, _ = cli("export", EXAMPLES / "harmonic.dda", "--to", "board")
    assert status == 0 and parse_board(out, "x.board") == analogsim.load(EXAMPLES / "harmonic.dda")


@pytest.mark.parametrize(
    "to, message",
    [
        ("lucidac", "error: --to lucidac: analogsim reads LUCIDAC configurations but does not write them (it writes board, problem, dda)"),
        ("csv", "error: --to csv: analogsim reads CSV tables but does not write them (it writes board, problem, dda)"),
        ("xyz", "error: --to xyz: no such format (analogsim writes board, problem, dda)"),
    ],
)
def test_export_refuses_a_format_without_a_writer_in_one_line(cli, to, message):
    status, out, err = cli("export", BOARDS / "harmonic_oscillator.board", "--to", to)
    assert (status, out, err) == (2, "", message + "\n")


def test_export_refuses_a_file_that_does_not_hold_what_the_format_writes(cli):
    board = BOARDS / "harmonic_oscillator.board"
    status, _, err = cli("export", board, "--to", "problem")
    assert (status, err) == (2, f"{board}: error: not a problem file (expected .problem)\n")
    problem = BOARDS / "harmonic_oscillator.problem"
    status, _, err = cli("export", problem, "--to", "dda")
    assert (status, err) == (2, f"{problem}: error: a problem file: `analogsim scale` makes a board of it\n")


def test_the_formats_doc_shows_the_registry():
    text = (ROOT / "docs" / "formats.md").read_text()
    shown = text.split(registry.DOC_BEGIN, 1)[1].split(registry.DOC_END, 1)[0].strip()
    assert shown == registry.formats_markdown()
