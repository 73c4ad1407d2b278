"""Reference supplies: the machine's ±100 V, i.e. ±1 machine unit."""

from __future__ import annotations

from .base import ElementRule, ParamSpec, Symbol

__all__ = ["REFERENCE"]


def _emit_reference(el, ctx) -> str:
    return repr(ctx.reference_value(el))


def _linear_reference(el, ctx):
    return [], ctx.reference_value(el)


REFERENCE = ElementRule(
    kind="ref",
    aliases=("reference",),
    prefix="R",
    family="source",
    min_inputs=0,
    max_inputs=0,
    gains=False,
    params=(ParamSpec("value", "expr", default="+1", doc="+1 or -1 (the reference buses)"),),
    equation="out = +1 or -1",
    doc="reference voltage, +100 V or -100 V",
    watched=False,
    emit=_emit_reference,
    linear=_linear_reference,
    symbol=Symbol(shape="reference", settings="{value}", signed=True, precedes=True),
)
