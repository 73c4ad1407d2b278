"""The feedback limiter: a summer whose output biased diodes hold between two limits."""

from __future__ import annotations

from .base import ElementRule, EmitContext, ParamSpec, Symbol, one_op

__all__ = ["LIMITER"]


def _limits(el, settings) -> tuple[float, float]:
    """``(lo, hi)``; ``settings``: anything with ``number(el, key)`` (the resolver, the compiler's context)."""
    return float(settings.number(el, "lo")), float(settings.number(el, "hi"))


def _sum_code(el, ctx: EmitContext) -> str:
    return f"-({' + '.join(ctx.gained(inp) for inp in el.inputs)})"


def _emit_limiter(el, ctx: EmitContext) -> str:
    k = ctx.modes().register(el.designator)
    lo, hi = _limits(el, ctx)
    return f"_limit({_sum_code(el, ctx)}, {ctx.literal(lo, 'its lower limit')}, {ctx.literal(hi, 'its upper limit')}, {k})"


def _validate_limiter(el, resolver, profile):
    """(severity, message) findings on a limiter's settings."""
    lo, hi = _limits(el, resolver)
    out = []
    if not lo < hi:
        out.append(("error", f"limiter {el.designator}: lo={lo:g} is not below hi={hi:g}; expected lo < hi"))
    for key, value in (("lo", lo), ("hi", hi)):
        if abs(value) > 1:
            out.append((
                "error",
                f"limiter {el.designator}: {key}={value:g} lies beyond one machine unit; the diode bias comes "
                "from the reference through a pot, so expected -1 ≤ lo < hi ≤ 1",
            ))
    return out


def _switching_limiter(el, resolver):
    lo, hi = _limits(el, resolver)
    terms = tuple((inp.net, -inp.gain) for inp in el.inputs)
    return [
        (terms, -lo, f"{el.designator} reaches its lower limit {lo:g}"),
        (terms, -hi, f"{el.designator} reaches its upper limit {hi:g}"),
    ]


LIMITER = ElementRule(
    kind="lim",
    aliases=("limiter",),
    prefix="A",
    family="amplifier",
    min_inputs=1,
    max_inputs=None,
    gains=True,
    params=(
        ParamSpec("lo", "expr", default="-1", doc="lower limit, machine units (a number or a formula of board params)"),
        ParamSpec("hi", "expr", default="+1", doc="upper limit, machine units; -1 ≤ lo < hi ≤ 1"),
    ),
    equation="out = min(max(-Σ gᵢ·inᵢ, lo), hi)",
    doc="summer with a feedback limiter (biased diodes): it inverts, and its output stays between lo and hi",
    emit=_emit_limiter,
    validate=_validate_limiter,
    switching=_switching_limiter,
    ops=one_op,
    symbol=Symbol(shape="limiter", settings="{lo} … {hi}"),
)
