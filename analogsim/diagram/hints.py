"""Placement hints: ``# @place col=N row=M`` in an element line's comment.

A hint lives in the comment, so the patchboard grammar (and every tool that
reads boards) is untouched, and a board written back keeps it.  It pins the
element's symbol to column ``col`` and row ``row`` of the diagram's grid
(whole numbers from 0, column 0 at the left, row 0 at the top); either may be
left out, and the layout then chooses it.  Hints count only on the board's own
element lines: the elements of an included block are placed with the block's
neighbours, whatever the block file says.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import BoardError
from ..netlist.ir import Board, Element

__all__ = ["Hint", "placement_hints", "MAX_GRID"]

#: The largest column or row a hint may name (a board of the period had some tens of elements).
MAX_GRID = 200

_HINT = re.compile(r"@place\b(?P<args>[^@#]*)")
_ARG = re.compile(r"(?P<key>[A-Za-z_]+)=(?P<value>\S*)")


@dataclass(frozen=True)
class Hint:
    col: int | None = None
    row: int | None = None


def _own(board: Board, el: Element) -> bool:
    """Whether the element is written on the board itself (not brought in by an include)."""
    where = el.location.path
    if where is None or board.path is None:
        return True
    try:
        return Path(where).resolve() == Path(board.path).resolve()
    except OSError:
        return where == board.path


def placement_hints(board: Board) -> dict[str, Hint]:
    """Designator -> hint, for every element line of ``board`` that carries one.

    Raises :class:`BoardError` (naming the element's line) for a malformed
    hint, and for two elements pinned to the same grid cell."""
    hints: dict[str, Hint] = {}
    cells: dict[tuple[int, int], Element] = {}
    for el in board.elements:
        found = list(_HINT.finditer(el.comment or ""))
        if not found or not _own(board, el):
            continue
        if len(found) > 1:
            raise BoardError(f"{el.designator}: @place given twice in one comment; expected one `@place col=N row=M`", el.location)
        hint = _parse(el, found[0].group("args"))
        hints[el.designator] = hint
        if hint.col is not None and hint.row is not None:
            other = cells.get((hint.col, hint.row))
            if other is not None:
                raise BoardError(
                    f"{el.designator}: @place col={hint.col} row={hint.row} is the cell of {other.designator} "
                    f"(line {other.location.line}); expected one element per cell",
                    el.location,
                )
            cells[(hint.col, hint.row)] = el
    return hints


def _parse(el: Element, text: str) -> Hint:
    values: dict[str, int] = {}
    words = text.split()
    for word in words:
        m = _ARG.fullmatch(word)
        if m is None:
            if values:  # the rest of the comment after the hint is free text
                break
            raise BoardError(f"{el.designator}: @place expects `col=N row=M`, found {word!r}", el.location)
        key, value = m.group("key"), m.group("value")
        if key not in ("col", "row"):
            raise BoardError(f"{el.designator}: @place has no setting {key!r}; expected col= and/or row=", el.location)
        if key in values:
            raise BoardError(f"{el.designator}: @place {key}= given twice", el.location)
        if not value.isdigit() or int(value) > MAX_GRID:
            raise BoardError(
                f"{el.designator}: @place {key}={value!r}: expected a whole number from 0 to {MAX_GRID}", el.location
            )
        values[key] = int(value)
    if not values:
        raise BoardError(f"{el.designator}: @place without col= or row=; expected `@place col=N row=M`", el.location)
    return Hint(values.get("col"), values.get("row"))
