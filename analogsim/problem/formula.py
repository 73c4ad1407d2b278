"""Expressions as written in problem files: primes and coefficient calls.

:func:`parse_formula` rewrites ``x'`` into ``x__d1`` and ``a0(h)`` into
``a0__call`` (see :mod:`.names`), hands the result to the safe parser
:func:`analogsim.expr.parse_expr`, and maps every column and every name in an
error message back to the text the user wrote.  Nothing is evaluated here.
"""

from __future__ import annotations

import ast
import bisect
import re
from dataclasses import dataclass, field
from typing import Callable, Mapping

from ..errors import ExpressionError, Location
from ..expr import FUNCTIONS, MAX_LENGTH, Expr, parse_expr, parse_source
from .names import MAX_ORDER, call_name, demangle_text, derivative_name, prime_name, split_name

__all__ = ["Formula", "Call", "parse_formula"]

# a name followed by primes; not part of a number (1e5') or an attribute (a.b'),
# and not followed by more name characters (x'y is refused by the parser)
_PRIMED = re.compile(r"(?<![\w.])([A-Za-z_]\w*)('+)(?![\w'])")
# identifiers as the user typed them (exponents of numbers excluded by the look-behind)
_IDENT = re.compile(r"(?<![\w.])[A-Za-z_]\w*")


@dataclass(frozen=True)
class Call:
    """One table or function call in a formula: ``a0(h)``."""

    function: str
    argument: str
    col: int  # column of the call in the file


@dataclass(frozen=True)
class Formula:
    """A checked expression of a problem file.

    ``text`` is what the user wrote (primes, calls); ``expr`` is the parsed
    expression with rewritten names, ready for ``evaluate``.  Compared by text.
    """

    text: str
    expr: Expr = field(compare=False, repr=False)
    location: Location = field(default=Location(), compare=False, repr=False)
    columns: Mapping[str, int] = field(default_factory=dict, compare=False, repr=False)
    calls: tuple[Call, ...] = field(default=(), compare=False, repr=False)

    @property
    def names(self) -> frozenset[str]:
        """Rewritten names the expression uses (``x``, ``x__d1``, ``a0__call``, ``k`` ...)."""
        return self.expr.names

    def location_of(self, name: str) -> Location:
        """Where (the first occurrence of) rewritten ``name`` stands in the file."""
        col = self.columns.get(name)
        if col is None:
            return self.location
        return Location(self.location.path, self.location.line, col)

    def __str__(self) -> str:
        return self.text


class _Rewrite:
    """Text edits plus the map from columns of the new text to columns of the old."""

    def __init__(self, text: str, edits: list[tuple[int, int, str]]):
        pieces, self._new_starts, self._old_starts, self._new_ends, self._old_ends = [], [], [], [], []
        last, shift = 0, 0
        for start, end, new in sorted(edits):
            pieces.append(text[last:start])
            self._new_starts.append(start + shift)
            self._new_ends.append(start + shift + len(new))
            self._old_starts.append(start)
            self._old_ends.append(end)
            pieces.append(new)
            shift += len(new) - (end - start)
            last = end
        pieces.append(text[last:])
        self.text = "".join(pieces)

    def old_offset(self, offset: int) -> int:
        i = bisect.bisect_right(self._new_starts, offset) - 1
        if i < 0:
            return offset
        if offset < self._new_ends[i]:
            return self._old_starts[i]  # inside an edited stretch: point at its start
        return self._old_ends[i] + (offset - self._new_ends[i])


def parse_formula(text: str, location: Location | None = None, independent: str | None = None) -> Formula:
    """Parse expression ``text`` of a problem file.

    ``location`` is where the (stripped) text starts; errors carry the column
    of the offending character in the original text.

    Raises
    ------
    ExpressionError
        for anything the safe parser refuses, a non-ASCII character, a name
        containing ``__``, a derivative of order above :data:`MAX_ORDER`, or a
        call of a table or function with anything but one bare name.
    """
    loc = location or Location()
    text = text.strip()
    base = loc.col or 1

    def at(offset: int) -> Location:
        return Location(loc.path, loc.line, base + offset if loc.col is not None else None)

    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression of {len(text)} characters, longer than the {MAX_LENGTH} allowed", loc)
    for i, ch in enumerate(text):
        if not ch.isascii() or (not ch.isprintable() and ch != "\t"):
            raise ExpressionError(
                f"character {ch!r} in expression: expected ASCII names, numbers and + - * / ** ( )", at(i)
            )
    for m in _IDENT.finditer(text):
        if "__" in m.group():
            raise ExpressionError(
                f"name {m.group()!r} contains '__', which is reserved; write x' for a derivative", at(m.start())
            )

    primes = _rewrite_primes(text, at)
    calls_found: list[Call] = []
    calls = _rewrite_calls(primes.text, at, primes.old_offset, calls_found)

    def old(offset: int) -> int:
        return primes.old_offset(calls.old_offset(offset))

    try:
        expr = parse_expr(calls.text, Location(loc.path, loc.line, base))
    except ExpressionError as err:
        where = err.location
        if where.col is not None and loc.col is not None:
            where = at(old(where.col - base))
        message = err.message.replace(repr(calls.text), repr(text))
        raise ExpressionError(demangle_text(message, independent), where) from None

    columns: dict[str, int] = {}
    for node in ast.walk(expr.tree):
        if isinstance(node, ast.Name):
            col = base + old(node.col_offset)
            # ast.walk is breadth-first: keep the leftmost occurrence
            columns[node.id] = min(columns.get(node.id, col), col)
    return Formula(text, expr, loc, columns, tuple(calls_found))


def _rewrite_primes(text: str, at: Callable[[int], Location]) -> _Rewrite:
    edits = []
    for m in _PRIMED.finditer(text):
        order = len(m.group(2))
        if order > MAX_ORDER:
            raise ExpressionError(
                f"derivative of order {order} of {m.group(1)!r}: at most {MAX_ORDER} primes", at(m.start())
            )
        edits.append((m.start(), m.end(), derivative_name(m.group(1), order)))
    return _Rewrite(text, edits)


def _rewrite_calls(
    text: str,
    at: Callable[[int], Location],
    to_original: Callable[[int], int],
    found: list[Call],
) -> _Rewrite:
    """Replace every call of a name that is not a built-in function by its call name."""
    try:
        tree = parse_source(text, mode="eval").body
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return _Rewrite(text, [])  # parse_expr reports it, with its column
    edits: list[tuple[int, int, str]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id not in FUNCTIONS:
            name = node.func.id
            where = at(to_original(node.col_offset))
            kind, base, order = split_name(name)
            if kind == "derivative":
                raise ExpressionError(
                    f"{prime_name(base, order)}(...): derivatives of tables and functions are not available; "
                    "declare a table or function of the derivative's values instead",
                    where,
                )
            if len(node.args) != 1 or node.keywords or not isinstance(node.args[0], ast.Name):
                raise ExpressionError(
                    f"{name}(...) must be called with the independent variable alone, e.g. {name}(t)", where
                )
            if name.startswith("_"):
                return  # parse_expr refuses the leading underscore with its own message
            found.append(Call(name, node.args[0].id, where.col or 0))
            edits.append((node.col_offset, node.end_col_offset, call_name(name)))
            return
        for child in ast.iter_child_nodes(node):
            visit(child)

    try:
        visit(tree)
    except RecursionError:
        return _Rewrite(text, [])  # too deep: parse_expr refuses it
    return _Rewrite(text, edits)
