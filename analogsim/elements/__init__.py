"""The element kinds, one module each, and their registry.

A kind is one module here (its :class:`~analogsim.elements.base.ElementRule`:
grammar row, equation, and every hook the pipeline needs of it) and one line
of :data:`ELEMENTS` below; nothing outside this package branches on a kind's
name.  ``docs/elements.md`` walks through adding one.
"""

from __future__ import annotations

from .base import ElementRule, ParamSpec, Symbol, TimeClass
from .comparator import COMPARATOR
from .deadzone import DEAD_ZONE
from .delay import DELAY
from .functions import FUNCTION_GENERATOR
from .highgain import HIGH_GAIN
from .integrator import INTEGRATOR
from .inverter import INVERTER
from .limiter import LIMITER
from .multipliers import MULTIPLIER
from .noise import NOISE
from .pots import POT
from .resolver import RESOLVER
from .sources import REFERENCE
from .summer import SUMMER
from .track_hold import TRACK_HOLD

__all__ = ["ALIASES", "ELEMENTS", "ElementRule", "ParamSpec", "Symbol", "TimeClass", "element_rule", "kinds_listed"]

#: kind -> rule: the registry, in the order the format doc lists the kinds.
ELEMENTS: dict[str, ElementRule] = {
    rule.kind: rule
    for rule in (
        INTEGRATOR,
        SUMMER,
        INVERTER,
        POT,
        MULTIPLIER,
        FUNCTION_GENERATOR,
        REFERENCE,
        LIMITER,
        COMPARATOR,
        NOISE,
        DEAD_ZONE,
        TRACK_HOLD,
        RESOLVER,
        HIGH_GAIN,
        DELAY,
    )
}

#: kind or alias -> rule (what the parser looks a kind word up in).
ALIASES = {alias: rule for rule in ELEMENTS.values() for alias in (rule.kind, *rule.aliases)}


def element_rule(kind: str) -> ElementRule | None:
    """The rule for a kind or one of its aliases (``integrator`` -> ``int``)."""
    return ALIASES.get(kind)


def kinds_listed() -> str:
    """The kinds with their aliases, for messages: ``int (integrator), sum (summer), ...``."""
    return ", ".join(f"{rule.kind} ({', '.join(rule.aliases)})" if rule.aliases else rule.kind for rule in ELEMENTS.values())
