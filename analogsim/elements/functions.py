"""Function generators: straight-line segments through breakpoints, as a diode
function generator makes them; the value is held constant beyond the end
breakpoints."""

from __future__ import annotations

from .base import ElementRule, ParamSpec, Symbol

__all__ = ["FUNCTION_GENERATOR"]


def _emit_fgen(el, ctx) -> str:
    return f"{ctx.table_function(el)}({ctx.net(el.inputs[0].net)})"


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
    symbol=Symbol(shape="function", settings="{table}"),
)
