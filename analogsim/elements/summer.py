"""The summing amplifier: it inverts the weighted sum of its inputs."""

from __future__ import annotations

from .base import ElementRule, linear_sum, weighted_sum, Symbol

__all__ = ["SUMMER"]


def _emit_summer(el, ctx) -> str:
    return f"-({weighted_sum(el, ctx)})"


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
    symbol=Symbol(shape="amplifier"),
)
