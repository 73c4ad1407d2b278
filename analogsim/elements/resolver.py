"""The servo resolver: sine or cosine of an angle.

A servo positions the resolver's shaft at the angle its input stands for
(``range=`` radians per machine unit: the input's full scale maps to
``±range``); the rotor, excited by the ``r`` input (the reference when
unpatched), gives ``r·sin`` or ``r·cos`` of that angle (``fn=``).  A shaft
turns without an end stop, so the angle range may exceed a half turn.  On
the real machine its servo lags and has the static error of the servo
multipliers' (:func:`~analogsim.elements.multipliers.servo_path`, the
profile's ``servo_lag`` and ``multiplier_error``).
"""

from __future__ import annotations

import math

import numpy as np

from .base import ElementRule, EmitContext, ParamSpec, Symbol, TimeClass
from .multipliers import servo_path

__all__ = ["RESOLVER", "FUNCTIONS"]

#: ``fn=`` -> (the function of one float, of arrays)
FUNCTIONS = {"sin": (math.sin, np.sin), "cos": (math.cos, np.cos)}


def _fn(el) -> str:
    return el.param("fn", "sin")


def _emit_resolver(el, ctx: EmitContext) -> str:
    scalar, array = FUNCTIONS[_fn(el)]
    angle = f"{float(ctx.number(el, 'range'))!r}*{ctx.net(el.inputs[0].net)}"
    code = f"{ctx.constant('_' + _fn(el), array, scalar=scalar)}({angle})"
    return f"{ctx.net(el.inputs[1].net)}*{code}" if len(el.inputs) > 1 else code


def _validate_resolver(el, resolver, profile):
    out = []
    if _fn(el) not in FUNCTIONS:
        out.append(("error", f"resolver {el.designator}: fn={_fn(el)} is not one of {', '.join(FUNCTIONS)}"))
    angle = resolver.number(el, "range")
    if not (math.isfinite(angle) and angle > 0):
        out.append(("error", f"resolver {el.designator}: range={angle:g}; expected the angle of one machine unit, "
                             "a positive number of radians"))
    return out


def _realize_resolver(el, ctx):
    """The servo that turns the shaft: its lag and static error on the angle."""
    return servo_path(el, ctx, "shaft")


def _timing_resolver(el, inputs) -> TimeClass:
    return TimeClass.CONST if all(c == TimeClass.CONST for c in inputs) else TimeClass.OTHER


def _ops_resolver(el) -> int:
    return 2 + (len(el.inputs) > 1)  # the angle's scale, the call, the excitation


RESOLVER = ElementRule(
    kind="res",
    aliases=("resolver",),
    prefix="S",
    family="resolver",
    min_inputs=1,
    max_inputs=2,
    gains=False,
    ports=("angle", "r"),
    params=(
        ParamSpec("fn", "name", default="sin", doc="sin or cos: which winding the output is taken from"),
        ParamSpec(
            "range",
            "expr",
            default="pi",
            doc="the angle of one machine unit of the input, radians (a number or a formula of board params, "
            "e.g. pi: ±1 is ±180°)",
        ),
    ),
    equation="out = r·sin(range·angle) (fn=sin) or r·cos(range·angle) (fn=cos); r unpatched: 1",
    doc="servo resolver (a servo turns the shaft to the angle; sine-cosine windings); non-inverting",
    emit=_emit_resolver,
    validate=_validate_resolver,
    realize=_realize_resolver,
    timing=_timing_resolver,
    ops=_ops_resolver,
    symbol=Symbol(shape="resolver", settings="{fn}, 1 = {range} rad"),
)
