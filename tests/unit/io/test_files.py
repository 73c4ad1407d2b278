"""The one text reader and the folder rule (analogsim.io.files)."""

from __future__ import annotations

import os

import pytest

from analogsim.errors import Location, ParseError, ProblemError
from analogsim.io import files
from analogsim.io.files import ABSENT, DOCUMENT, FolderRules, TextRules, decode_text, read_text, resolve_inside

# messages of every kind a file can fail in, each naming the words it is given
RULES = TextRules(
    missing="M {kind} {path}",
    unreadable="U {reason}",
    too_big="B {size}>{limit}",
    not_utf8="8 {byte:#04x}",
    nul="N {kind}",
    limit=10,
)


def test_reads_utf8_and_drops_a_byte_order_mark(tmp_path):
    path = tmp_path / "a.board"
    path.write_bytes(b"\xef\xbb\xbfR1 ref one\n")
    assert read_text(path) == "R1 ref one\n"


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: None, "no such board file"),
        (lambda p: p.mkdir(), "is a folder, expected a board file"),
        (lambda p: os.mkfifo(p), "is not a regular file, expected a board file"),
        (lambda p: p.write_bytes(b"x" * (files.MAX_FILE_BYTES + 1)), f"board file is {files.MAX_FILE_BYTES + 1} bytes, more than the limit of {files.MAX_FILE_BYTES}"),
    ],
)
def test_every_way_a_file_cannot_be_read_is_one_error_about_the_file(tmp_path, make, message):
    path = tmp_path / "a.board"
    make(path)
    with pytest.raises(ParseError) as info:
        read_text(path)
    assert info.value.message == message and info.value.location == Location(str(path))


def test_bad_bytes_name_their_line(tmp_path):
    path = tmp_path / "a.board"
    path.write_bytes(b"one\ntwo \x00\n")
    with pytest.raises(ParseError, match="a NUL byte: this is not a block text file") as info:
        read_text(path, "block")
    assert (info.value.line, info.value.col) == (2, None)
    path.write_bytes(b"one\ntwo\n\xff\n")
    with pytest.raises(ParseError, match="byte 0xff is not UTF-8 text") as info:
        read_text(path)
    assert (info.value.line, info.value.col) == (3, None)


def test_the_rules_say_what_each_error_says(tmp_path):
    path = tmp_path / "f"
    with pytest.raises(ParseError, match=f"error: M table {path}$"):
        read_text(path, "table", RULES)
    path.mkdir()  # no folder or irregular message: the missing one
    with pytest.raises(ParseError, match="error: M "):
        read_text(path, "table", RULES)
    path.rmdir()
    path.write_bytes(b"x" * 11)
    with pytest.raises(ParseError, match="error: B 11>10$"):
        read_text(path, "table", RULES)
    path.write_bytes(b"ab\n\x00")
    with pytest.raises(ParseError, match="error: N table$"):
        read_text(path, "table", RULES)
    path.write_bytes(b"ab\ncd\xfe")
    with pytest.raises(ParseError, match="error: 8 0xfe$") as info:
        read_text(path, "table", RULES)
    assert info.value.line == 2


def test_where_and_shown_place_the_errors(tmp_path):
    path = tmp_path / "t.csv"
    stated = Location("p.problem", 4, 1)
    with pytest.raises(ParseError) as info:
        read_text(path, rules=RULES, where=stated, shown="data/t.csv")
    assert info.value.location == stated  # about the file as a whole: where it is named
    path.write_bytes(b"\n\n\xff")
    with pytest.raises(ParseError) as info:
        read_text(path, rules=RULES, where=stated, shown="data/t.csv")
    assert info.value.location == Location("data/t.csv", 3)  # at a line of it: the file as shown


def test_error_class_column_and_what_counts_as_missing(tmp_path):
    rules = TextRules(
        missing="gone", unreadable="U {reason}", too_big="B", not_utf8="8", error=ProblemError, utf8_column=True
    )
    (tmp_path / "plain").write_text("x")
    beyond = tmp_path / "plain" / "f"  # a file where a folder should be
    with pytest.raises(ProblemError, match="error: U Not a directory$"):
        read_text(beyond, rules=rules)
    with pytest.raises(ProblemError, match="error: gone$"):
        read_text(beyond, rules=TextRules(**{**rules.__dict__, "absent_errnos": ABSENT}))
    with pytest.raises(ParseError) as info:  # an error at a line is a ParseError whatever the rules
        decode_text(b"ab\ncd\xff", "p", rules=rules)
    assert type(info.value) is ParseError and (info.value.line, info.value.col) == (2, 3)
    with pytest.raises(ProblemError, match="error: B$"):
        decode_text(b"x" * (rules.limit + 1), "p", rules=rules)


def test_a_nul_is_left_to_the_parser_unless_the_rules_refuse_it():
    quiet = TextRules(missing="m", unreadable="u", too_big="b", not_utf8="8")
    assert decode_text(b"a\x00b", "p", rules=quiet) == "a\x00b"
    with pytest.raises(ParseError, match="a NUL byte"):
        decode_text(b"a\x00b", "p", rules=DOCUMENT)


# -- the folder rule ------------------------------------------------------------------------

BOARDISH = FolderRules(outside="out {name!r}", unresolvable="bad {name!r}: {err}")
STRICT = FolderRules(outside="out {name} {root}", unresolvable="bad", absolute="abs {name}", empty="empty")


@pytest.fixture
def folder(tmp_path):
    inside = tmp_path / "in"
    (inside / "sub").mkdir(parents=True)
    (inside / "sub" / "t.csv").write_text("x,y\n")
    (tmp_path / "out.csv").write_text("x,y\n")
    return inside


def test_names_resolve_beside_the_naming_file_or_in_a_folder(folder):
    here = Location("b.board", 1, 1)
    board = str(folder / "b.board")
    assert resolve_inside("sub/t.csv", here, BOARDISH, beside=board) == folder / "sub" / "t.csv"
    assert resolve_inside("t.csv", here, BOARDISH, folder=folder / "sub") == folder / "sub" / "t.csv"
    assert resolve_inside("sub/../sub/t.csv", here, BOARDISH, folder=folder) == folder / "sub" / "t.csv"


@pytest.mark.parametrize("name", ["../out.csv", "sub/../../out.csv", "LINK", "ABS"])
def test_nothing_outside_the_folder_is_read(folder, name):
    os.symlink(folder.parent / "out.csv", folder / "link.csv")
    name = {"LINK": "link.csv", "ABS": str(folder.parent / "out.csv")}.get(name, name)
    here = Location("b.board", 3, 7)
    with pytest.raises(ParseError, match=f"error: out {name!r}$") as info:
        resolve_inside(name, here, BOARDISH, folder=folder)
    assert info.value.location == here
    with files.allow_outside():  # the user's permission, for the block only
        assert resolve_inside(name, here, BOARDISH, folder=folder) == (folder.parent / "out.csv").resolve()
    assert resolve_inside(name, here, BOARDISH, folder=folder, allow=True) == (folder.parent / "out.csv").resolve()
    with pytest.raises(ParseError):
        resolve_inside(name, here, BOARDISH, folder=folder)


def test_strict_rules_refuse_absolute_and_empty_names_and_name_the_folder(folder):
    here = Location("p.problem", 2, 1)
    with pytest.raises(ParseError, match="error: abs /etc/hosts$"):
        resolve_inside("/etc/hosts", here, STRICT, folder=folder)
    for name in ("", "a\x00b"):
        with pytest.raises(ParseError, match="error: empty$"):
            resolve_inside(name, here, STRICT, folder=folder)
    with pytest.raises(ParseError, match=f"error: out ../out.csv {folder}$"):
        resolve_inside("../out.csv", here, STRICT, folder=folder)


def test_a_symlink_loop_cannot_be_resolved(folder):
    os.symlink("loop.csv", folder / "loop.csv")
    with pytest.raises(ParseError, match="error: bad 'loop.csv': "):
        resolve_inside("loop.csv", Location("b.board"), BOARDISH, folder=folder)
