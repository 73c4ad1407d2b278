"""The integrator: an amplifier with a capacitor in its feedback path.

It inverts, as every amplifier of the period does; input gains are the ratios of the
feedback capacitor to the input resistors (1 and 10 on the REAC).
"""

from __future__ import annotations

from .base import ElementRule, ParamSpec, linear_sum, weighted_sum, Symbol

__all__ = ["INTEGRATOR"]


def _emit_integrator(el, ctx) -> str:
    # the state's derivative; the output net is the state itself
    return f"-({weighted_sum(el, ctx)})" if el.inputs else "0.0"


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
    linear=linear_sum,
    symbol=Symbol(shape="integrator", settings="IC {ic}"),
)
