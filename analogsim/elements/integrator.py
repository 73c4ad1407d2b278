"""The integrator: an amplifier with a capacitor in its feedback path.

It inverts, as every amplifier of the period does; input gains are the ratios of the
feedback capacitor to the input resistors (1 and 10 on the REAC).
"""

from __future__ import annotations

from dataclasses import replace

from .base import ElementRule, EmitContext, ParamSpec, Symbol, TimeClass, linear_sum, weighted_ops, weighted_sum

__all__ = ["INTEGRATOR", "lag"]


def _emit_integrator(el, ctx: EmitContext) -> str:
    # the state's derivative; the output net is the state itself
    return f"-({weighted_sum(el, ctx)})" if el.inputs else "0.0"


def _realize_integrator(el, ctx):
    """Finite gain (OP), leakage and drift (OP and HOLD), and the absorption branch."""
    ni, mode = ctx.nonideal, ctx.mode
    sum_g = sum(i.gain for i in el.inputs)
    inputs = []
    extra = []
    if mode == "op":  # in HOLD and IC the input resistors are disconnected
        scale = 1.0 / (1.0 + 1.0 / ni.finite_gain) if ni.finite_gain else 1.0
        inputs += [replace(i, gain=i.gain * scale) for i in el.inputs]
        if ni.finite_gain and sum_g:
            inputs.append(ctx.input(el.output, sum_g / (ni.finite_gain + 1.0), el.location))
    if mode != "ic":
        if ni.leakage:
            inputs.append(ctx.input(el.output, 1.0 / ni.leakage, el.location))
        if ctx.drift_net is not None:
            inputs.append(ctx.input(ctx.drift_net, float(ni.drift), el.location))
    if ni.absorption:
        # C dv/dt = -I - (v - w)/R_a,  C_a dw/dt = (v - w)/R_a:  per unit C, with tau = R_a C_a
        tau, alpha = ni.absorption_tau, ni.absorption
        d = ctx.namer.designator(el.designator, "D", INTEGRATOR.prefix)
        w = ctx.namer.net(el.designator, "da")
        ctx.synthetic(d, el.designator, "absorption", tau)
        if mode != "ic":
            inputs += [ctx.input(el.output, alpha / tau, el.location), ctx.input(w, -alpha / tau, el.location)]
        branch = (ctx.input(el.output, -1.0 / tau), ctx.input(w, 1.0 / tau))
        extra.append(ctx.element(d, el.kind, w, branch, (("ic", el.param("ic", "0")),), location=el.location))
    return [replace(el, inputs=tuple(inputs)), *extra]


def _validate_integrator(el, resolver, profile):
    """(severity, message) findings on an integrator's IC."""
    _, value = resolver.net_or_number(el, "ic")
    if value is not None and abs(value) > 1:
        return [(
            "warning",
            f"IC of {el.designator} is {value:g}, beyond one machine unit: it starts overloaded "
            "(a pot from the reference cannot set it; rescale)",
        )]
    return []


def lag(ctx, real: str, source: str, target: str, gain: float, tau: float, letter: str, what: str, location):
    """A first-order lag ``target' = (gain·source - target)/tau`` modelling ``what`` of the
    element ``real``: an integrator with unity feedback, one extra state that settles in IC."""
    d = ctx.namer.designator(real, letter, INTEGRATOR.prefix)
    ctx.synthetic(d, real, what, tau)
    ctx.lagging(tau)
    inputs = (ctx.input(source, -gain / tau), ctx.input(target, 1.0 / tau))
    return ctx.element(d, INTEGRATOR.kind, target, inputs, (("ic", "0"),), location=location)


def _timing_integrator(el, inputs) -> TimeClass:
    # constant inputs charge it at a constant rate: a time base
    return TimeClass.AFFINE if all(c == TimeClass.CONST for c in inputs) else TimeClass.OTHER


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
            per_member=True,
        ),
    ),
    equation="out(t) = IC - ∫₀ᵗ Σ gᵢ·inᵢ dt",
    doc="integrator; an integrator with no inputs holds its IC",
    integrates=True,
    emit=_emit_integrator,
    linear=linear_sum,
    realize=_realize_integrator,
    validate=_validate_integrator,
    timing=_timing_integrator,
    ops=weighted_ops,
    symbol=Symbol(shape="integrator", settings="IC {ic}"),
)
