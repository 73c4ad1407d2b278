"""Checked expressions turned into nested Python closures, for the inner loop.

:meth:`analogsim.expr.Expr.evaluate` re-checks names and walks the tree on
every call; a right-hand side evaluated tens of thousands of times per run
pays for that.  :func:`compile_expr` walks the (already whitelisted) tree
once and returns a function of an environment dict.  No code is generated
from text: each closure only calls the same operators and whitelisted numpy
functions the tree names.
"""

from __future__ import annotations

import ast
import operator
from typing import Callable, Mapping

import numpy as np

from ..expr import CONSTANTS, FUNCTIONS, Expr

__all__ = ["compile_expr"]

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}

Env = Mapping[str, object]


def compile_expr(expr: Expr, known: frozenset[str] | set[str] = frozenset()) -> Callable[[Env], object]:
    """A function ``env -> value`` computing ``expr`` element-wise.

    Names in ``known`` are looked up in ``env`` at call time; other names must
    be built-in constants and are folded in.  Call it under
    ``numpy.errstate(all="ignore")``: overflow gives inf and NaN, as in
    :meth:`Expr.evaluate`.
    """
    return _compile(expr.tree, known)


def _compile(node: ast.AST, known) -> Callable[[Env], object]:
    if isinstance(node, ast.Constant):
        value = np.float64(node.value)
        return lambda env: value
    if isinstance(node, ast.Name):
        name = node.id
        if name not in known and name in CONSTANTS:
            value = np.float64(CONSTANTS[name])
            return lambda env: value
        return lambda env: env[name]
    if isinstance(node, ast.BinOp):
        op = _BINARY[type(node.op)]
        left, right = _compile(node.left, known), _compile(node.right, known)
        return lambda env: op(left(env), right(env))
    if isinstance(node, ast.UnaryOp):
        op1 = _UNARY[type(node.op)]
        operand = _compile(node.operand, known)
        return lambda env: op1(operand(env))
    if isinstance(node, ast.Call):
        fn = FUNCTIONS[node.func.id][0]
        args = [_compile(a, known) for a in node.args]
        if len(args) == 1:
            (a,) = args
            return lambda env: fn(a(env))
        return lambda env: fn(*(a(env) for a in args))
    raise TypeError(f"unchecked node {type(node).__name__}")  # parse_expr refused it already
