"""Coefficient tables: piecewise-linear, constant beyond the ends.

A REAC diode function generator joined straight segments between set points;
:class:`Table` does the same with :func:`numpy.interp`.  Its ``x`` values are
the *corners* where the slope may change; the exact solver restarts there so
that no step straddles a kink.

Tables are read either from a CSV file beside the problem file or from an
inline block.  Every value is checked: finite, at least two points, strictly
increasing ``x``; errors name the file, line and column of the bad value.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import Location, ParseError
from ..io.files import outside_allowed

__all__ = ["Table", "read_csv_table", "check_csv_file", "read_inline_table", "check_points", "MAX_TABLE_BYTES", "MAX_TABLE_POINTS"]

MAX_TABLE_BYTES = 1_000_000
MAX_TABLE_POINTS = 10_000

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)\Z", re.IGNORECASE)


@dataclass(frozen=True, eq=False)
class Table:
    """A piecewise-linear coefficient of the independent variable.

    Unpacks as ``x, y = table``; call it with the independent variable
    (a float or an array) to interpolate.  Arrays are read-only.
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    unit: str = ""
    location: Location = field(default=Location(), repr=False)
    source: str | None = None  # the CSV file it came from, None when inline

    def __post_init__(self):
        for attr in ("x", "y"):
            arr = np.array(getattr(self, attr), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, attr, arr)

    @property
    def corners(self) -> np.ndarray:
        """The ``x`` values where the slope may change (all set points)."""
        return self.x

    def __call__(self, t):
        """Value at ``t``: linear between points, the end value beyond them."""
        return np.interp(t, self.x, self.y)

    def __iter__(self):
        return iter((self.x, self.y))

    def __len__(self) -> int:
        return 2


def _number(text: str, what: str, where: Location) -> float:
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


def read_inline_table(name: str, lines: list[tuple[int, str]], path: str | None, where: Location):
    """Points of an inline table: ``lines`` are (line number, text without comment)."""
    xs, ys, rows = [], [], []
    for number, text in lines:
        cells = [(m.group(), m.start()) for m in re.finditer(r"[^\s,]+", text)]
        if not cells:
            continue
        row = Location(path, number, cells[0][1] + 1)
        if len(cells) != 2:
            raise ParseError(
                f"table {name!r}: {len(cells)} values on a line, expected two (x y), or 'end'", row
            )
        (xt, xc), (yt, yc) = cells
        xs.append(_number(xt, f"table {name!r}: x", Location(path, number, xc + 1)))
        ys.append(_number(yt, f"table {name!r}: y", Location(path, number, yc + 1)))
        rows.append(row)
    check_points(name, xs, ys, rows, where)
    return tuple(xs), tuple(ys)


def resolve_table_path(file: str, base_dir: Path, where: Location) -> Path:
    """The CSV path, relative to the problem file's folder and inside it."""
    if not file or "\x00" in file:
        raise ParseError("empty or invalid file name in file=", where)
    candidate = Path(file)
    allowed = outside_allowed()  # the user's --allow-outside (analogsim.io.files)
    if candidate.is_absolute() and not allowed:
        raise ParseError(f"file={file}: absolute paths are not allowed; give a path relative to the problem file", where)
    try:
        root = base_dir.resolve()
        resolved = (root / candidate).resolve()
    except (OSError, RuntimeError, ValueError) as err:
        raise ParseError(f"file={file}: cannot resolve the path ({err})", where) from None
    if not allowed and not resolved.is_relative_to(root):
        raise ParseError(f"file={file} lies outside the problem file's folder {str(root)!r}; tables must sit beside it", where)
    return resolved


def read_csv_table(name: str, file: str, x_col: str | None, y_col: str | None, base_dir: Path, where: Location):
    """Points of a table read from CSV ``file`` (columns by header name or 1-based number).

    Lines starting with ``#`` and blank lines are skipped.  A first row that is
    not numeric is the header; columns named (not numbered) need one.
    """
    path = resolve_table_path(file, base_dir, where)
    shown = str(Path(where.path).parent / file) if where.path and not where.path.startswith("<") else file
    header, rows = _csv_rows(_csv_text(path, name, file, shown, where), name, file, shown)
    xi = _column(x_col, 0, header, name, file, where, "x")
    yi = _column(y_col, 1, header, name, file, where, "y")

    xs, ys, locs = [], [], []
    for number, cells in rows:
        if max(xi, yi) >= len(cells):
            raise ParseError(
                f"table {name!r}: {len(cells)} column(s) on this line, expected at least {max(xi, yi) + 1}",
                Location(shown, number),
            )
        xs.append(_number(cells[xi], f"table {name!r}: x", _cell(shown, number, cells, xi)))
        ys.append(_number(cells[yi], f"table {name!r}: y", _cell(shown, number, cells, yi)))
        locs.append(Location(shown, number))
    # too few or too many points: the CSV's last line read
    check_points(name, xs, ys, locs, Location(shown, locs[-1].line if locs else 1))
    return tuple(xs), tuple(ys), str(path)


def check_csv_file(path: str | Path) -> None:
    """A CSV data file as a table reads it, every column a candidate: the same
    number of cells on every row as in the header (or the first row), and
    every cell a finite number.  Raises :class:`ParseError` at the first fault."""
    path = Path(path)
    shown, name = str(path), path.stem
    header, rows = _csv_rows(_csv_text(path, name, path.name, shown, Location(shown)), name, path.name, shown)
    if not rows:
        raise ParseError(f"table {name!r}: {path.name!r} has a header but no rows of numbers", Location(shown))
    width = len(header) if header is not None else len(rows[0][1])
    for number, cells in rows:
        if len(cells) != width:
            raise ParseError(
                f"table {name!r}: {len(cells)} column(s) on this line, expected {width} "
                f"(as {'the header' if header is not None else 'the first row'} has)",
                Location(shown, number),
            )
        for i, cell in enumerate(cells):
            column = repr(header[i]) if header is not None else str(i + 1)
            _number(cell, f"table {name!r}: column {column}", _cell(shown, number, cells, i))


def _csv_text(path: Path, name: str, file: str, shown: str, where: Location) -> str:
    """The text of a CSV file: an existing regular file, within the size limit, UTF-8, no NUL."""
    try:
        if not path.is_file():
            raise ParseError(f"table {name!r}: file {file!r} not found (looked for {str(path)!r})", where)
        size = path.stat().st_size
        if size > MAX_TABLE_BYTES:
            raise ParseError(f"table {name!r}: file {file!r} is {size} bytes, more than the {MAX_TABLE_BYTES} allowed", where)
        data = path.read_bytes()
    except OSError as err:
        raise ParseError(f"table {name!r}: cannot read {file!r}: {err.strerror or err}", where) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise ParseError(f"table {name!r}: {file!r} is not UTF-8 text (byte {data[err.start]:#04x})", Location(shown, line)) from None
    if "\x00" in text:
        raise ParseError(f"table {name!r}: {file!r} contains NUL bytes; expected CSV text", Location(shown))
    return text


def _csv_rows(text: str, name: str, file: str, shown: str) -> tuple[list[str] | None, list[tuple[int, list[str]]]]:
    """The header (None if the first row is numeric) and the other rows, each with its line number;
    lines starting with ``#`` and blank lines are skipped."""
    rows: list[tuple[int, list[str]]] = []
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.rstrip("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            cells = next(csv.reader(io.StringIO(line)))
        except (csv.Error, StopIteration) as err:
            raise ParseError(f"table {name!r}: cannot read CSV line: {err}", Location(shown, number)) from None
        rows.append((number, cells))
    if not rows:
        raise ParseError(f"table {name!r}: {file!r} has no rows", Location(shown))
    first_cells = rows[0][1]
    if all(_NUMBER.match(c.strip()) or _NONFINITE.match(c.strip()) for c in first_cells):
        return None, rows
    return [c.strip() for c in first_cells], rows[1:]


def _cell(path: str, line: int, cells: list[str], index: int) -> Location:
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
        raise ParseError(
            f"table {name!r}: no column {spec!r} in {file!r}; expected one of {', '.join(header)}", where
        )
    return header.index(spec)
