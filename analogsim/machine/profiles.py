"""Machine profiles: what a machine offers and how it misbehaves at its limits.

Every number here is either sourced (see docs/machine-profiles.md, which
cites the REAC literature) or marked as an assumption there.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..errors import Location, ProfileError, did_you_mean
from .effects import REAC_NONIDEAL, NonIdeal

__all__ = ["Profile", "PROFILES", "get_profile", "OVERLOAD_LEVEL"]

#: |output| above one machine unit (100 V) lights the overload lamp (sourced).
OVERLOAD_LEVEL = 1.0


@dataclass(frozen=True)
class Profile:
    """The capabilities of one machine.

    ``counts`` limits elements by family (None: unlimited); ``gains`` is the set
    of available input gains (None: any positive gain); ``clip`` is the level at
    which amplifier outputs saturate (None: no clipping, but overloads are still
    reported); ``pot_resolution`` is the smallest step of a pot dial (None: exact).
    """

    name: str
    description: str
    counts: dict[str, int | None] = field(default_factory=dict)
    gains: frozenset[float] | None = None
    max_amplifier_inputs: int | None = None
    pot_resolution: float | None = None
    clip: float | None = None
    fgen_max_segments: int | None = None
    overload: float = OVERLOAD_LEVEL
    # the real machine's imperfections (analogsim.machine.effects); None: the
    # machine's limits only (clip and pot_resolution as above), no other error
    nonideal: NonIdeal | None = None

    def with_(self, **changes) -> "Profile":
        return replace(self, **changes)

    def with_nonideal(self, **changes) -> "Profile":
        """This profile with some imperfections changed (``finite_gain=None`` switches one off)."""
        return replace(self, nonideal=replace(self.nonideal or NonIdeal(), **changes))


IDEAL = Profile(
    name="ideal",
    description="ideal elements: exact gains (any positive value), exact pots, no clipping",
)

REAC = Profile(
    name="reac",
    description="a REAC installation: gains 1 and 10, 4-digit pots, clipping at 110 V, and its imperfections",
    # assumption: the complement of a large REAC installation (several consoles
    # were combined for big problems); the literature gives no single figure
    counts={"amplifier": 60, "pot": 90, "multiplier": 12, "function": 8, "source": 2},
    gains=frozenset({1.0, 10.0}),  # inference from period practice (reac.md)
    max_amplifier_inputs=6,  # assumption
    pot_resolution=1e-4,  # ten-turn dial read to 4 digits (sourced: 3-4 digits)
    clip=1.1,  # assumption: "a little beyond 100 V"
    fgen_max_segments=10,  # assumption: a ten-segment diode function generator
    nonideal=REAC_NONIDEAL,  # the imperfections of the real machine (docs/machine-profiles.md)
)

PROFILES: dict[str, Profile] = {p.name: p for p in (IDEAL, REAC)}


def get_profile(name: str, location: Location | None = None) -> Profile:
    """The profile called ``name``; an unknown name is a :class:`ProfileError`."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ProfileError(
            f"unknown machine profile {name!r}{did_you_mean(name, PROFILES)}, expected one of: {', '.join(PROFILES)}", location
        ) from None
