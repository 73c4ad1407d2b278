"""The inverter (sign changer): a summer with one gain-1 input."""

from __future__ import annotations

from .base import ElementRule, EmitContext, Symbol, one_op, same_as_inputs
from .summer import realize_summer

__all__ = ["INVERTER"]


def _emit_inverter(el, ctx: EmitContext) -> str:
    return f"-({ctx.net(el.inputs[0].net)})"


def _linear_inverter(el, ctx: EmitContext):
    return [(el.inputs[0].net, -1.0)], 0.0


INVERTER = ElementRule(
    kind="inv",
    aliases=("inverter",),
    prefix="A",
    family="amplifier",
    min_inputs=1,
    max_inputs=1,
    gains=False,
    equation="out = -in",
    doc="sign changer (a summer with one gain-1 input)",
    emit=_emit_inverter,
    linear=_linear_inverter,
    realize=realize_summer,
    timing=same_as_inputs,
    ops=one_op,
    symbol=Symbol(shape="inverter"),
)
