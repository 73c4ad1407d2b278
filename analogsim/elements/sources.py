"""Reference supplies: the machine's ±100 V, i.e. ±1 machine unit."""

from __future__ import annotations

from .base import ElementRule, EmitContext, ParamSpec, Symbol, TimeClass

__all__ = ["REFERENCE"]


def _value(el, ctx: EmitContext) -> float:
    return float(ctx.number(el, "value"))


def _emit_reference(el, ctx: EmitContext) -> str:
    return ctx.literal(_value(el, ctx), "its value")


def _linear_reference(el, ctx: EmitContext):
    return [], _value(el, ctx)


def _validate_reference(el, resolver, profile):
    """(severity, message) findings on a reference's value."""
    value = resolver.number(el, "value")
    if value not in (1.0, -1.0):
        return [("error", f"reference {el.designator} value={value:g}: expected +1 or -1 (use a pot for other constants)")]
    return []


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
    validate=_validate_reference,
    timing=lambda el, inputs: TimeClass.CONST,
    ops=lambda el: 0,  # a literal
    symbol=Symbol(shape="reference", settings="{value}", signed=True, precedes=True),
)
