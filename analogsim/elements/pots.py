"""Coefficient potentiometers: they only attenuate."""

from __future__ import annotations

from .base import ElementRule, ParamSpec, Symbol

__all__ = ["POT"]


def _emit_pot(el, ctx) -> str:
    return f"{ctx.pot_code(el)}*{ctx.net(el.inputs[0].net)}"


def _linear_pot(el, ctx):
    return [(el.inputs[0].net, ctx.pot_value(el))], 0.0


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
        ),
    ),
    equation="out = k·in",
    doc="coefficient potentiometer (grounded, unloaded in the ideal profile)",
    watched=False,
    emit=_emit_pot,
    linear=_linear_pot,
    symbol=Symbol(shape="potentiometer", settings="{k}", precedes=True),
)
