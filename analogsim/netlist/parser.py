"""The generic patchboard parser: text -> :class:`~analogsim.netlist.ir.Board`.

Each line is split into words (keeping their columns), its first word looked
up in the grammar table (:mod:`.grammar`), and the remaining words bound to
the fields of that rule.  Parsing stops at the first malformed line with a
:class:`~analogsim.errors.ParseError` naming file, line and column; the
semantic checks (nets, loops, profile limits) come later, in
:mod:`analogsim.check`, and are collected together.
"""

from __future__ import annotations

import io
import math
import os
import tokenize
from dataclasses import dataclass
from pathlib import Path

from ..elements import ALIASES, ELEMENTS, element_rule, kinds_listed
from ..errors import AnalogsimError, Location, ParseError, counted, did_you_mean
from ..expr import parse_expr
from ..io.files import FolderRules, read_text, resolve_inside
from ..io.output import note_input
from ..io.tables import CsvRules, csv_rows
from . import grammar as g
from .ir import Board, Channel, Comment, Element, Include, Input, Param, Table, TimeBase

__all__ = ["load_board", "parse_board", "Word", "split_words", "resolve_beside", "BOARD_FOLDER", "BOARD_CSV"]

#: What a board says of a file it names that lies outside its folder.
BOARD_FOLDER = FolderRules(
    outside="file {name!r} lies outside the board's folder",
    unresolvable="file {name!r}: cannot resolve the path ({err})",
)


def _to_float(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _is_number(text: str) -> bool:
    return _to_float(text) is not None


#: What a board says of a table CSV it cannot split (at the `table` line); its numbers are Python's.
BOARD_CSV = CsvRules(
    bad_line="table CSV {target} cannot be read: {err}", empty="table CSV {target} is empty", is_number=_is_number
)


@dataclass(frozen=True)
class Word:
    text: str
    col: int  # 1-based


def split_words(line: str) -> tuple[list[Word], str]:
    """Words of a line with their columns, and its trailing comment (``# ...``)."""
    words: list[Word] = []
    comment = ""
    i, n = 0, len(line)
    while i < n:
        ch = line[i]
        if ch.isspace():
            i += 1
            continue
        if ch == "#":
            comment = line[i + 1 :].strip()
            break
        start = i
        while i < n and not line[i].isspace() and line[i] != "#":
            i += 1
        words.append(Word(line[start:i], start + 1))
    return words, comment


def load_board(path: str | os.PathLike) -> Board:
    """Read and parse a patchboard file (``.board``)."""
    text = read_text(path, "board")
    return parse_board(text, str(path))


def parse_board(text: str, path: str = "<board>") -> Board:
    """Parse the text of a board; ``path`` is used for messages and relative files."""
    return _BoardParser(text, path).parse()


def resolve_beside(path: str, relative: str, loc: Location, allow_outside: bool = False) -> Path:
    """A file named in a board, resolved beside it; it may not leave the board's folder."""
    return resolve_inside(relative, loc, BOARD_FOLDER, beside=path, allow=allow_outside)


class _BoardParser:
    def __init__(self, text: str, path: str, stack: tuple[Path, ...] | None = None, budget: list[int] | None = None):
        self.path = path
        # the files being read, outermost first (include-cycle check), and the elements
        # left to the whole flattened board (shared by every block it includes)
        self.stack = stack if stack is not None else _own_stack(path)
        self.budget = budget if budget is not None else [g.MAX_STATEMENTS]
        self.includes: list[Include] = []
        self.lines = text.splitlines()
        self.header: dict[str, object] = {}
        self.header_locs: list[tuple[str, Location]] = []
        self.header_comments: list[tuple[str, str]] = []
        self.params: list[Param] = []
        self.tables: list[Table] = []
        self.elements: list[Element] = []
        self.channels: list[Channel] = []
        self.comments: list[Comment] = []
        self.order: list[tuple[str, int]] = []
        # name -> what it names, by what is named: one look-up per statement, not a scan of the board
        self.named: dict[str, dict[str, object]] = {"param": {}, "table": {}, "element": {}, "channel": {}, "include": {}}

    def add_named(self, what: str, name: str, item, into: list) -> None:
        """``item`` joins the board's ``into`` list under ``name`` (a name of kind ``what``)."""
        self.named[what].setdefault(name, item)
        into.append(item)

    def loc(self, lineno: int, col: int | None = None) -> Location:
        return Location(self.path, lineno, col)

    # -- driver ----------------------------------------------------------------------
    def parse(self) -> Board:
        if len(self.lines) > g.MAX_STATEMENTS * 4:
            raise ParseError(f"more than {g.MAX_STATEMENTS * 4} lines", self.loc(1))
        i = 0
        statements = 0
        while i < len(self.lines):
            lineno = i + 1
            words, comment = split_words(self.lines[i])
            i += 1
            if not words:
                if comment or self.lines[i - 1].lstrip().startswith("#"):
                    raw = self.lines[i - 1].lstrip()[1:].rstrip()  # keep the author's indentation
                    self.comments.append(Comment(raw, self.loc(lineno, 1)))
                    self.order.append(("comment", len(self.comments) - 1))
                else:
                    self.order.append(("blank", 0))  # kept so a written board keeps its layout
                continue
            statements += 1
            if statements > g.MAX_STATEMENTS:
                raise ParseError(f"more than {g.MAX_STATEMENTS} statements", self.loc(lineno))
            head = words[0].text
            rule = g.STATEMENTS.get(head)
            if rule is not None and rule.keyword == "include":
                self.on_include(words, comment, lineno)  # free-form bindings: not the generic binder
            elif rule is not None:
                bound = self.bind(rule, words, lineno)
                if rule.keyword == "table" and "file" not in bound:
                    i = self.inline_table(bound, words, comment, lineno, i)
                else:
                    getattr(self, f"on_{rule.keyword}")(bound, words, comment, lineno)
            elif g.DESIGNATOR_RE.match(head):
                self.on_element(words, comment, lineno)
            elif head == "end":
                raise ParseError("`end` without an open `table` block", self.loc(lineno, words[0].col))
            else:
                raise ParseError(
                    f"unknown statement {head!r}{did_you_mean(head, g.STATEMENTS)}: expected one of {', '.join(g.STATEMENTS)}, "
                    f"or an element line `{g.ELEMENT_FORM}`",
                    self.loc(lineno, words[0].col),
                )
        if not self.elements:
            raise ParseError("empty board: no element lines", self.loc(max(1, len(self.lines))))
        return self.build()

    def build(self) -> Board:
        h = self.header
        connections = 0
        for el in self.elements:  # the whole board, blocks included
            connections += len(el.inputs)
            if connections > g.MAX_CONNECTIONS:
                raise ParseError(f"more than {g.MAX_CONNECTIONS} input connections on the board", el.location)
        return Board(
            path=self.path,
            title=h.get("title", ""),
            profile=h.get("profile", "ideal"),
            operate=h.get("operate"),
            time=h.get("time", TimeBase()),
            problem=h.get("problem", ""),
            params=tuple(self.params),
            tables=tuple(self.tables),
            elements=tuple(self.elements),
            channels=tuple(self.channels),
            includes=tuple(self.includes),
            comments=tuple(self.comments),
            order=tuple(self.order),
            header_locations=tuple(self.header_locs),
            header_comments=tuple(self.header_comments),
        )

    # -- generic binding of words to a rule's fields ---------------------------------
    def bind(self, rule: g.BoardRule, words: list[Word], lineno: int) -> dict[str, tuple[object, Location]]:
        positional = [f for f in rule.fields if not f.keyword]
        keywords = {f.name: f for f in rule.fields if f.keyword}
        bound: dict[str, tuple[object, Location]] = {}
        rest = words[1:]
        for fi, fld in enumerate(positional):
            if fld.type == "text":
                if not rest:
                    raise ParseError(f"`{rule.keyword}` needs {fld.name}: expected `{rule.form}`", self.loc(lineno, words[-1].col))
                start = rest[0].col - 1
                line = self.lines[lineno - 1]
                text = line[start:].split("#", 1)[0].strip()
                bound[fld.name] = (text, self.loc(lineno, rest[0].col))
                rest = []
                break
            if not rest or "=" in rest[0].text and fld.type != "word":
                if fld.required:
                    where = rest[0].col if rest else len(self.lines[lineno - 1]) + 1
                    raise ParseError(f"`{rule.keyword}` needs {fld.name}: expected `{rule.form}`", self.loc(lineno, where))
                break
            word = rest.pop(0)
            bound[fld.name] = (self.convert(fld, word, lineno, rule.keyword), self.loc(lineno, word.col))
        for word in rest:
            key, sep, value = word.text.partition("=")
            if not sep or key not in keywords:
                expected = ", ".join(f"{k}=" for k in keywords) or "nothing more"
                raise ParseError(f"unexpected {word.text!r} in `{rule.keyword}`: expected {expected}", self.loc(lineno, word.col))
            if key in bound:
                raise ParseError(f"{key}= given twice", self.loc(lineno, word.col))
            vword = Word(value, word.col + len(key) + 1)
            bound[key] = (self.convert(keywords[key], vword, lineno, rule.keyword), self.loc(lineno, word.col))
        return bound

    def convert(self, fld: g.Field, word: Word, lineno: int, keyword: str):
        loc = self.loc(lineno, word.col)
        text = word.text
        if fld.type == "name":
            if not g.NAME_RE.match(text):
                raise ParseError(f"{fld.name} {text!r} is not a name: expected a letter, then letters, digits or _", loc)
            return text
        if fld.type == "net":
            return self.net_name(text, loc)
        if fld.type == "number":
            return self.number(text, loc, f"{keyword} {fld.name}")
        if fld.type == "expr":
            return parse_expr(text, loc)
        if fld.type in ("word", "path"):
            if not text:
                raise ParseError(f"{fld.name} is empty", loc)
            return text
        raise AssertionError(fld.type)

    def net_name(self, text: str, loc: Location) -> str:
        if not g.NET_RE.match(text):
            raise ParseError(
                f"net {text!r} is not a net name: expected a letter, + or -, then letters, digits, _ ' . + -", loc
            )
        return text

    @staticmethod
    def number(text: str, loc: Location, what: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise ParseError(f"{what} {text!r} is not a number", loc) from None
        if not math.isfinite(value):
            raise ParseError(f"{what} is {text}, expected a finite number", loc)
        return value

    # -- header statements -------------------------------------------------------------
    def set_header(self, key: str, value, lineno: int, col: int = 1, comment: str = "") -> None:
        if key in self.header:
            raise ParseError(f"`{key}` given twice (first at line {dict(self.header_locs)[key].line})", self.loc(lineno, col))
        self.header[key] = value
        self.header_locs.append((key, self.loc(lineno, col)))
        self.order.append((key, 0))
        if comment:
            self.header_comments.append((key, comment))

    def on_title(self, b, words, comment, lineno):
        self.set_header("title", b["text"][0], lineno, comment=comment)

    def on_profile(self, b, words, comment, lineno):
        self.set_header("profile", b["name"][0], lineno, comment=comment)

    def on_operate(self, b, words, comment, lineno):
        self.set_header("operate", b["seconds"][0], lineno, comment=comment)

    def on_problem(self, b, words, comment, lineno):
        # the problem file lies beside the board like its tables, whether this command reads it or
        # not (`check` does), and no output may replace it
        note_input(resolve_beside(self.path, b["path"][0], b["path"][1]), "problem file the board names")
        self.set_header("problem", b["path"][0], lineno, comment=comment)

    def on_time(self, b, words, comment, lineno):
        tb = TimeBase(
            unit=b["unit"][0],
            per_second=b.get("per_second", (1.0,))[0],
            start=b.get("start", (0.0,))[0],
            location=self.loc(lineno, 1),
        )
        if tb.per_second <= 0:
            raise ParseError("time per_second must be positive", b["per_second"][1])
        self.set_header("time", tb, lineno, comment=comment)

    def on_param(self, b, words, comment, lineno):
        if b["="][0] != "=":
            raise ParseError("expected `param NAME = FORMULA`", b["="][1])
        name = b["name"][0]
        if name in self.named["param"]:
            raise ParseError(f"param {name!r} defined twice", b["name"][1])
        expr = parse_expr(b["expr"][0], b["expr"][1])
        self.add_named("param", name, Param(name, expr, comment, self.loc(lineno, 1)), self.params)
        self.order.append(("param", len(self.params) - 1))

    def on_channel(self, b, words, comment, lineno):
        name = b["name"][0]
        if name in self.named["channel"]:
            raise ParseError(f"channel {name!r} defined twice", b["name"][1])
        scale = b.get("scale", (1.0,))[0]
        if scale == 0:
            raise ParseError("channel scale must not be 0", b["scale"][1])
        ch = Channel(
            name, b["net"][0], scale, b.get("unit", ("",))[0], b.get("var", ("",))[0], comment, self.loc(lineno, 1)
        )
        self.add_named("channel", name, ch, self.channels)
        self.order.append(("channel", len(self.channels) - 1))

    # -- tables --------------------------------------------------------------------------
    def on_table(self, b, words, comment, lineno):
        name = b["name"][0]
        loc = b["file"][1]
        target = resolve_beside(self.path, b["file"][0], loc)
        try:
            text = read_text(target, "table CSV")
        except AnalogsimError as err:
            raise ParseError(f"table {name!r}: {err.message} ({b['file'][0]})", loc) from None
        xs, ys = self.csv_columns(text, b, loc, str(target))
        source = tuple((k, str(b[k][0]) if k not in ("xscale", "yscale") else repr(b[k][0]))
                       for k in ("file", "x", "y", "xscale", "yscale") if k in b)
        xscale = b.get("xscale", (1.0,))[0]
        yscale = b.get("yscale", (1.0,))[0]
        self.add_table(name, [x * xscale for x in xs], [y * yscale for y in ys], source, comment, lineno)

    def csv_columns(self, text: str, b, loc: Location, target: str):
        table = csv_rows(text, target, BOARD_CSV, where=loc, target=target)
        header = table.first()
        has_header = table.header is not None

        def column(key: str, default: int) -> int:
            if key not in b:
                return default
            want = b[key][0]
            if has_header and want in header:
                return header.index(want)
            raise ParseError(f"table CSV has no column {want!r} (columns: {', '.join(header)})", b[key][1])

        ix, iy = column("x", 0), column("y", 1)
        xs, ys = [], []
        for n, (_, row) in enumerate(table.rows, start=2 if has_header else 1):
            if max(ix, iy) >= len(row) or not row[ix].strip() or not row[iy].strip():
                continue  # a short or blank cell: no point in this row
            for i in (ix, iy):
                cell = row[i].strip()
                value = _to_float(cell)
                if value is None or not math.isfinite(value):
                    raise ParseError(f"{cell!r} is not a finite number (in {target}, row {n})", loc)
            xs.append(float(row[ix]))
            ys.append(float(row[iy]))
        return xs, ys

    def inline_table(self, b, words, comment, lineno, i) -> int:
        name = b["name"][0]
        xs: list[float] = []
        ys: list[float] = []
        while i < len(self.lines):
            rowno = i + 1
            rwords, _ = split_words(self.lines[i])
            i += 1
            if not rwords:
                continue
            if rwords[0].text == "end" and len(rwords) == 1:
                self.add_table(name, xs, ys, (), comment, lineno)
                return i
            if len(rwords) != 2:
                raise ParseError(
                    f"table {name!r} row: expected two numbers `X Y` or `end`, found {len(rwords)} words",
                    self.loc(rowno, rwords[0].col),
                )
            xs.append(self.number(rwords[0].text, self.loc(rowno, rwords[0].col), f"table {name} x"))
            ys.append(self.number(rwords[1].text, self.loc(rowno, rwords[1].col), f"table {name} y"))
        raise ParseError(f"table {name!r} is not closed by `end`", self.loc(lineno, 1))

    def add_table(self, name, xs, ys, source, comment, lineno):
        loc = self.loc(lineno, 1)
        if name in self.named["table"]:
            raise ParseError(f"table {name!r} defined twice", loc)
        if len(xs) < 2:
            raise ParseError(f"table {name!r} has {len(xs)} points, expected at least 2", loc)
        if len(xs) > g.MAX_TABLE_POINTS:
            raise ParseError(f"table {name!r} has {len(xs)} points, more than the limit of {g.MAX_TABLE_POINTS}", loc)
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise ParseError(f"table {name!r}: breakpoints must increase strictly", loc)
        self.add_named("table", name, Table(name, tuple(xs), tuple(ys), source, comment, loc), self.tables)
        self.order.append(("table", len(self.tables) - 1))

    # -- elements --------------------------------------------------------------------------
    def on_element(self, words: list[Word], comment: str, lineno: int) -> None:
        des = words[0]
        if len(words) < 3:
            raise ParseError(
                f"element {des.text}: expected `{g.ELEMENT_FORM}`", self.loc(lineno, words[-1].col)
            )
        kind_word, out_word = words[1], words[2]
        if len(words) - 3 > g.MAX_INPUTS + 8:  # inputs and settings: refused before they are read
            raise ParseError(f"element {des.text} has {len(words) - 3} inputs and settings, more than the limit of {g.MAX_INPUTS} inputs", self.loc(lineno, words[3].col))
        rule = element_rule(kind_word.text)
        if rule is None:
            raise ParseError(
                f"element {des.text}: unknown kind {kind_word.text!r}{did_you_mean(kind_word.text, ALIASES)}, expected one of "
                f"{kinds_listed()}",
                self.loc(lineno, kind_word.col),
            )
        first = self.named["element"].get(des.text)
        if first is not None:
            raise ParseError(f"duplicate designator {des.text} (first at line {first.location.line})", self.loc(lineno, des.col))
        if "=" in out_word.text or "*" in out_word.text:
            raise ParseError(f"element {des.text}: expected its output net after the kind, found {out_word.text!r}", self.loc(lineno, out_word.col))
        output = self.net_name(out_word.text, self.loc(lineno, out_word.col))
        inputs: list[Input] = []
        params: list[tuple[str, str]] = []
        for word in words[3:]:
            loc = self.loc(lineno, word.col)
            if "=" in word.text:
                key, _, value = word.text.partition("=")
                spec = rule.param_spec(key)
                if spec is None:
                    allowed = ", ".join(f"{p.name}=" for p in rule.params) or "no settings"
                    raise ParseError(f"element {des.text} ({rule.kind}): unknown setting {key!r}, expected {allowed}", loc)
                if any(k == key for k, _ in params):
                    raise ParseError(f"element {des.text}: {key}= given twice", loc)
                if not value:
                    raise ParseError(f"element {des.text}: {key}= has no value", loc)
                self.check_param(des.text, spec, value, Location(self.path, lineno, word.col + len(key) + 1))
                params.append((key, value))
                continue
            if params:
                raise ParseError(f"element {des.text}: input {word.text!r} after settings; inputs come first", loc)
            inputs.append(self.input(des.text, rule, word, lineno))
        if len(inputs) > g.MAX_INPUTS:
            raise ParseError(f"element {des.text} has {len(inputs)} inputs, more than the limit of {g.MAX_INPUTS}", self.loc(lineno, des.col))
        for spec in rule.params:
            if spec.required and spec.name not in dict(params):
                raise ParseError(f"element {des.text} ({rule.kind}) needs {spec.name}=: {spec.doc}", self.loc(lineno, des.col))
        if len(inputs) < rule.min_inputs or (rule.max_inputs is not None and len(inputs) > rule.max_inputs):
            raise ParseError(
                f"element {des.text} ({rule.kind}) has {counted(len(inputs), 'input')}, expected {rule.inputs_text}",
                self.loc(lineno, (words[3].col if len(words) > 3 else out_word.col)),
            )
        el = Element(des.text, rule.kind, output, tuple(inputs), tuple(params), comment, self.loc(lineno, des.col))
        self.add_named("element", des.text, el, self.elements)
        self.order.append(("element", len(self.elements) - 1))

    def input(self, designator: str, rule, word: Word, lineno: int) -> Input:
        loc = self.loc(lineno, word.col)
        net, star, gain_text = word.text.rpartition("*") if "*" in word.text else (word.text, "", "")
        if star:
            if not rule.gains:
                raise ParseError(f"element {designator} ({rule.kind}) inputs take no gain: found {word.text!r}", loc)
            gain = self.number(gain_text, Location(self.path, lineno, word.col + len(net) + 1), f"input gain of {designator}")
            if gain <= 0:
                raise ParseError(
                    f"input gain of {designator} is {gain_text}: gains are positive (use an inverter for a sign)", loc
                )
        else:
            gain = 1.0
        return Input(self.net_name(net, loc), gain, loc)

    def check_param(self, designator: str, spec, value: str, loc: Location) -> None:
        if spec.kind == "expr":
            parse_expr(value, loc)
        elif spec.kind == "net-or-expr":
            if not g.NET_RE.match(value):
                parse_expr(value, loc)
        elif spec.kind == "table":
            if not g.NAME_RE.match(value):
                raise ParseError(f"element {designator}: table name {value!r} is not a name", loc)

    # -- include: a block placed on the board -----------------------------------------------
    def on_include(self, words: list[Word], comment: str, lineno: int) -> None:
        form = g.STATEMENTS["include"].form
        if len(words) < 3:
            raise ParseError(f"`include` needs a prefix and a block file: expected `{form}`", self.loc(lineno, words[-1].col))
        pword, fword = words[1], words[2]
        prefix = pword.text
        if not g.NAME_RE.match(prefix) or "=" in prefix:
            raise ParseError(f"include prefix {prefix!r} is not a name: expected a letter, then letters, digits or _", self.loc(lineno, pword.col))
        first = self.named["include"].get(prefix)
        if first is not None:
            raise ParseError(f"include prefix {prefix} used twice (first at line {first.location.line})", self.loc(lineno, pword.col))
        bindings: list[tuple[str, str, Location]] = []
        for word in words[3:]:
            key, sep, value = word.text.partition("=")
            if not sep or not key or not value:
                raise ParseError(f"include {prefix}: expected NET=NET or PARAM=FORMULA, found {word.text!r}", self.loc(lineno, word.col))
            if any(k == key for k, _, _ in bindings):
                raise ParseError(f"include {prefix}: {key}= given twice", self.loc(lineno, word.col))
            bindings.append((key, value, Location(self.path, lineno, word.col + len(key) + 1)))
        floc = self.loc(lineno, fword.col)
        target = resolve_beside(self.path, fword.text, floc)
        chain = [*self.stack, target]
        if target in self.stack:
            names = " -> ".join(p.name for p in chain[chain.index(target):])
            raise ParseError(f"include {prefix}: include cycle {names}", floc)
        if len(self.stack) > g.MAX_INCLUDE_DEPTH:
            raise ParseError(f"include {prefix}: blocks nested more than {g.MAX_INCLUDE_DEPTH} deep", floc)
        try:
            text = read_text(target, "block")
        except AnalogsimError as err:
            raise ParseError(f"include {prefix}: {err.message} ({fword.text})", floc) from None
        block = _BoardParser(text, str(target), tuple(chain), self.budget).parse()
        self.flatten(block, prefix, fword.text, bindings, lineno)
        include = Include(prefix, fword.text, tuple((k, v) for k, v, _ in bindings), comment, self.loc(lineno, 1))
        self.add_named("include", prefix, include, self.includes)
        self.order.append(("include", len(self.includes) - 1))

    def flatten(self, block: Board, prefix: str, rel: str, bindings, lineno: int) -> None:
        """Add the block's params, tables and elements, renamed for this instance."""
        here = self.loc(lineno, 1)
        driven = {el.output for el in block.elements}
        nets = set(block.nets()) | {v for el in block.elements for k, v in el.params if k == "ic" and v in driven}
        params = {p.name for p in block.params}
        net_map: dict[str, str] = {}
        overrides: dict[str, object] = {}
        for key, value, loc in bindings:
            if key in params and key in nets:
                raise ParseError(f"include {prefix}: {key!r} is both a param and a net of {rel}; rename one in the block", loc)
            if key in params:
                overrides[key] = parse_expr(value, loc)
            elif key in nets:
                net_map[key] = self.net_name(value, loc)
            else:
                raise ParseError(
                    f"include {prefix}: block {rel} has no param or net {key!r} "
                    f"(params: {', '.join(sorted(params)) or 'none'}; nets: {', '.join(sorted(nets))})",
                    loc,
                )
        loose = sorted(n for n in nets - driven if n not in net_map)
        if loose:
            raise ParseError(
                f"include {prefix}: block {rel} reads {', '.join(repr(n) for n in loose)}, which it does not drive; "
                f"connect {'each' if len(loose) > 1 else 'it'} to a net of this board ({loose[0]}=NET)",
                here,
            )

        def net(name: str) -> str:
            return self.net_name(net_map[name] if name in net_map else f"{prefix}.{name}", here)

        def name(kind: str, old: str) -> str:
            new = f"{prefix}_{old}"
            if not g.NAME_RE.match(new):
                raise ParseError(f"include {prefix}: {kind} name {new!r} is too long (64 characters at most)", here)
            return new

        pmap = {p: name("param", p) for p in params}
        tmap = {t.name: name("table", t.name) for t in block.tables}
        for p in block.params:
            new = pmap[p.name]
            if new in self.named["param"]:
                raise ParseError(f"include {prefix}: param {new!r} is already defined", here)
            expr = overrides.get(p.name) or parse_expr(_rename_names(p.expr.text, pmap), p.location)
            self.add_named("param", new, Param(new, expr, p.comment, p.location), self.params)
        for tb in block.tables:
            if tmap[tb.name] in self.named["table"]:
                raise ParseError(f"include {prefix}: table {tmap[tb.name]!r} is already defined", here)
            self.add_named("table", tmap[tb.name], Table(tmap[tb.name], tb.x, tb.y, tb.source, tb.comment, tb.location), self.tables)
        self.budget[0] -= len(block.elements)
        if self.budget[0] < 0:
            raise ParseError(f"include {prefix}: the flattened board has more than {g.MAX_STATEMENTS} elements", here)
        for el in block.elements:
            designator = f"{prefix}.{el.designator}"
            if designator in self.named["element"]:
                raise ParseError(f"include {prefix}: designator {designator} is already used", here)
            settings = []
            for key, value in el.params:
                spec = ELEMENTS[el.kind].param_spec(key)
                if spec.kind == "net-or-expr" and value in nets:
                    value = net(value)
                elif spec.kind in ("expr", "net-or-expr"):
                    value = _rename_names(value, pmap)
                elif spec.kind == "table":
                    value = tmap.get(value, value)
                settings.append((key, value))
            inputs = tuple(Input(net(i.net), i.gain, i.location) for i in el.inputs)
            element = Element(designator, el.kind, net(el.output), inputs, tuple(settings), el.comment, el.location)
            self.add_named("element", designator, element, self.elements)


def _own_stack(path: str) -> tuple[Path, ...]:
    return () if not path or path.startswith("<") else (Path(path).resolve(),)


def _rename_names(text: str, mapping: dict[str, str]) -> str:
    """``text`` (a one-line formula) with the names in ``mapping`` replaced, nothing else touched."""
    if not mapping:
        return text
    out, last = [], 0
    try:
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type == tokenize.NAME and tok.string in mapping and tok.start[0] == 1:
                out += [text[last : tok.start[1]], mapping[tok.string]]
                last = tok.end[1]
    except (tokenize.TokenError, SyntaxError):  # pragma: no cover - the text parsed as a formula already
        return text
    return "".join(out) + text[last:]

