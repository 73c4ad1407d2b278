"""Safe arithmetic expressions: a whitelisted subset of Python's grammar.

Files never reach :func:`eval`.  Text is parsed with :func:`ast.parse` in
``eval`` mode and every node is checked against a short whitelist: numbers,
names, ``+ - * / **``, unary signs, parentheses and calls of the functions in
:data:`FUNCTIONS`.  Attribute access, subscripts, lambdas, comprehensions,
comparisons, strings and dunder names are refused with the column of the
offending node.  Numbers are evaluated as floats, so ``9**9**9`` overflows to
``inf`` (and is then refused as non-finite) instead of building a huge integer.

Evaluation works element-wise on numpy arrays as well as on floats, which lets
the same expression drive a scalar right-hand side or a batched one.
"""

from __future__ import annotations

import ast
import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from .errors import ExpressionError, Location, did_you_mean

__all__ = ["Expr", "parse_expr", "parse_source", "FUNCTIONS", "CONSTANTS", "MAX_LENGTH", "MAX_DEPTH"]

#: Functions an expression may call, with their arity.
FUNCTIONS: dict[str, tuple[Callable, int]] = {
    "sin": (np.sin, 1),
    "cos": (np.cos, 1),
    "tan": (np.tan, 1),
    "asin": (np.arcsin, 1),
    "acos": (np.arccos, 1),
    "atan": (np.arctan, 1),
    "atan2": (np.arctan2, 2),
    "sinh": (np.sinh, 1),
    "cosh": (np.cosh, 1),
    "tanh": (np.tanh, 1),
    "exp": (np.exp, 1),
    "log": (np.log, 1),
    "log10": (np.log10, 1),
    "sqrt": (np.sqrt, 1),
    "abs": (np.abs, 1),
    "sign": (np.sign, 1),
    "min": (np.minimum, 2),
    "max": (np.maximum, 2),
}

#: Names every expression knows.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}

#: Longest expression text accepted (characters).
MAX_LENGTH = 2000
#: Deepest nesting of operations accepted.
MAX_DEPTH = 60
#: Longest numeric literal accepted (characters).
MAX_LITERAL = 40

_BINOPS = {
    ast.Add: ("+", lambda a, b: a + b),
    ast.Sub: ("-", lambda a, b: a - b),
    ast.Mult: ("*", lambda a, b: a * b),
    ast.Div: ("/", lambda a, b: a / b),
    ast.Pow: ("**", lambda a, b: a**b),
}
_UNARY = {ast.USub: ("-", lambda a: -a), ast.UAdd: ("+", lambda a: +a)}

_REFUSED = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscripts",
    ast.Lambda: "lambdas",
    ast.ListComp: "comprehensions",
    ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions",
    ast.GeneratorExp: "comprehensions",
    ast.Compare: "comparisons",
    ast.BoolOp: "boolean operators",
    ast.IfExp: "conditional expressions",
    ast.Starred: "starred arguments",
    ast.NamedExpr: "assignment expressions",
    ast.JoinedStr: "strings",
    ast.List: "lists",
    ast.Tuple: "tuples",
    ast.Dict: "dicts",
    ast.Set: "sets",
}


@dataclass(frozen=True)
class Expr:
    """A checked expression.  Compare by ``text``; evaluate with :meth:`evaluate`."""

    text: str
    tree: ast.expr = field(compare=False, repr=False)
    names: frozenset[str] = field(compare=False)
    location: Location = field(default=Location(), compare=False, repr=False)

    def evaluate(self, env: Mapping[str, object] | None = None):
        """Value of the expression; ``env`` maps names to floats or arrays."""
        env = env or {}
        missing = sorted(n for n in self.names if n not in env and n not in CONSTANTS)
        if missing:
            raise ExpressionError(
                f"unknown name {missing[0]!r} in expression {self.text!r}{did_you_mean(missing[0], [*env, *CONSTANTS])}",
                self.location
            )
        with np.errstate(all="ignore"):
            return _evaluate(self.tree, env)

    def value(self, env: Mapping[str, object] | None = None) -> float:
        """Scalar value, refused unless finite."""
        v = self.evaluate(env)
        try:
            f = float(v)
        except (TypeError, ValueError, OverflowError):
            raise ExpressionError(f"{self.text!r} is not a number", self.location) from None
        if not math.isfinite(f):
            raise ExpressionError(f"{self.text!r} evaluates to {f}, expected a finite number", self.location)
        return f

    @property
    def is_constant(self) -> bool:
        return not (self.names - CONSTANTS.keys())

    def __str__(self) -> str:
        return self.text


def parse_source(text: str, mode: str = "exec", filename: str = "<unknown>") -> ast.AST:
    """:func:`ast.parse`, without Python's own warnings about the text.

    Python warns on some text it then refuses or that the whitelist refuses
    (``2else``: "invalid decimal literal"); the warning would be a second line
    beside analogsim's one message, and name Python rather than the file."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)
        return ast.parse(text, filename=filename, mode=mode)


def parse_expr(text: str, location: Location | None = None) -> Expr:
    """Parse ``text`` into an :class:`Expr`, refusing anything off the whitelist.

    A board's settings are read again by every pass (check, compile, run);
    the checked expressions are kept (an :class:`Expr` is immutable), the
    refusals are not."""
    loc = location or Location()
    if isinstance(text, str) and len(text) <= MAX_LENGTH:
        return _parse_kept(text, loc)
    return _parse(text, loc)


@functools.lru_cache(maxsize=8192)
def _parse_kept(text: str, loc: Location) -> Expr:
    return _parse(text, loc)


def _parse(text: str, loc: Location) -> Expr:
    if not isinstance(text, str) or not text.strip():
        raise ExpressionError("empty expression, expected a number or formula", loc)
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters", loc)
    if "\x00" in text:
        raise ExpressionError("expression contains a NUL byte", loc)
    if not text.isascii():  # Python would fold look-alike letters (NFKC) into other names
        at = next(i for i, c in enumerate(text) if ord(c) > 127)
        where = Location(loc.path, loc.line, (loc.col or 1) + at - (len(text) - len(text.lstrip())) if loc.col else None)
        raise ExpressionError(f"character {text[at]!r} in an expression: expressions are ASCII", where)
    try:
        tree = parse_source(text.strip(), mode="eval").body
    except (SyntaxError, ValueError, RecursionError, MemoryError) as err:
        col = getattr(err, "offset", None)
        where = Location(loc.path, loc.line, (loc.col or 1) + (col - 1) if col else loc.col)
        raise ExpressionError(f"cannot read expression {text.strip()!r}: expected a formula of numbers, names, + - * / ** and functions", where) from None
    names: set[str] = set()
    _check(tree, text.strip(), loc, names, 0)
    return Expr(text.strip(), tree, frozenset(names), loc)


def _refuse(node: ast.AST, what: str, loc: Location) -> ExpressionError:
    col = getattr(node, "col_offset", None)
    where = Location(loc.path, loc.line, (loc.col or 1) + col if col is not None else loc.col)
    return ExpressionError(f"{what} not allowed in expressions", where)


def _check(node: ast.AST, text: str, loc: Location, names: set[str], depth: int) -> None:
    if depth > MAX_DEPTH:
        raise _refuse(node, f"nesting deeper than {MAX_DEPTH}", loc)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise _refuse(node, f"literal {node.value!r} (only numbers)", loc)
        if node.lineno == node.end_lineno == 1:  # ASCII on one line: offsets are columns (no re-splitting per literal)
            segment = text[node.col_offset : node.end_col_offset]
        else:
            segment = ast.get_source_segment(text, node) or ""
        if len(segment) > MAX_LITERAL:
            raise _refuse(node, f"a numeric literal longer than {MAX_LITERAL} characters", loc)
        if not math.isfinite(node.value):
            where = _refuse(node, "", loc).location
            raise ExpressionError(f"the literal {segment or node.value!r} overflows to infinity; expected a finite number", where)
        return
    if isinstance(node, ast.Name):
        if node.id.startswith("__") or node.id.startswith("_"):
            raise _refuse(node, f"name {node.id!r} (leading underscore)", loc)
        names.add(node.id)
        return
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            raise _refuse(node, f"operator {type(node.op).__name__}", loc)
        _check(node.left, text, loc, names, depth + 1)
        _check(node.right, text, loc, names, depth + 1)
        return
    if isinstance(node, ast.UnaryOp):
        if type(node.op) not in _UNARY:
            raise _refuse(node, f"operator {type(node.op).__name__}", loc)
        _check(node.operand, text, loc, names, depth + 1)
        return
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            called = node.func.id if isinstance(node.func, ast.Name) else "a computed function"
            raise _refuse(node, f"call of {called!r} (allowed: {', '.join(sorted(FUNCTIONS))})", loc)
        if node.keywords:
            raise _refuse(node, "keyword arguments", loc)
        arity = FUNCTIONS[node.func.id][1]
        if len(node.args) != arity:
            raise _refuse(node, f"{node.func.id}() with {len(node.args)} arguments (expected {arity})", loc)
        for arg in node.args:
            _check(arg, text, loc, names, depth + 1)
        return
    what = _REFUSED.get(type(node), f"{type(node).__name__} syntax")
    raise _refuse(node, what, loc)


def _evaluate(node: ast.AST, env: Mapping[str, object]):
    if isinstance(node, ast.Constant):
        # numpy floats: overflow and division by zero give inf/nan, never an exception
        return np.float64(node.value)
    if isinstance(node, ast.Name):
        value = env[node.id] if node.id in env else CONSTANTS[node.id]
        # numpy floats, as the literals: 1/0 is inf and (-8)**(1/3) NaN, never an exception or a complex
        return np.float64(value) if isinstance(value, (int, float)) else value
    if isinstance(node, ast.BinOp):
        return _BINOPS[type(node.op)][1](_evaluate(node.left, env), _evaluate(node.right, env))
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)][1](_evaluate(node.operand, env))
    if isinstance(node, ast.Call):
        fn = FUNCTIONS[node.func.id][0]
        return fn(*(_evaluate(a, env) for a in node.args))
    raise AssertionError("unchecked node")  # unreachable: _check refused it
