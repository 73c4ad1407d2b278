"""Coefficient potentiometers: they only attenuate."""

from __future__ import annotations

from .base import ElementRule, EmitContext, ParamSpec, one_op, same_as_inputs

__all__ = ["POT"]


def _setting(el, ctx: EmitContext):
    """The dial as the machine sets it: a number, or (in a sweep of a param it depends on)
    one per member."""
    values = ctx.member_values(el, "k")
    return ctx.dial(ctx.number(el, "k")) if values is None else ctx.dial(values)


def _emit_pot(el, ctx: EmitContext) -> str:
    k = _setting(el, ctx)
    code = repr(k) if isinstance(k, float) else ctx.member_constant("_k", k)
    return f"{code}*{ctx.net(el.inputs[0].net)}"


def _linear_pot(el, ctx: EmitContext):
    return [(el.inputs[0].net, _setting(el, ctx))], 0.0


POT = ElementRule(
    kind="pot",
    aliases=("potentiometer",),
    prefix="P",
    family="pot",
    min_inputs=1,
    max_inputs=1,
    gains=False,
    params=(
        ParamSpec(
            "k",
            "expr",
            required=True,
            doc="setting, 0 ≤ k ≤ 1 (a number or a formula of board params); "
            "a coefficient above 1 needs a gain-10 input after the pot",
            per_member=True,
        ),
    ),
    equation="out = k·in",
    doc="coefficient potentiometer (grounded, unloaded in the ideal profile)",
    watched=False,
    emit=_emit_pot,
    linear=_linear_pot,
    timing=same_as_inputs,
    ops=one_op,
)
