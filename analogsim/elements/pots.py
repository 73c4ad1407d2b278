"""Coefficient potentiometers: they only attenuate."""

from __future__ import annotations

import math
from dataclasses import replace

from .base import ElementRule, EmitContext, ParamSpec, Symbol, one_op, same_as_inputs

__all__ = ["POT", "dial_under_load", "loaded_pot"]


def _setting(el, ctx: EmitContext):
    """The dial as the machine sets it: a number, or (in a sweep of a param it depends on)
    one per member."""
    values = ctx.member_values(el, "k")
    return ctx.dial(ctx.number(el, "k")) if values is None else ctx.dial(values)


def _emit_pot(el, ctx: EmitContext) -> str:
    k = _setting(el, ctx)
    code = ctx.literal(k, "its setting") if isinstance(k, float) else ctx.member_constant("_k", k)
    return f"{code}*{ctx.net(el.inputs[0].net)}"


def _linear_pot(el, ctx: EmitContext):
    return [(el.inputs[0].net, _setting(el, ctx))], 0.0


def loaded_pot(k: float, ratio: float) -> float:
    """What a grounded pot set to ``k`` delivers into a load ``Rl``, per unit
    input, with ``ratio = Rp/Rl``: ``k/(1 + k(1 - k)·ratio)``."""
    return k / (1.0 + k * (1.0 - k) * ratio)


def dial_under_load(k: float, ratio: float) -> float:
    """The dial setting at which the loaded pot delivers ``k`` (set under load):
    the root in [0, 1] of ``k·ratio·d² + (1 - k·ratio)·d - k = 0``."""
    if ratio == 0 or k in (0.0, 1.0):
        return k
    a, b = k * ratio, 1.0 - k * ratio
    return (-b + math.sqrt(b * b + 4.0 * a * k)) / (2.0 * a)


def _realize_pot(el, ctx):
    """The dial (set under load, rounded to its steps) and what the loaded wiper delivers."""
    ni, step = ctx.nonideal, ctx.profile.pot_resolution
    k = float(ctx.resolver.number(el, "k"))
    ratio = ctx.load(el)
    dial = dial_under_load(k, ratio) if ni.set_under_load else k
    if ni.dial and step:
        dial = min(1.0, max(0.0, round(dial / step) * step))
    delivers = float(loaded_pot(dial, ratio) if ratio else dial)
    ctx.dial_setting(el.designator, k, float(dial), ratio, delivers)
    if not ni.pot_loading:
        return [el]  # unloaded: the compiler rounds the dial
    return [replace(el, params=tuple((key, repr(delivers) if key == "k" else v) for key, v in el.params))]


def _validate_pot(el, resolver, profile):
    """(severity, message) findings on a pot's setting."""
    k = resolver.number(el, "k")
    if k > 1:
        return [("error", f"pot {el.designator} setting k={k:g} is above 1: pots only attenuate; "
                 f"set k={k / 10:g} and feed a gain-10 input")]
    if k < 0:
        return [("error", f"pot {el.designator} setting k={k:g} is below 0: expected 0 ≤ k ≤ 1 (use an inverter for a sign)")]
    if profile is not None and profile.pot_resolution and (profile.nonideal is None or profile.nonideal.dial):
        steps = k / profile.pot_resolution
        if abs(steps - round(steps)) > 1e-6:
            return [(
                "warning",
                f"pot {el.designator} setting {k:g} is finer than the {profile.name} dial "
                f"({profile.pot_resolution:g}); it will be set to {round(steps) * profile.pot_resolution:.4f}",
            )]
    return []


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
            dial=True,
            per_member=True,
        ),
    ),
    equation="out = k·in",
    doc="coefficient potentiometer (grounded, unloaded in the ideal profile)",
    watched=False,
    emit=_emit_pot,
    linear=_linear_pot,
    realize=_realize_pot,
    validate=_validate_pot,
    timing=same_as_inputs,
    ops=one_op,
    symbol=Symbol(shape="potentiometer", settings="{k}", precedes=True),
)
