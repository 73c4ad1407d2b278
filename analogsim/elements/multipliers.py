"""Multipliers.

Sign convention (a decision, documented in docs/patchboard-format.md): the
product is delivered non-inverted, ``out = x·y`` in machine units, i.e. the
output amplifier of the servo multiplier is counted as part of the element.
"""

from __future__ import annotations

import math
from dataclasses import replace

from .base import ElementRule, EmitContext, Symbol, TimeClass, one_op
from .integrator import lag
from .summer import SUMMER

__all__ = ["MULTIPLIER", "servo_path"]


def _emit_multiplier(el, ctx: EmitContext) -> str:
    x, y = (ctx.net(i.net) for i in el.inputs)
    return f"{x}*{y}"


def servo_path(el, ctx, tag: str):
    """A servo unit on the real machine: the servo's lag and the static gain error on the
    path of its first input (``tag``: the name of the servo's net), the rest as it is."""
    ni = ctx.nonideal
    gain = 1.0 + (ni.multiplier_error or 0.0)
    x, *rest = el.inputs
    lagged = ni.servo_lag and x.net not in ctx.const
    if not lagged and gain == 1.0:
        return [el]
    servo = ctx.namer.net(el.designator, tag)
    if lagged:
        tau = 1.0 / (2.0 * math.pi * ni.servo_lag)
        extra = lag(ctx, el.designator, x.net, servo, gain, tau, "S", "servo_lag", el.location)
    else:
        d = ctx.namer.designator(el.designator, "G", SUMMER.prefix)
        ctx.synthetic(d, el.designator, "multiplier_error")
        extra = ctx.element(d, SUMMER.kind, servo, (ctx.input(x.net, -gain),), location=el.location)
    return [extra, replace(el, inputs=(replace(x, net=servo), *rest))]


def _realize_multiplier(el, ctx):
    """The servo's lag and the static gain error, both on the ``x`` path."""
    return servo_path(el, ctx, "x")


def _timing_multiplier(el, inputs) -> TimeClass:
    # a product is linear in time only while one of its factors is constant
    x, y = inputs
    return max(x, y) if min(x, y) == TimeClass.CONST else TimeClass.OTHER


MULTIPLIER = ElementRule(
    kind="mul",
    aliases=("multiplier",),
    prefix="M",
    family="multiplier",
    min_inputs=2,
    max_inputs=2,
    gains=False,
    ports=("x", "y"),
    equation="out = x·y   (machine units: 1 × 1 = 1, i.e. 100 V × 100 V / 100 V)",
    doc="multiplier (servo or quarter-square); non-inverting",
    emit=_emit_multiplier,
    realize=_realize_multiplier,
    timing=_timing_multiplier,
    ops=one_op,
    symbol=Symbol(shape="multiplier", label="×"),
)
