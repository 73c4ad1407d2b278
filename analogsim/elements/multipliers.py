"""Multipliers.

Sign convention (a decision, documented in docs/patchboard-format.md): the
product is delivered non-inverted, ``out = x·y`` in machine units, i.e. the
output amplifier of the servo multiplier is counted as part of the element.
"""

from __future__ import annotations

from .base import ElementRule, Symbol

__all__ = ["MULTIPLIER"]


def _emit_multiplier(el, ctx) -> str:
    x, y = (ctx.net(i.net) for i in el.inputs)
    return f"{x}*{y}"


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
    symbol=Symbol(shape="multiplier", label="×"),
)
