"""The summing amplifier: it inverts the weighted sum of its inputs."""

from __future__ import annotations

import math
from dataclasses import replace

from .base import ElementRule, EmitContext, Symbol, linear_sum, same_as_inputs, weighted_ops, weighted_sum

from .integrator import lag

__all__ = ["SUMMER", "realize_summer"]


def _emit_summer(el, ctx: EmitContext) -> str:
    return f"-({weighted_sum(el, ctx)})"


def realize_summer(el, ctx):
    """A summing amplifier (or an inverter, which becomes one) with finite gain, and the
    lag of its bandwidth after it (none where its output is constant: it would be idle)."""
    ni = ctx.nonideal
    sum_g = sum(i.gain for i in el.inputs)
    new = el
    if ni.finite_gain:
        factor = 1.0 / (1.0 + (1.0 + sum_g) / ni.finite_gain)
        new = replace(el, kind=SUMMER.kind, inputs=tuple(replace(i, gain=i.gain * factor) for i in el.inputs))
    if not ni.bandwidth or el.output in ctx.const:
        return [new]
    tau = (1.0 + sum_g) / (2.0 * math.pi * ni.bandwidth)
    raw = ctx.namer.net(el.designator, "raw")
    return [replace(new, output=raw), lag(ctx, el.designator, raw, el.output, 1.0, tau, "L", "bandwidth", el.location)]


SUMMER = ElementRule(
    kind="sum",
    aliases=("summer",),
    prefix="A",
    family="amplifier",
    min_inputs=1,
    max_inputs=None,
    gains=True,
    equation="out = -Σ gᵢ·inᵢ",
    doc="summing amplifier",
    emit=_emit_summer,
    linear=linear_sum,
    realize=realize_summer,
    timing=same_as_inputs,
    ops=weighted_ops,
    symbol=Symbol(shape="amplifier"),
)
