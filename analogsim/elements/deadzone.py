"""The dead zone: two biased diodes that pass nothing of their input until it
leaves the band ``-d … +d``, as the period's "dead space" diode units did
(backlash, static friction, a valve's overlap).

``out = in - d`` above ``+d``, ``in + d`` below ``-d``, 0 in between.  The
network is passive: it does not invert and no amplifier stands behind it
(its output is never larger than its input).  Its two corners are switching
functions, so a single run stops the solver exactly where the input enters
or leaves the band and no step straddles a corner; between them the piece
is locked, as for a limiter.  On the ``reac`` profile it is ideal only (the
diodes' forward drop and the network's loading are not modelled).
"""

from __future__ import annotations

import numpy as np

from .base import ElementRule, EmitContext, ParamSpec, Symbol, TimeClass, one_op

__all__ = ["DEAD_ZONE"]


def _half_width(el, settings) -> float:
    return float(settings.number(el, "d"))


def _network(lock):
    """The code of a dead zone: the piece its switching functions' sides give while the
    runtime locks them (-2 below the band, 0 inside, +2 above), else the input's own."""

    def dead_zone(v, d, k):
        if isinstance(v, float):
            m = lock.modes[k] if lock.modes is not None else (2 if v > d else (-2 if v < -d else 0))
            return v - d if m > 0 else (v + d if m < 0 else 0.0)
        v = np.asarray(v)
        return np.where(v > d, v - d, np.where(v < -d, v + d, 0.0))

    return dead_zone


def _emit_dead_zone(el, ctx: EmitContext) -> str:
    lock = ctx.modes()
    k = lock.register(el.designator)
    return f"{ctx.constant('_dz', _network(lock))}({ctx.net(el.inputs[0].net)}, {_half_width(el, ctx)!r}, {k})"


def _switching_dead_zone(el, resolver):
    d = _half_width(el, resolver)
    x = ((el.inputs[0].net, 1.0),)
    return [
        (x, d, f"{el.designator} leaves or enters its dead zone at -{d:g}"),
        (x, -d, f"{el.designator} leaves or enters its dead zone at +{d:g}"),
    ]


def _timing_dead_zone(el, inputs) -> TimeClass:
    # of a constant, a constant; of anything else, a broken line at best
    return TimeClass.CONST if all(c == TimeClass.CONST for c in inputs) else TimeClass.OTHER


def _validate_dead_zone(el, resolver, profile):
    d = _half_width(el, resolver)
    if not 0 < d < 1:
        return [("error", f"dead zone {el.designator}: d={d:g} is outside 0 < d < 1; the diodes' bias comes from "
                          "the reference through a pot, so expected a half-width within one machine unit")]
    return []


DEAD_ZONE = ElementRule(
    kind="dead",
    aliases=("deadzone",),
    prefix="D",
    family="function",
    min_inputs=1,
    max_inputs=1,
    gains=False,
    params=(ParamSpec("d", "expr", required=True, doc="half-width of the dead band, machine units, 0 < d < 1"),),
    equation="out = in - d above +d, in + d below -d, 0 in between",
    doc="dead zone (biased diodes, passive): non-inverting, no amplifier behind it; ideal only on reac",
    watched=False,
    emit=_emit_dead_zone,
    switching=_switching_dead_zone,
    timing=_timing_dead_zone,
    ops=one_op,
    validate=_validate_dead_zone,
    symbol=Symbol(shape="function", settings="±{d}"),
)
