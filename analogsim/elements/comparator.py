"""The relay comparator: a change-over contact driven by the sign of its input."""

from __future__ import annotations

from .base import ElementRule, EmitContext, Symbol, one_op

__all__ = ["COMPARATOR"]


def _emit_comparator(el, ctx: EmitContext) -> str:
    k = ctx.modes().register(el.designator)
    x, a = (ctx.net(i.net) for i in el.inputs[:2])
    b = ctx.net(el.inputs[2].net) if len(el.inputs) > 2 else "0.0"
    return f"_switch({x}, {a}, {b}, {k})"


def _switching_comparator(el, resolver):
    return [(((el.inputs[0].net, 1.0),), 0.0, f"{el.designator} changes over (x = 0)")]


COMPARATOR = ElementRule(
    kind="cmp",
    aliases=("comparator",),
    prefix="C",
    family="comparator",
    min_inputs=2,
    max_inputs=3,
    gains=False,
    ports=("x", "a", "b"),
    equation="out = a while x > 0, else b (b unpatched: 0, the grounded contact)",
    doc="relay comparator: its change-over contact connects the output to a or b as x changes sign "
    "(no hysteresis, no relay delay); non-inverting, no amplifier behind it",
    watched=False,
    emit=_emit_comparator,
    switching=_switching_comparator,
    ops=one_op,
    symbol=Symbol(shape="relay"),
)
