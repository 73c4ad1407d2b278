"""Switching elements: the relay comparator and the feedback limiter.

Both make the right-hand side non-smooth.  The generated code stays
straight-line: each element is one call of a helper that works on one
state (Python comparisons, fast in the scalar right-hand side) and on a
batch of states (``numpy.where`` / ``numpy.clip``, element-wise).  The run
stops the solver at every switching instant (a solver event on the
element's switching function) and integrates between them with the switch
positions locked, so no step straddles a relay change-over or a limiter
corner (see :mod:`analogsim.runtime.switching`).
"""

from __future__ import annotations

import numpy as np

from .base import ElementRule, ParamSpec

__all__ = ["COMPARATOR", "LIMITER", "ModeLock", "mode_lock"]


class ModeLock:
    """The switch positions of a board's comparators and limiters.

    Free (``modes is None``) each element decides from its input, as the
    hardware does.  While the solver integrates between two switching
    instants, :mod:`analogsim.runtime.switching` locks every position (``modes[k]``
    for the element registered as ``k``: a comparator's sign of x, a
    limiter's -2 held at lo, 0 linear, +2 held at hi), so that no stage of a
    step evaluates the right-hand side of the other side of a switch.
    Arrays (a batch of states, a recorded trajectory) are always free.
    """

    def __init__(self):
        self.index: dict[str, int] = {}
        self.modes = None

    def register(self, designator: str) -> int:
        return self.index.setdefault(designator, len(self.index))

    def switch(self, x, a, b, k):
        """The relay's change-over contact: ``a`` while ``x > 0``, else ``b``."""
        if isinstance(x, float):
            if self.modes is not None:
                return a if self.modes[k] > 0 else b
            return a if x > 0 else b
        return np.where(np.asarray(x) > 0, a, b)

    def limit(self, v, lo, hi, k):
        """``v`` held between ``lo`` and ``hi`` (biased diodes in the feedback path)."""
        if isinstance(v, float):
            if self.modes is not None:
                m = self.modes[k]
                return lo if m < 0 else (hi if m > 0 else v)
            return lo if v < lo else (hi if v > hi else v)
        return np.clip(v, lo, hi)


def mode_lock(ctx) -> ModeLock:
    """The board's lock, shared by the scalar and batch code (one per compile)."""
    lock = ctx.constants.get("_lock")
    if lock is None:
        lock = ctx.constants["_lock"] = ModeLock()
        ctx.constants["_switch"] = lock.switch
        ctx.constants["_limit"] = lock.limit
    return lock


def _emit_comparator(el, ctx) -> str:
    k = mode_lock(ctx).register(el.designator)
    x, a = (ctx.net(i.net) for i in el.inputs[:2])
    b = ctx.net(el.inputs[2].net) if len(el.inputs) > 2 else "0.0"
    return f"_switch({x}, {a}, {b}, {k})"


def _limits(el, ctx) -> tuple[float, float]:
    return float(ctx.resolver.number(el, "lo")), float(ctx.resolver.number(el, "hi"))


def _sum_code(el, ctx) -> str:
    return f"-({' + '.join(ctx.gained(inp) for inp in el.inputs)})"


def _emit_limiter(el, ctx) -> str:
    k = mode_lock(ctx).register(el.designator)
    lo, hi = _limits(el, ctx)
    return f"_limit({_sum_code(el, ctx)}, {lo!r}, {hi!r}, {k})"


def _validate_limiter(el, resolver, profile):
    """(severity, message) findings on a limiter's settings."""
    lo, hi = float(resolver.number(el, "lo")), float(resolver.number(el, "hi"))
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


def _switching_comparator(el, resolver):
    return [(((el.inputs[0].net, 1.0),), 0.0, f"{el.designator} changes over (x = 0)")]


def _switching_limiter(el, resolver):
    lo, hi = float(resolver.number(el, "lo")), float(resolver.number(el, "hi"))
    terms = tuple((inp.net, -inp.gain) for inp in el.inputs)
    return [
        (terms, -lo, f"{el.designator} reaches its lower limit {lo:g}"),
        (terms, -hi, f"{el.designator} reaches its upper limit {hi:g}"),
    ]


COMPARATOR = ElementRule(
    kind="cmp",
    aliases=("comparator",),
    prefix="C",
    family="comparator",
    min_inputs=2,
    max_inputs=3,
    gains=False,
    ports=("x", "a", "b"),
    equation="out = a while x > 0, else b (b unpatched: 0, the grounded contact)",
    doc="relay comparator: its change-over contact connects the output to a or b as x changes sign "
    "(no hysteresis, no relay delay); non-inverting, no amplifier behind it",
    watched=False,
    emit=_emit_comparator,
    switching=_switching_comparator,
)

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
)


