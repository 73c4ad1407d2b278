"""Outputs on a scaled board: ``output NAME = EXPR`` formed by a summer.

An output is an algebraic combination of the state (a bending moment formed
from attitude, rates and wind, say), not a state, so no integrator holds
it: one summer adds its scaled terms, the way a programmer of the period
formed a load or an error signal for the recorder.

For an output ``y = Σ cᵢ·Πfᵢ`` with maximum ``M`` (one machine unit), the
summer's output net carries ``s·y/M`` (``s = ±1``, the sign needing fewer
new inverters), and the input of term ``i`` is the net carrying
``-s·sign(cᵢ)·Π f̄ᵢ`` on the coefficient ``|cᵢ|·Π M(fᵢ)/M`` (a pot, on a gain-10
input above 1).  No time scale enters: a summer is instantaneous.  A
coefficient above 10 cannot be set: the output's maximum is then too small
for its terms, and the scaler says so.

:func:`output_terms` runs before the time base is patched (the function
generators an output needs must exist); :func:`patch_outputs` after the
integrator chains and before the inverters are placed.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis.maxima import nice_ceiling
from ..analysis.terms import expand_terms
from ..errors import ProblemError
from ..netlist.ir import Channel

__all__ = ["output_terms", "patch_outputs"]


def output_terms(problem, factor_names: set[str]) -> dict[str, dict]:
    """``{output: {(factor, ...): coefficient}}``: each output as a sum of products."""
    out = {}
    for name, o in problem.outputs.items():
        where = f"output {name}"
        try:
            out[name] = expand_terms(o.expr.tree, dict(problem.params), factor_names, where)
        except ProblemError as err:
            raise ProblemError(err.message, o.location) from None
    return out


def _needed_inverters(key, sigma: int, plan, inverters: set) -> tuple[list[int], tuple | None]:
    """Factor signs for a term that must carry ``sigma``, and the inverter it needs (or None)."""
    signs = [plan.state_sign.get(f, 1) for f in key]
    if not key or math.prod(signs) == sigma:
        return signs, None
    j = next((i for i, f in enumerate(key) if (f, -signs[i]) in inverters), 0)
    return signs, (key[j], -signs[j])


def patch_outputs(problem, terms: dict[str, dict], factors: dict, plan, builder, refs_needed: dict,
                  observed: dict, margin: float, warnings: list, coefficient_input, maxima: dict) -> list[Channel]:
    """One summer per output (see the module doc); returns the outputs' channels.

    ``factors``, ``plan``, ``builder``, ``refs_needed`` and ``coefficient_input``
    are the scaler's own; new inverters are added to ``plan.inverters`` (the
    scaler places them afterwards) and each output's maximum to ``maxima``.
    """
    from ..problem.names import display_name
    from .scaler import MAX_COEFFICIENT, term_source

    ind = problem.independent.name
    channels = []
    for name, o in problem.outputs.items():
        poly = terms[name]
        if not poly:
            raise ProblemError(f"output {name} is identically zero: nothing to patch", o.location)
        seen = observed.get(name)
        if o.max is None:
            m = nice_ceiling(seen * margin) if seen else 1.0
            warnings.append(f"maximum of output {name} estimated from a digital run: |{name}| reaches "
                            f"{(seen or 0.0):.4g}, times the margin {margin:g} gives {m:g}")
        else:
            m = float(o.max)
            if seen is not None and seen > m * (1 + 1e-9):
                warnings.append(f"the estimate run reaches |{name}| = {seen:.4g}, above its stated maximum {m:g}: "
                                "the board will overload")
        maxima[name] = m
        gains = {}
        for key, c in poly.items():
            g = abs(c) * math.prod(factors[f].maximum for f in key) / m
            shown = " ".join(display_name(f, ind) for f in key) or "1"
            if g > MAX_COEFFICIENT * (1 + 1e-12):
                raise ProblemError(
                    f"output {name}: the term {c:.6g} {shown} needs the coefficient {g:.4g} on its summer, above the "
                    f"{MAX_COEFFICIENT:g} a pot on a gain-10 input makes; give the output a larger max= "
                    f"(at least {m * g / MAX_COEFFICIENT:.4g})",
                    o.location,
                )
            gains[key] = (g, c, shown)

        def cost(s: int) -> int:
            trial = set(plan.inverters)
            for key, (_, c, _) in gains.items():
                _, need = _needed_inverters(key, -s * int(np.sign(c)), plan, trial)
                if need is not None:
                    trial.add(need)
            return len(trial) - len(plan.inverters)

        s = 1 if cost(1) <= cost(-1) else -1
        inputs = []
        for key, (g, c, shown) in gains.items():
            sigma = -s * int(np.sign(c))
            _, need = _needed_inverters(key, sigma, plan, plan.inverters)
            if need is not None:
                plan.inverters.add(need)
            source = term_source(key, sigma, plan, builder, factors, refs_needed)
            inputs.append(coefficient_input(source, g, f"{c:.6g} {shown} in output {name}"))
        net = name if s > 0 else f"-{name}"
        builder.add("A", "sum", net, inputs, (), f"{'-' if s < 0 else ''}{name}/{m:g}: the output {name} = "
                    f"{o.formula.text}")
        channels.append(Channel(name, net, s * m, o.unit.replace(" ", "")))
    return channels
