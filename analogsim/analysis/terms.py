"""An equation's right side as a sum of terms ``c · f1 · f2 · …``.

Factors are states (a variable or one of its derivatives), coefficient
tables or functions of the independent variable, or the independent
variable itself; params and constants fold into ``c``.  The adjoint reads
its rows ``s' = A(t) s + B(t) x`` in this form, and the scaler patches it:
each term becomes one input of an integrator (through a pot), each product
of two or more factors a chain of multipliers -- hence at most
:data:`MAX_DEGREE` factors, and the refusals name the scaler.
"""

from __future__ import annotations

import ast
from collections import defaultdict

from ..errors import ProblemError
from ..expr import CONSTANTS, FUNCTIONS

__all__ = ["expand_terms", "MAX_DEGREE"]

#: Highest number of factors in one term (multipliers chained per term).
MAX_DEGREE = 3

Poly = dict  # tuple of sorted factor names -> coefficient


def expand_terms(tree: ast.AST, params: dict[str, float], factors: set[str], where: str) -> Poly:
    """Expand ``tree`` into ``{(factor, ...): coefficient}``.

    ``factors`` are the names that stay symbolic; every other name must be a
    param or constant.  Raises :class:`ProblemError` (naming ``where``) for
    anything the machine cannot be patched for by the scaler.
    """
    poly = _expand(tree, params, factors, where)
    out = {k: v for k, v in poly.items() if v != 0.0}
    for key in out:
        if len(key) > MAX_DEGREE:
            raise ProblemError(f"{where}: a term with {len(key)} factors; the scaler chains at most {MAX_DEGREE}")
    return out


def _const(value: float) -> Poly:
    return {(): float(value)}


def _add(a: Poly, b: Poly, sign: float = 1.0) -> Poly:
    out = defaultdict(float, a)
    for k, v in b.items():
        out[k] += sign * v
    return dict(out)


def _mul(a: Poly, b: Poly) -> Poly:
    out: dict = defaultdict(float)
    for ka, va in a.items():
        for kb, vb in b.items():
            out[tuple(sorted(ka + kb))] += va * vb
    return dict(out)


def _constant_of(p: Poly) -> float | None:
    if all(k == () for k in p):
        return p.get((), 0.0)
    return None


def _expand(node: ast.AST, params, factors, where) -> Poly:
    if isinstance(node, ast.Constant):
        return _const(node.value)
    if isinstance(node, ast.Name):
        if node.id in factors:
            return {(node.id,): 1.0}
        if node.id in params:
            return _const(params[node.id])
        if node.id in CONSTANTS:
            return _const(CONSTANTS[node.id])
        raise ProblemError(f"{where}: unknown name {node.id!r}")
    if isinstance(node, ast.UnaryOp):
        inner = _expand(node.operand, params, factors, where)
        return inner if isinstance(node.op, ast.UAdd) else {k: -v for k, v in inner.items()}
    if isinstance(node, ast.BinOp):
        left = _expand(node.left, params, factors, where)
        right = _expand(node.right, params, factors, where)
        if isinstance(node.op, ast.Add):
            return _add(left, right)
        if isinstance(node.op, ast.Sub):
            return _add(left, right, -1.0)
        if isinstance(node.op, ast.Mult):
            return _mul(left, right)
        if isinstance(node.op, ast.Div):
            d = _constant_of(right)
            if d is None:
                raise ProblemError(f"{where}: division by a variable needs a division circuit; the scaler patches only sums of products")
            if d == 0:
                raise ProblemError(f"{where}: division by zero")
            return {k: v / d for k, v in left.items()}
        if isinstance(node.op, ast.Pow):
            e = _constant_of(right)
            c = _constant_of(left)
            if c is not None and e is not None:
                return _const(c**e)
            if e is not None and float(e).is_integer() and 0 <= e <= MAX_DEGREE:
                out = _const(1.0)
                for _ in range(int(e)):
                    out = _mul(out, left)
                return out
            raise ProblemError(f"{where}: a power the scaler cannot patch (only small whole powers of variables)")
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS:
        args = [_constant_of(_expand(a, params, factors, where)) for a in node.args]
        if any(a is None for a in args):
            raise ProblemError(
                f"{where}: {node.func.id}() of a variable needs a function generator of that variable; "
                "the scaler patches functions of the independent variable only (declare a table or function)"
            )
        return _const(float(FUNCTIONS[node.func.id][0](*args)))
    raise ProblemError(f"{where}: cannot patch {ast.dump(node)[:40]}")
