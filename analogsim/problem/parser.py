"""The generic parser: problem-file text → statements.

Each line is looked up by its first word in :data:`.grammar.STATEMENTS` and
its remaining words are bound to the rule's fields.  Nothing here knows the
meaning of a statement; cross-statement checks (names declared, one eq per
variable ...) are the builder's.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import Location, ParseError, ProblemError, did_you_mean
from ..io.files import ABSENT, TextRules, decode_text, read_text
from ..io.tables import read_csv_table
from .formula import parse_formula
from .grammar import DERIVATIVE, MAX_FILE_BYTES, MAX_STATEMENTS, STATEMENTS, Field, ProblemRule
from .names import MAX_ORDER, check_name
from .statements import Statement
from .tables import read_inline_table

__all__ = ["parse_statements", "read_problem_text", "decode_problem_bytes", "PROBLEM_TEXT"]

_WORD = re.compile(r"\S+")
# a key=value option: the key starts the text or follows a space; "==" is not "="
_OPTION = re.compile(r"(?:(?<=\s)|^)([A-Za-z_][A-Za-z0-9_]*)\s*=(?!=)")
_REF = re.compile(r"([^\s=']*)('*)")
_SIGNATURE = re.compile(r"([^\s=(]*)\s*\(\s*([^\s)]*)\s*\)")


#: How a problem file is read, and what is said when it cannot be.
PROBLEM_TEXT = TextRules(
    missing="problem file not found: {path!r}",
    unreadable="cannot read problem file: {reason}",
    too_big="file is {size} bytes, more than the {limit} allowed",
    not_utf8="byte {byte:#04x} is not UTF-8 text; a problem file is plain UTF-8 text",
    irregular="{path!r} is not a file; expected a .problem file",
    utf8_column=True,
    absent_errnos=ABSENT,
    error=ProblemError,
    limit=MAX_FILE_BYTES,
)


def read_problem_text(path: str | Path) -> str:
    """The text of problem file ``path``, refused if missing, too big, empty or not UTF-8 text.

    Raises
    ------
    ProblemError
        the file cannot be read, or is not a text file of at most
        :data:`MAX_FILE_BYTES` bytes.
    """
    return read_text(path, "problem", PROBLEM_TEXT)


def decode_problem_bytes(data: bytes, path: str) -> str:
    """``data`` as text, or one error naming the line and column of the first bad byte."""
    return decode_text(data, path, "problem", PROBLEM_TEXT)


def parse_statements(text: str, path: str = "<string>", base_dir: Path | None = None) -> tuple[Statement, ...]:
    """Statements of problem-file ``text``; tables named ``file=`` are read from ``base_dir``.

    Raises
    ------
    ParseError, ExpressionError
        for the first line that does not follow the grammar.
    """
    if base_dir is None:
        base_dir = Path(path).parent if not path.startswith("<") else Path.cwd()
    lines = text.split("\n")
    statements: list[Statement] = []
    i = 0
    while i < len(lines):
        number = i + 1
        line = _strip_comment(lines[i], path, number)
        i += 1
        m = _WORD.search(line)
        if m is None:
            continue
        if len(statements) >= MAX_STATEMENTS:
            raise ParseError(f"more than {MAX_STATEMENTS} statements", Location(path, number, 1))
        loc = Location(path, number, m.start() + 1)
        rule = STATEMENTS.get(m.group())
        if rule is None:
            raise _unknown_keyword(m.group(), loc)
        values, cols = _read_fields(rule, line, m.end(), loc)
        if rule.block:
            i = _read_points(values, cols, lines, i, path, base_dir, loc)
        statements.append(rule.statement(location=loc, cols=tuple(cols.items()), **values))
    if not statements:
        raise ProblemError(
            "empty problem file: expected statements such as 'independent t from=0 to=1', 'var x' and 'eq x' = -x'",
            Location(path, 1 if text else None, 1 if text else None),
        )
    return tuple(statements)


def _read_points(values: dict, cols: dict, lines: list[str], i: int, path: str, base_dir: Path, loc: Location) -> int:
    """Points of a table, from its CSV file or its inline block; returns the next line index."""
    if values.get("file") is not None:
        values["x"], values["y"], values["source"] = read_csv_table(
            values["name"], values["file"], values.get("x_column"), values.get("y_column"), base_dir, loc
        )
        return i
    for column in ("x_column", "y_column"):
        if values.get(column) is not None:
            raise ParseError(
                "x= and y= select CSV columns and need file=; an inline table lists x y lines up to 'end'",
                Location(path, loc.line, cols[column]),
            )
    block, i = _read_block(values["name"], lines, i, path, loc)
    values["x"], values["y"] = read_inline_table(values["name"], block, path, loc)
    return i


def _strip_comment(line: str, path: str, number: int) -> str:
    line = line.split("#", 1)[0].rstrip("\r")
    for j, ch in enumerate(line):
        if ch != "\t" and not ch.isprintable():
            raise ParseError(f"control character {ch!r} in a problem file; expected plain text", Location(path, number, j + 1))
    return line


def _unknown_keyword(word: str, loc: Location) -> ParseError:
    if word == "end":
        return ParseError("'end' without an inline table to close", loc)
    hint = did_you_mean(word, STATEMENTS)
    shown = word if len(word) <= 30 else word[:30] + "..."
    return ParseError(
        f"unknown statement {shown!r}{hint}: expected one of {', '.join(STATEMENTS)}", loc
    )


def _read_fields(rule: ProblemRule, line: str, pos: int, loc: Location):
    values: dict[str, object] = {}
    cols: dict[str, int] = {}
    for f in rule.head:
        pos = _skip_space(line, pos)
        pos = _read_head(rule, f, line, pos, loc, values, cols)
    rest = line[pos:]
    if rule.value is None and rule.options and rest.lstrip().startswith("="):
        # "independent unit=s ...": the name is missing and an option was read as one
        raise ParseError(
            f"expected a name before the options of {rule.keyword!r}, found {values.get('name')}=; form: {rule.form}",
            Location(loc.path, loc.line, cols.get("name", pos + 1)),
        )
    if rule.value is not None:
        start = _skip_space(line, pos)
        if start >= len(line) or line[start] != "=":
            got = line[start:].strip()
            raise ParseError(
                f"expected '=' after {rule.keyword} {values.get('name')}{_quote_got(got)}; form: {rule.form}",
                Location(loc.path, loc.line, start + 1),
            )
        expr_start = _skip_space(line, start + 1)
        if expr_start >= len(line.rstrip()):
            raise ParseError(
                f"expected an expression after '='; form: {rule.form}", Location(loc.path, loc.line, start + 1)
            )
        # a rule with both "= EXPR" and options (output): the expression runs to the first " key="
        first_option = _OPTION.search(line, expr_start) if rule.options else None
        expr_end = first_option.start() if first_option else len(line)
        if not line[expr_start:expr_end].strip():
            raise ParseError(
                f"expected an expression after '='; form: {rule.form}", Location(loc.path, loc.line, start + 1)
            )
        values[rule.value.attribute] = parse_formula(line[expr_start:expr_end], Location(loc.path, loc.line, expr_start + 1))
        cols[rule.value.attribute] = expr_start + 1
        if rule.options:
            _read_options(rule, line, expr_end, loc, values, cols)
    elif rule.options:
        _read_options(rule, line, pos, loc, values, cols)
    elif rest.strip():
        start = _skip_space(line, pos)
        raise ParseError(f"unexpected {rest.strip()!r} after {rule.keyword}; form: {rule.form}", Location(loc.path, loc.line, start + 1))
    return values, cols


def _quote_got(got: str) -> str:
    return f", found {got[:30]!r}" if got else ""


def _skip_space(line: str, pos: int) -> int:
    while pos < len(line) and line[pos] in " \t":
        pos += 1
    return pos


def _read_head(rule, f: Field, line: str, pos: int, loc: Location, values: dict, cols: dict) -> int:
    where = Location(loc.path, loc.line, pos + 1)
    if f.type == "text":
        text = line[pos:].strip()
        if not text:
            raise ParseError(f"expected text after {rule.keyword!r}; form: {rule.form}", where)
        values[f.attribute] = text
        cols[f.attribute] = pos + 1
        return len(line)
    if f.type == "signature":
        m = _SIGNATURE.match(line, pos)
        if m is None or not m.group(1) or not m.group(2):
            raise ParseError(f"expected NAME(ARG) after {rule.keyword!r}, e.g. {rule.example!r}", where)
        check_name(m.group(1), rule.keyword, where)
        check_name(m.group(2), "argument", Location(loc.path, loc.line, m.start(2) + 1))
        values["name"], values["argument"] = m.group(1), m.group(2)
        cols["name"], cols["argument"] = pos + 1, m.start(2) + 1
        return m.end()
    m = _REF.match(line, pos)
    word, primes = m.group(1), m.group(2)
    if not word:
        raise ParseError(f"expected a name after {rule.keyword!r}; form: {rule.form}", where)
    if f.type == "name" and primes:
        raise ParseError(f"{rule.keyword} declares a name; {word + primes!r} has primes, expected just {word!r}", where)
    check_name(word, "variable" if f.type == DERIVATIVE else rule.keyword, where)
    values["name"] = word
    cols["name"] = pos + 1
    if f.type == DERIVATIVE:
        if len(primes) > MAX_ORDER:
            raise ParseError(f"derivative of order {len(primes)}: at most {MAX_ORDER} primes", where)
        values["order"] = len(primes)
    end = m.end()
    if end < len(line) and line[end] not in " \t=":
        raise ParseError(f"unexpected {line[end]!r} in name {line[pos:end + 1]!r}; form: {rule.form}", Location(loc.path, loc.line, end + 1))
    return end


def _read_options(rule: ProblemRule, line: str, pos: int, loc: Location, values: dict, cols: dict) -> None:
    known = {f.name: f for f in rule.options}
    matches = list(_OPTION.finditer(line, pos))
    first = matches[0].start() if matches else len(line)
    junk = line[pos:first].strip()
    if junk:
        start = _skip_space(line, pos)
        raise ParseError(
            f"unexpected {junk[:30]!r}: expected options {' '.join(k + '=' for k in known)}; form: {rule.form}",
            Location(loc.path, loc.line, start + 1),
        )
    seen: set[str] = set()
    for k, m in enumerate(matches):
        key = m.group(1)
        where = Location(loc.path, loc.line, m.start() + 1)
        if key not in known:
            hint = did_you_mean(key, known, quote="", suffix="=")
            raise ParseError(
                f"unknown option {key}={hint} for {rule.keyword}: expected {', '.join(k2 + '=' for k2 in known)}", where
            )
        if key in seen:
            raise ParseError(f"option {key}= given twice", where)
        seen.add(key)
        end = matches[k + 1].start() if k + 1 < len(matches) else len(line)
        start = _skip_space(line, m.end())
        text = line[start:end].strip()
        vloc = Location(loc.path, loc.line, start + 1)
        if not text:
            raise ParseError(f"empty value for {key}=; expected {_describe(known[key])}", vloc)
        values[known[key].attribute] = _convert(known[key], key, text, vloc)
        cols[known[key].attribute] = start + 1
    for f in rule.options:
        if f.required and f.name not in seen:
            raise ParseError(f"{rule.keyword} needs {f.name}=; form: {rule.form}", loc)


def _describe(f: Field) -> str:
    return {"expr": "an expression", "unit": "a unit", "file": "a file name", "column": "a column"}.get(f.type, f.type)


def _convert(f: Field, key: str, text: str, where: Location):
    if f.type == "expr":
        return parse_formula(text, where)
    if f.type in ("unit", "column") and any(c.isspace() for c in text):
        raise ParseError(f"{key}={text!r} contains spaces; write units like N*s/m, columns without spaces", where)
    if f.type == "unit" and len(text) > 40:
        raise ParseError(f"{key}= is longer than 40 characters", where)
    return text


def _read_block(name: str, lines: list[str], i: int, path: str, opened: Location):
    """Lines of an inline table up to its ``end``; returns them and the index after ``end``."""
    block: list[tuple[int, str]] = []
    while i < len(lines):
        number = i + 1
        line = _strip_comment(lines[i], path, number)
        i += 1
        m = _WORD.search(line)
        if m is None:
            continue
        if m.group() == "end":
            if line[m.end():].strip():
                raise ParseError("unexpected text after 'end'", Location(path, number, m.end() + 1))
            return block, i
        if m.group() in STATEMENTS:
            raise ParseError(
                f"inline table {name!r} (line {opened.line}) is not closed: expected 'end' before this statement",
                Location(path, number, m.start() + 1),
            )
        block.append((number, line))
    raise ParseError(f"inline table {name!r} has no 'end': expected lines 'x y' and then 'end'", opened)

