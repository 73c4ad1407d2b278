"""Function generators: straight-line segments through breakpoints, as a diode
function generator makes them; the value is held constant beyond the end
breakpoints."""

from __future__ import annotations

import bisect

from .base import ElementRule, EmitContext, ParamSpec, Symbol, TimeClass, one_op

import numpy as np

__all__ = ["FUNCTION_GENERATOR", "scalar_table"]


def scalar_table(xs: tuple[float, ...], ys: tuple[float, ...]):
    """Piecewise-linear interpolation of one float, held beyond the ends:
    np.interp's result on every input, extremes included (the batch code
    calls np.interp), without its per-call overhead on scalars."""
    slopes = tuple((y1 - y0) / (x1 - x0) for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:]))
    lo, hi = xs[0], xs[-1]

    def f(v):
        if v <= lo:
            return ys[0]
        if v >= hi:
            return ys[-1]
        if v != v:
            return v
        i = bisect.bisect_right(xs, v) - 1
        if v == xs[i]:  # a breakpoint: its value, not y + slope*0 (NaN for an infinite slope)
            return ys[i]
        value = slopes[i] * (v - xs[i]) + ys[i]
        if value != value:  # as np.interp: from the other end of the segment, else a flat segment's value
            value = slopes[i] * (v - xs[i + 1]) + ys[i + 1]
            if value != value and ys[i] == ys[i + 1]:
                value = ys[i]
        return value

    return f


def _emit_fgen(el, ctx: EmitContext) -> str:
    tb = ctx.table(el.param("table"))
    xs, ys = np.array(tb.x, float), np.array(tb.y, float)
    # np.interp holds the end values beyond the table, as a diode function generator does
    name = ctx.constant("_fg", lambda v, xs=xs, ys=ys: np.interp(v, xs, ys), scalar=scalar_table(tuple(tb.x), tuple(tb.y)))
    return f"{name}({ctx.net(el.inputs[0].net)})"


def _timing_fgen(el, inputs) -> TimeClass:
    # a function of time is piecewise linear at best: its corners are segment boundaries instead
    return TimeClass.CONST if inputs[0] == TimeClass.CONST else TimeClass.OTHER


def _corners_fgen(el, board):
    return [(0, board.table(el.param("table")).x)]


def _extremes_fgen(el, board, ranges):
    """The table's least and greatest value over ``[lo, hi]``: at the ends of the range
    or at a breakpoint inside it (the table is a straight line between its breakpoints)."""
    tb = board.table(el.param("table"))
    xs, ys = np.asarray(tb.x, dtype=float), np.asarray(tb.y, dtype=float)
    lo, hi = (np.asarray(r, dtype=float) for r in ranges[0])
    at_lo, at_hi = np.interp(lo, xs, ys), np.interp(hi, xs, ys)
    low, high = np.minimum(at_lo, at_hi), np.maximum(at_lo, at_hi)
    if lo.size:
        swept = (xs > np.min(lo)) & (xs < np.max(hi))
        for x, y in zip(xs[swept], ys[swept]):
            inside = (lo < x) & (x < hi)
            low = np.where(inside & (y < low), y, low)
            high = np.where(inside & (y > high), y, high)
    return low, high


FUNCTION_GENERATOR = ElementRule(
    kind="fgen",
    aliases=("function",),
    prefix="F",
    family="function",
    min_inputs=1,
    max_inputs=1,
    gains=False,
    params=(ParamSpec("table", "table", required=True, doc="name of a `table` of the board"),),
    equation="out = f(in), f piecewise linear through the table, constant beyond its ends",
    doc="diode function generator",
    emit=_emit_fgen,
    timing=_timing_fgen,
    ops=one_op,
    corners=_corners_fgen,
    extremes=_extremes_fgen,
    symbol=Symbol(shape="function", settings="{table}"),
)
