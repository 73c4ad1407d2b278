"""Track-and-hold: the memory of the iterative and hybrid set-ups.

Its output follows its input while the control input is above zero and
holds the value the input had at the instant the control fell to zero or
below, until the control rises above zero again.  The period built it from
an amplifier with a capacitor in its feedback, its input switched by a
relay: the held value is a discrete state of the machine
(:class:`~analogsim.elements.modes.Memory`), which the runtime keeps per
member in sweeps and ensembles, and whose switching instants it finds as
exactly as a comparator's.  The state is the value held, or
:data:`TRACKING` while the element follows its input; at the end of IC it
tracks if the control is above zero, else it holds the input there.

Ideal only: on the real machine it passes through unchanged (its output
amplifier clips with the others); the relay's delay, the tracking lag of
the holding amplifier and its droop in hold are not modelled.
"""

from __future__ import annotations

import math

import numpy as np

from .base import ElementRule, EmitContext, Symbol, one_op
from .modes import Memory, Surface

__all__ = ["TRACK_HOLD", "TRACKING"]

#: The state of a track-and-hold that follows its input (any finite state is a value held).
TRACKING = math.inf


def _follow(lock):
    """The code of a track-and-hold: its input while it tracks, else the value it holds."""

    def follow(x, k):
        s = lock.state(k)
        if s is None:  # outside OP (IC mode, a net evaluated on its own): it follows its input
            return x
        if isinstance(s, float):
            return x if s == TRACKING else s
        s = np.asarray(s)
        return np.where(np.isinf(s), x, s)

    return follow


def _emit_track_hold(el, ctx: EmitContext) -> str:
    lock = ctx.modes()
    k = lock.remember(el.designator)
    return f"{ctx.constant('_th', _follow(lock))}({ctx.net(el.inputs[0].net)}, {k})"


def _memory_track_hold(el, resolver) -> Memory:
    x, c = el.inputs[0].net, el.inputs[1].net
    # each function is negative while the state holds: -c ends the tracking, c ends the hold
    to_hold = (Surface(((c, -1.0),), 0.0, f"{el.designator} holds (its control falls to zero)"),)
    to_track = (Surface(((c, 1.0),), 0.0, f"{el.designator} tracks (its control rises above zero)"),)
    return Memory(
        initial=lambda nets: TRACKING if nets[c] > 0 else float(nets[x]),
        surfaces=lambda state: to_hold if state == TRACKING else to_track,
        latch=lambda state, j, nets: float(nets[x]) if state == TRACKING else TRACKING,
    )


TRACK_HOLD = ElementRule(
    kind="th",
    aliases=("trackhold",),
    prefix="H",
    family="amplifier",
    min_inputs=2,
    max_inputs=2,
    gains=False,
    ports=("in", "ctl"),
    equation="out = in while ctl > 0; else the value in had when ctl fell to zero (at the end of IC: in, "
    "if ctl ≤ 0 there)",
    doc="track-and-hold (an amplifier with a holding capacitor, its input switched by a relay); "
    "non-inverting; hold instants exact; ideal only",
    emit=_emit_track_hold,
    ops=one_op,
    memory=_memory_track_hold,
    symbol=Symbol(shape="track-hold", label="T/H"),
)
