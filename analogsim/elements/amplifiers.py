"""Operational amplifiers: integrator, summer, inverter.

Every amplifier of the period inverts.  Input gains are the ratios of the
feedback element to the input resistors (1 and 10 on the REAC).
"""

from __future__ import annotations

from .base import ElementRule, ParamSpec

__all__ = ["INTEGRATOR", "SUMMER", "INVERTER"]


def _weighted_sum(el, ctx) -> str:
    terms = [ctx.gained(inp) for inp in el.inputs]
    return " + ".join(terms) if terms else "0.0"


def _emit_integrator(el, ctx) -> str:
    # the state's derivative; the output net is the state itself
    return f"-({_weighted_sum(el, ctx)})" if el.inputs else "0.0"


def _emit_summer(el, ctx) -> str:
    return f"-({_weighted_sum(el, ctx)})"


def _emit_inverter(el, ctx) -> str:
    return f"-({ctx.net(el.inputs[0].net)})"


def _linear_sum(el, ctx):
    return [(inp.net, -float(inp.gain)) for inp in el.inputs], 0.0


def _linear_inverter(el, ctx):
    return [(el.inputs[0].net, -1.0)], 0.0


INTEGRATOR = ElementRule(
    kind="int",
    aliases=("integrator",),
    prefix="A",
    family="amplifier",
    min_inputs=0,
    max_inputs=None,
    gains=True,
    params=(
        ParamSpec(
            "ic",
            "net-or-expr",
            default="0",
            doc="initial condition: a number (or formula of board params), or a net "
            "(as when a pot feeds the IC input); the output takes this value in IC mode",
        ),
    ),
    equation="out(t) = IC - ∫₀ᵗ Σ gᵢ·inᵢ dt",
    doc="integrator; an integrator with no inputs holds its IC",
    integrates=True,
    emit=_emit_integrator,
    linear=_linear_sum,
)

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
    linear=_linear_sum,
)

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
)
