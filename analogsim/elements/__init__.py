"""The element families, one module each, and the table of them the grammar uses."""

from __future__ import annotations

from .amplifiers import INTEGRATOR, INVERTER, SUMMER
from .base import ElementRule, ParamSpec, Symbol, TimeClass
from .functions import FUNCTION_GENERATOR
from .multipliers import MULTIPLIER
from .noise import NOISE
from .nonlinear import COMPARATOR, LIMITER
from .pots import POT
from .sources import REFERENCE

__all__ = ["ELEMENTS", "ElementRule", "ParamSpec", "Symbol", "TimeClass", "element_rule"]

#: kind -> rule; the element rows of the patchboard grammar.
ELEMENTS: dict[str, ElementRule] = {
    rule.kind: rule
    for rule in (INTEGRATOR, SUMMER, INVERTER, POT, MULTIPLIER, FUNCTION_GENERATOR, REFERENCE)
    + (LIMITER, COMPARATOR)  # switching elements (elements/nonlinear.py)
    + (NOISE,)  # noise generator (elements/noise.py)
}

_BY_ALIAS = {alias: rule for rule in ELEMENTS.values() for alias in (rule.kind, *rule.aliases)}


def element_rule(kind: str) -> ElementRule | None:
    """The rule for a kind or one of its aliases (``integrator`` -> ``int``)."""
    return _BY_ALIAS.get(kind)
