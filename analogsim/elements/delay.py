"""The transport delay: ``out(t) = in(t - tau)``.

On the ideal machine the delay is exact: the runtime records the run as it
goes and the delay's code reads its input's past
(:class:`~analogsim.elements.history.Histories`); before ``tau`` seconds of
OP the output is the input's value at the end of IC (the line was charged to
it), and the solver stops at every multiple of ``tau``, where the start of
the run comes out again.  A single run only: a sweep or an ensemble of a
board with a delay is refused (run the members one by one).

On the real machine (``transport_pade``) the delay is the period's Padé
network of order ``pade=`` (2 or 4): the all-pass ``N(-s tau)/N(s tau)``,
``N`` the Padé polynomial of ``e^(-s tau)``, built of ``pade`` integrators
and a summer (controllable canonical form) which settle in IC at rest on the
input; its phase is exact at low frequency and lags behind the true delay's
above about ``pade/tau`` rad/s, which the error budget shows.
"""

from __future__ import annotations

import math

from .base import ElementRule, EmitContext, ParamSpec, Symbol
from .integrator import INTEGRATOR
from .summer import SUMMER

__all__ = ["DELAY", "pade_coefficients"]

#: The Padé orders the networks come in.
ORDERS = (2, 4)


def _tau(el, settings) -> float:
    return float(settings.number(el, "tau"))


def _emit_delay(el, ctx: EmitContext) -> str:
    histories = ctx.histories()
    j = histories.line(el.inputs[0].net, _tau(el, ctx))
    name = ctx.constant("_dl", histories.value)
    return f"{name}({j}, t, {ctx.net(el.inputs[0].net)})"


def _validate_delay(el, resolver, profile):
    out = []
    tau = _tau(el, resolver)
    if not (math.isfinite(tau) and tau > 0):
        out.append(("error", f"delay {el.designator}: tau={tau:g}; expected a positive number of machine seconds"))
    order = el.param("pade", "4")
    if order not in {str(n) for n in ORDERS}:
        out.append(("error", f"delay {el.designator}: pade={order}; expected one of {', '.join(map(str, ORDERS))}"))
    return out


def pade_coefficients(order: int) -> list[float]:
    """``c_k`` of the Padé polynomial ``N(x) = Σ c_k x^k`` of ``e^(-x) ≈ N(-x)/N(x)``."""
    n = order
    return [math.factorial(2 * n - k) * math.factorial(n) / (math.factorial(2 * n) * math.factorial(k) * math.factorial(n - k))
            for k in range(n + 1)]


def _realize_delay(el, ctx):
    """The Padé network: ``w`` with ``D(s) w = u`` (D the monic denominator) in ``n``
    integrators, ``x_(k+1) = w^(k)``; the output ``u + Σ e_k x_(k+1)`` in a summer
    (``e_k`` the odd coefficients of ``N(-s) - N(s)``, over ``D``'s leading one)."""
    if not ctx.nonideal.transport_pade:
        return [el]
    n, tau, u = int(el.param("pade", "4")), _tau(el, ctx.resolver), el.inputs[0].net
    c = pade_coefficients(n)
    lead = c[n] * tau**n
    d = [c[k] * tau**k / lead for k in range(n)]
    e = [(-2.0 * c[k] * tau**k / lead if k % 2 else 0.0) for k in range(n)]
    states = [ctx.namer.net(el.designator, f"w{k}") for k in range(n)]
    out = []
    for k, net in enumerate(states):
        designator = ctx.namer.designator(el.designator, f"W{k + 1}", INTEGRATOR.prefix)
        ctx.synthetic(designator, el.designator, "transport_pade")
        ctx.at_rest(designator, None)
        if k < n - 1:
            inputs = (ctx.input(states[k + 1], -1.0),)  # x_(k+1)' = x_(k+2)
        else:  # x_n' = u - Σ d_k x_(k+1)
            inputs = (ctx.input(u, -1.0), *(ctx.input(states[i], d[i]) for i in range(n)))
        out.append(ctx.element(designator, INTEGRATOR.kind, net, inputs, (("ic", "0"),), location=el.location))
    taps = (ctx.input(u, -1.0), *(ctx.input(states[k], -e[k]) for k in range(n) if e[k]))
    out.append(ctx.element(el.designator, SUMMER.kind, el.output, taps, location=el.location))
    return out


DELAY = ElementRule(
    kind="delay",
    aliases=("transport",),
    prefix="D",
    family="delay",
    min_inputs=1,
    max_inputs=1,
    gains=False,
    params=(
        ParamSpec("tau", "expr", required=True, doc="the delay, machine seconds (a number or a formula of board params)"),
        ParamSpec("pade", "int", default="4", doc="the order of the Padé network that stands for it on the real "
                  "machine: 2 or 4"),
    ),
    equation="out(t) = in(t - tau); for t < tau: in at the end of IC",
    doc="transport delay (exact on ideal, a Padé network on the real machine); non-inverting; single runs only",
    emit=_emit_delay,
    validate=_validate_delay,
    realize=_realize_delay,
    symbol=Symbol(shape="delay-line", label="e^(-sτ)", settings="τ = {tau} s"),
)
