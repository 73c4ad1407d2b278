"""The high-gain amplifier: implicit function generation.

An amplifier without a feedback element of its own, its feedback patched
through other elements (a multiplier for a division or a square root, a
function generator for an inverse function): its output ``z`` takes the
value that makes the weighted sum of its inputs zero, ``Σ(z) = Σ gᵢ·inᵢ = 0``.
The algebraic loop it closes is legal (:func:`analogsim.check.implicit_loops`)
and is solved at every evaluation of the board: the compiler writes the
loop's nets as one generated function of ``z`` (its *residual*, ``Σ``), and
the amplifier's code hands that function to a root finder, :func:`settle`.

An amplifier inverts: ``z = -A·Σ(z)`` with the gain ``A`` very large, so the
output runs up while ``Σ < 0`` and down while ``Σ > 0`` and comes to rest at
a root where ``Σ`` rises through zero (negative feedback; where ``Σ`` falls
through zero the feedback is positive and the rest is unstable).  On the
ideal machine the output is the root it reaches from zero: from ``z = 0``
it moves the way ``-Σ(0)`` points and stops at the first zero of ``Σ`` it
meets -- always one where ``Σ`` rises.  If it meets none within its rails
(``±RAIL`` machine units) it ends on the rail, as a saturated amplifier
does: the loop has no solution (a divisor through zero, the square root of
a negative number, positive feedback), the output is far beyond full scale
and its overload lamp lights at the instant it left the range.

The search: ``Σ`` at ``z = 0`` and at ``±RAIL·2⁻ᵏ`` (``k = 11 … 0``: fine steps
near zero, where the machine works), then, in the first step where ``Σ``
changed sign, a bracketing root finder (the Illinois variant of regula
falsi) to the precision of floating point; a linear loop (a division) is
solved in one step.  A loop whose ``Σ`` goes through zero twice within one
search step (an inverse function generator whose table is not monotonic)
may be passed over: a set-up of the period had the same ambiguity.

On the real machine (``realize``) the amplifier has the profile's finite
open-loop gain ``A`` (``finite_gain``): it rests where ``Σ + z/A = 0``, a
static error; and its bandwidth (``bandwidth``: unity-gain ``f_u``): its
output follows ``z' = -2π f_u (Σ(z) + z/A)``, a state of the machine, which
settles in a few ``1/(2π f_u)`` after every change.
"""

from __future__ import annotations

import math
from dataclasses import replace

import networkx as nx
import numpy as np

from .base import ElementRule, EmitContext, Symbol, weighted_sum
from .integrator import INTEGRATOR
from .loops import implicit_loops, loop_order

__all__ = ["HIGH_GAIN", "RAIL", "settle", "settle_one"]

#: The rails of a high-gain amplifier, machine units: where its output ends when its loop has no solution.
RAIL = 10.0
#: The search steps from zero: ±RAIL·2⁻ᵏ for k = STEPS-1 ... 0.
STEPS = 12
_POINTS = tuple(RAIL * 2.0 ** -k for k in range(STEPS - 1, -1, -1))
#: Iterations of the bracketing root finder at most (it converges in a few).
_ITERATIONS = 100
_EPS = float(np.finfo(float).eps)


def _close(a, b):
    """Whether ``a`` and ``b`` agree to the precision of floating point."""
    return abs(b - a) <= 4.0 * _EPS * max(abs(a), abs(b), 1e-300)


def settle_one(residual, args) -> float:
    """The rest of the output of one state (floats): see the module text."""
    f0 = residual(0.0, *args)
    if f0 == 0.0:
        return 0.0
    d = -1.0 if f0 > 0 else 1.0  # the way the output runs
    a, fa = 0.0, f0
    for p in _POINTS:
        b = d * p
        fb = residual(b, *args)
        if fb == 0.0:
            return b
        if (fb > 0) != (f0 > 0):
            return _illinois_one(residual, args, a, fa, b, fb)
        a, fa = b, fb
    return d * RAIL


def _illinois_one(residual, args, a, fa, b, fb) -> float:
    """The root between ``a`` and ``b`` (``fa`` and ``fb`` of opposite signs)."""
    for _ in range(_ITERATIONS):
        c = b - fb * (b - a) / (fb - fa)
        if not min(a, b) < c < max(a, b):  # (round-off at the end of the bracket)
            c = 0.5 * (a + b)
        fc = residual(c, *args)
        if fc == 0.0 or _close(c, b):
            return c
        if (fc > 0) == (fb > 0):  # the root stays between a and c: a's weight halves (Illinois)
            fa = 0.5 * fa
        else:
            a, fa = b, fb
        b, fb = c, fc
    return b


def settle(residual, args):
    """The rest of the output for arrays of states (the nets of ``args`` arrays, which
    broadcast, or floats); one state's floats go to :func:`settle_one`."""
    if all(isinstance(v, float) for v in args):
        return settle_one(residual, args)
    f0 = np.asarray(residual(0.0, *args), dtype=float)
    d = np.where(f0 > 0, -1.0, 1.0)
    a, fa = np.zeros_like(f0), f0.copy()
    b, fb = a.copy(), f0.copy()
    searching = f0 != 0.0  # no sign change found yet
    for p in _POINTS:
        if not searching.any():
            break
        z = d * p
        fz = np.broadcast_to(np.asarray(residual(z, *args), dtype=float), f0.shape)
        found = searching & (((fz > 0) != (f0 > 0)) | (fz == 0.0))
        b, fb = np.where(found, z, b), np.where(found, fz, fb)
        a, fa = np.where(searching & ~found, z, a), np.where(searching & ~found, fz, fa)
        searching = searching & ~found
    z = _illinois(residual, args, a, fa, b, fb, searching | (fb == 0.0))
    return np.where(searching, d * RAIL, z)


def _illinois(residual, args, a, fa, b, fb, done):
    """The Illinois iteration element-wise, every bracket [a, b] at once (``done``: none to refine)."""
    for _ in range(_ITERATIONS):
        if done.all():
            break
        with np.errstate(invalid="ignore", divide="ignore"):
            c = b - fb * (b - a) / (fb - fa)
        c = np.where((np.minimum(a, b) < c) & (c < np.maximum(a, b)), c, 0.5 * (a + b))
        c = np.where(done, b, c)
        fc = np.broadcast_to(np.asarray(residual(c, *args), dtype=float), a.shape)
        last = ~done & ((fc == 0.0) | (np.abs(c - b) <= 4.0 * _EPS * np.maximum(np.maximum(np.abs(b), np.abs(c)), 1e-300)))
        same = (fc > 0) == (fb > 0)
        move = ~done & ~last
        fa = np.where(move & same, 0.5 * fa, fa)
        a, fa = np.where(move & ~same, b, a), np.where(move & ~same, fb, fa)
        b, fb = np.where(done, b, c), np.where(done, fb, fc)
        done = done | last
    return b


def _emit_high_gain(el, ctx: EmitContext) -> str:
    loop, args = ctx.loop(el, weighted_sum(el, ctx))
    return f"{ctx.constant('_hg', settle, scalar=settle)}({loop}, ({args}))"


class _Settings:
    """What the ``linear`` hooks ask of a context, answered from the board's settings alone."""

    def __init__(self, resolver):
        self.number = resolver.number

    @staticmethod
    def dial(k):
        return k

    @staticmethod
    def member_values(el, key):
        return None


def _loop_slope(el, nets, resolver) -> float | None:
    """``dΣ/dz`` of a loop of linear elements (None: an element of the loop is not linear,
    its sign is the signals' to say)."""
    from . import ELEMENTS

    board = resolver.board
    drivers, settings = board.drivers(), _Settings(resolver)
    rate = {el.output: 1.0}
    try:
        order = loop_order(board, el.output, nets)
    except nx.NetworkXUnfeasible:  # another loop among its nets: the checker names it
        return None
    for net in order:
        driver = drivers[net]
        linear = ELEMENTS[driver.kind].linear
        if linear is None:
            return None
        terms, _ = linear(driver, settings)
        rate[net] = sum(c * rate.get(n, 0.0) for n, c in terms)
    return sum(inp.gain * rate.get(inp.net, 0.0) for inp in el.inputs)


def _validate_high_gain(el, resolver, profile):
    loops = implicit_loops(resolver.board)
    if el.output not in loops:
        return []  # (the checker says why: no loop, or one shared with another)
    slope = _loop_slope(el, loops[el.output][1], resolver)
    if slope is not None and slope <= 0:
        return [(
            "error",
            f"high-gain amplifier {el.designator}: positive feedback: its input sum "
            f"{'falls' if slope < 0 else 'does not change'} as its output rises (dΣ/dz = {slope:g}), so its output "
            "runs to a rail; the loop through its feedback needs one sign change more (or one less)",
        )]
    return []


def _realize_high_gain(el, ctx):
    """Finite open-loop gain: the amplifier's own output in its sum, weighted ``1/A``;
    and finite bandwidth: its output a state, ``z' = -2π f_u (Σ + z/A)``."""
    ni = ctx.nonideal
    inputs = list(el.inputs)
    if ni.finite_gain:
        inputs.append(ctx.input(el.output, 1.0 / ni.finite_gain, el.location))
    if not ni.bandwidth:
        return [replace(el, inputs=tuple(inputs))]
    rate = 2.0 * math.pi * ni.bandwidth
    ctx.synthetic(el.designator, el.designator, "bandwidth")
    ctx.lagging(1.0 / rate)
    ctx.at_rest(el.designator, settle_one)
    scaled = tuple(replace(i, gain=i.gain * rate) for i in inputs)
    return [replace(el, kind=INTEGRATOR.kind, inputs=scaled, params=(("ic", "0"),))]


HIGH_GAIN = ElementRule(
    kind="hg",
    aliases=("highgain",),
    prefix="A",
    family="amplifier",
    min_inputs=1,
    max_inputs=None,
    gains=True,
    equation="out = z where Σ gᵢ·inᵢ = 0 (the loop through its feedback solved; the root its output reaches "
    "from 0, where Σ rises through zero; none within ±10: on the rail)",
    doc="high-gain amplifier (no feedback element of its own): implicit function generation, e.g. "
    "z = x/y with a multiplier z·y, z = √x with z·z in its feedback",
    implicit=True,
    emit=_emit_high_gain,
    validate=_validate_high_gain,
    realize=_realize_high_gain,
    symbol=Symbol(shape="high-gain", label="∞"),
)
