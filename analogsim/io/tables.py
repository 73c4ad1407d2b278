"""CSV tables: the one reader of the data files boards and problem files name.

A table file is UTF-8 CSV text, one row a line; blank lines and lines
starting with ``#`` are skipped; its first row is a header unless every cell
of it is a number.  :func:`csv_rows` splits a text so; :func:`read_csv_table`
reads the two columns of a table from a file, every value checked (finite, at
least two points, strictly increasing ``x``), errors naming the file, line
and column of the bad value; :func:`check_csv_file` checks a whole file the
same way (``analogsim lint`` of a ``.csv``).

The messages here are a table's own (``table 'a0': ...``); a board reads its
tables with this splitter but keeps its own messages (:class:`CsvRules`).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import Location, ParseError, did_you_mean
from .files import ABSENT, FolderRules, TextRules, read_text, resolve_inside
from .formats import TABLE, Format, register

__all__ = [
    "CsvRules",
    "CsvRows",
    "TABLE_ROWS",
    "TABLE_TEXT",
    "TABLE_FOLDER",
    "csv_rows",
    "is_number",
    "table_number",
    "check_points",
    "read_csv_table",
    "check_csv_file",
    "MAX_TABLE_BYTES",
    "MAX_TABLE_POINTS",
]

MAX_TABLE_BYTES = 1_000_000
MAX_TABLE_POINTS = 10_000

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)\Z", re.IGNORECASE)


def is_number(text: str) -> bool:
    """Whether a cell is a number as tables write them (NaN and infinities included)."""
    text = text.strip()
    return bool(_NUMBER.match(text) or _NONFINITE.match(text))


@dataclass(frozen=True)
class CsvRules:
    """What :func:`csv_rows` says of a text it cannot split, and which cells
    count as numbers (a first row of numbers is no header).  Templates of
    ``{err}`` and the words the caller passes."""

    bad_line: str
    empty: str
    is_number: Callable[[str], bool] = is_number


@dataclass(frozen=True)
class CsvRows:
    """A CSV text split: its header (None when the first row is numbers) and
    the other rows, each with its line number."""

    header: tuple[str, ...] | None
    rows: tuple[tuple[int, tuple[str, ...]], ...]

    def first(self) -> tuple[str, ...]:
        """The header, or else the first row, stripped."""
        if self.header is not None:
            return self.header
        return tuple(c.strip() for c in self.rows[0][1]) if self.rows else ()


#: A table's own messages (tables of problem files, `analogsim lint` of a .csv).
TABLE_TEXT = TextRules(
    missing="table {name!r}: file {file!r} not found (looked for {path!r})",
    unreadable="table {name!r}: cannot read {file!r}: {reason}",
    too_big="table {name!r}: file {file!r} is {size} bytes, more than the {limit} allowed",
    not_utf8="table {name!r}: {file!r} is not UTF-8 text (byte {byte:#04x})",
    nul="table {name!r}: {file!r} contains NUL bytes; expected CSV text",
    nul_line=False,
    absent_errnos=ABSENT,
    limit=MAX_TABLE_BYTES,
)
TABLE_ROWS = CsvRules(bad_line="table {name!r}: cannot read CSV line: {err}", empty="table {name!r}: {file!r} has no rows")
TABLE_FOLDER = FolderRules(
    outside="file={name} lies outside the problem file's folder {root!r}; tables must sit beside it",
    unresolvable="file={name}: cannot resolve the path ({err})",
    absolute="file={name}: absolute paths are not allowed; give a path relative to the problem file",
    empty="empty or invalid file name in file=",
)


def csv_rows(text: str, path: str, rules: CsvRules = TABLE_ROWS, *, where: Location | None = None, **words) -> CsvRows:
    """``text`` (of CSV file ``path``) split into rows, blank and ``#`` lines skipped.

    Errors name the line of ``path`` they are about, or all lie at ``where``
    when given (the statement that names the file).
    """
    rows: list[tuple[int, tuple[str, ...]]] = []
    for number, line in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            cells = next(csv.reader(io.StringIO(line)))
        except (csv.Error, StopIteration) as err:
            raise ParseError(rules.bad_line.format(err=err, **words), where or Location(path, number)) from None
        rows.append((number, tuple(cells)))
    if not rows:
        raise ParseError(rules.empty.format(**words), where or Location(path))
    if all(rules.is_number(c) for c in rows[0][1]):
        return CsvRows(None, tuple(rows))
    return CsvRows(tuple(c.strip() for c in rows[0][1]), tuple(rows[1:]))


def table_number(text: str, what: str, where: Location) -> float:
    """A table value: a finite number, or one error naming ``what`` it is."""
    text = text.strip()
    if _NONFINITE.match(text):
        raise ParseError(f"{what} is {text!r}: NaN and infinite values are not allowed in tables", where)
    if not _NUMBER.match(text):
        raise ParseError(f"{what} is {text!r}, expected a number", where)
    value = float(text)
    if not math.isfinite(value):
        raise ParseError(f"{what} is {text!r}, which overflows; NaN and infinite values are not allowed", where)
    return value


def check_points(name: str, xs: list[float], ys: list[float], rows: list[Location], where: Location) -> None:
    """Refuse fewer than two points, too many, or ``x`` that does not strictly increase."""
    if len(xs) < 2:
        raise ParseError(f"table {name!r} has {len(xs)} point(s), expected at least 2 (x y) points", where)
    if len(xs) > MAX_TABLE_POINTS:
        raise ParseError(f"table {name!r} has {len(xs)} points, more than the {MAX_TABLE_POINTS} allowed", where)
    for i in range(1, len(xs)):
        if not xs[i] > xs[i - 1]:
            raise ParseError(
                f"table {name!r}: x = {xs[i]!r} after x = {xs[i - 1]!r}; expected strictly increasing x", rows[i]
            )


def read_csv_table(name: str, file: str, x_col: str | None, y_col: str | None, base_dir: Path, where: Location):
    """Points of table ``name`` read from CSV ``file`` beside the file that names
    it (in ``base_dir``), columns by header name or 1-based number; returns
    ``(x, y, path)``.  A header is needed for columns named, not numbered."""
    path = resolve_inside(file, where, TABLE_FOLDER, folder=base_dir)
    shown = str(Path(where.path).parent / file) if where.path and not where.path.startswith("<") else file
    table = _read(path, name, file, shown, where)
    xi = _column(x_col, 0, table.header, name, file, where, "x")
    yi = _column(y_col, 1, table.header, name, file, where, "y")

    xs, ys, locs = [], [], []
    for number, cells in table.rows:
        if max(xi, yi) >= len(cells):
            raise ParseError(
                f"table {name!r}: {len(cells)} column(s) on this line, expected at least {max(xi, yi) + 1}",
                Location(shown, number),
            )
        xs.append(table_number(cells[xi], f"table {name!r}: x", _cell(shown, number, cells, xi)))
        ys.append(table_number(cells[yi], f"table {name!r}: y", _cell(shown, number, cells, yi)))
        locs.append(Location(shown, number))
    # too few or too many points: the CSV's last line read
    check_points(name, xs, ys, locs, Location(shown, locs[-1].line if locs else 1))
    return tuple(xs), tuple(ys), str(path)


def check_csv_file(path: str | Path) -> CsvRows:
    """A CSV data file as a table reads it, every column a candidate: the same
    number of cells on every row as in the header (or the first row), and
    every cell a finite number.  Returns its rows; raises :class:`ParseError`
    at the first fault."""
    path = Path(path)
    shown, name = str(path), path.stem
    table = _read(path, name, path.name, shown, Location(shown))
    if not table.rows:
        raise ParseError(f"table {name!r}: {path.name!r} has a header but no rows of numbers", Location(shown))
    header = table.header
    width = len(header) if header is not None else len(table.rows[0][1])
    for number, cells in table.rows:
        if len(cells) != width:
            raise ParseError(
                f"table {name!r}: {len(cells)} column(s) on this line, expected {width} "
                f"(as {'the header' if header is not None else 'the first row'} has)",
                Location(shown, number),
            )
        for i, cell in enumerate(cells):
            column = repr(header[i]) if header is not None else str(i + 1)
            table_number(cell, f"table {name!r}: column {column}", _cell(shown, number, cells, i))
    return table


def _read(path: Path, name: str, file: str, shown: str, where: Location) -> CsvRows:
    text = read_text(path, "table", TABLE_TEXT, where=where, shown=shown, name=name, file=file)
    return csv_rows(text, shown, TABLE_ROWS, name=name, file=file)


def _cell(path: str, line: int, cells: tuple[str, ...], index: int) -> Location:
    # columns of unquoted CSV: the cells before it plus their commas
    return Location(path, line, sum(len(c) + 1 for c in cells[:index]) + 1)


def _column(spec: str | None, default: int, header, name, file, where, axis) -> int:
    if spec is None:
        return default
    if re.fullmatch(r"[0-9]{1,9}", spec):
        index = int(spec) - 1
        if index < 0:
            raise ParseError(f"{axis}={spec}: columns are numbered from 1", where)
        return index
    if header is None:
        raise ParseError(
            f"table {name!r}: {axis}={spec} names a column, but {file!r} has no header row; give a column number", where
        )
    if spec not in header:
        raise ParseError(f"table {name!r}: no column {spec!r} in {file!r}{did_you_mean(spec, header)}; expected one of "
                         f"{', '.join(header)}", where)
    return header.index(spec)


register(Format("csv", (".csv",), TABLE, "CSV table", read=check_csv_file))
