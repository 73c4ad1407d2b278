"""Coefficient tables: piecewise-linear, constant beyond the ends.

A REAC diode function generator joined straight segments between set points;
:class:`Table` does the same with :func:`numpy.interp`.  Its ``x`` values are
the *corners* where the slope may change; the exact solver restarts there so
that no step straddles a kink.

Tables are read either from a CSV file beside the problem file (by the one
CSV table reader, :mod:`analogsim.io.tables`) or from an inline block.  Every
value is checked: finite, at least two points, strictly increasing ``x``;
errors name the file, line and column of the bad value.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..errors import Location, ParseError
from ..io.tables import check_points, table_number

__all__ = ["Table", "read_inline_table"]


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
        xs.append(table_number(xt, f"table {name!r}: x", Location(path, number, xc + 1)))
        ys.append(table_number(yt, f"table {name!r}: y", Location(path, number, yc + 1)))
        rows.append(row)
    check_points(name, xs, ys, rows, where)
    return tuple(xs), tuple(ys)
