"""The relay comparator: a change-over contact driven by the sign of its input.

With ``hyst=0`` (the default) the contact changes over where ``x`` crosses
zero: a switching function of the present input, which the runtime locks
between switching instants.  With ``hyst=H > 0`` the relay has memory, as a
relay with different pick-up and drop-out levels does: the contact goes to
``a`` when ``x`` rises above ``+H``, to ``b`` when ``x`` falls below ``-H``,
and stays where it is in between, so its position is a discrete state of
the machine (:class:`~analogsim.elements.modes.Memory`) that the runtime
keeps, per member in a sweep or an ensemble.
"""

from __future__ import annotations

import numpy as np

from .base import ElementRule, EmitContext, ParamSpec, Symbol, one_op
from .modes import Memory, Surface

__all__ = ["COMPARATOR"]


def _hysteresis(el, number) -> float:
    return float(number(el, "hyst"))


def _contact(lock):
    """The code of a relay with memory: ``a`` while its state is +1, ``b`` while -1."""

    def contact(x, a, b, k):
        s = lock.state(k)
        if s is None:  # outside OP (IC mode, a net evaluated on its own): the sign of x decides
            s = x
        if isinstance(s, float):
            return a if s > 0 else b
        return np.where(np.asarray(s) > 0, a, b)

    return contact


def _emit_comparator(el, ctx: EmitContext) -> str:
    x, a = (ctx.net(i.net) for i in el.inputs[:2])
    b = ctx.net(el.inputs[2].net) if len(el.inputs) > 2 else "0.0"
    lock = ctx.modes()
    if _hysteresis(el, ctx.number) == 0:
        return f"_switch({x}, {a}, {b}, {lock.register(el.designator)})"
    k = lock.remember(el.designator)
    return f"{ctx.constant('_relay', _contact(lock))}({x}, {a}, {b}, {k})"


def _switching_comparator(el, resolver):
    if _hysteresis(el, resolver.number) > 0:
        return []  # its instants are those of its memory
    return [(((el.inputs[0].net, 1.0),), 0.0, f"{el.designator} changes over (x = 0)")]


def _memory_comparator(el, resolver) -> Memory:
    h = _hysteresis(el, resolver.number)
    x = el.inputs[0].net
    # each function is negative while the contact stays: -x - H drops it to b, x - H picks up a
    to_b = (Surface(((x, -1.0),), -h, f"{el.designator} drops out to b (x falls below -{h:g})"),)
    to_a = (Surface(((x, 1.0),), -h, f"{el.designator} picks up a (x rises above +{h:g})"),)
    return Memory(
        initial=lambda nets: 1.0 if nets[x] > 0 else -1.0,  # the end of IC: a when x > 0, else b
        surfaces=lambda state: to_b if state > 0 else to_a,
        after=lambda state, j: -state,
    )


def _validate_comparator(el, resolver, profile):
    h = _hysteresis(el, resolver.number)
    if not 0 <= h <= 1:
        return [("error", f"comparator {el.designator}: hyst={h:g} is outside 0 ≤ hyst ≤ 1 (machine units of x)")]
    return []


COMPARATOR = ElementRule(
    kind="cmp",
    aliases=("comparator",),
    prefix="C",
    family="comparator",
    min_inputs=2,
    max_inputs=3,
    gains=False,
    ports=("x", "a", "b"),
    params=(
        ParamSpec(
            "hyst",
            "expr",
            default="0",
            doc="hysteresis H, machine units, 0 ≤ H ≤ 1: the contact goes to a when x rises above +H and to b "
            "when x falls below -H, and stays in between; at the end of IC it takes a when x > 0, else b",
        ),
    ),
    equation="out = a while x > 0, else b (b unpatched: 0, the grounded contact); with hyst=H: a after x rose "
    "above +H, b after x fell below -H",
    doc="relay comparator: its change-over contact connects the output to a or b as x changes sign "
    "(no relay delay); non-inverting, no amplifier behind it",
    watched=False,
    emit=_emit_comparator,
    switching=_switching_comparator,
    ops=one_op,
    validate=_validate_comparator,
    memory=_memory_comparator,
    symbol=Symbol(shape="relay"),
)
