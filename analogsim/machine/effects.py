"""The real machine's imperfections, as switchable settings of a profile.

A :class:`NonIdeal` says which imperfections a machine has and how large
they are; ``None`` (or ``False``) switches one off.  With every one off the
machine computes exactly as the ``ideal`` profile does.  How each becomes
part of the board is the ``realize`` hook of the element kinds it affects
(:mod:`analogsim.elements`, run by :mod:`analogsim.compile.real`); the
equations, sources and assumptions are in ``docs/machine-profiles.md``.

This module is data only, so :mod:`analogsim.machine.profiles` can use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import ProfileError, did_you_mean

__all__ = ["EFFECTS", "RANGES", "REAC_NONIDEAL", "NonIdeal", "parse_nonideal"]


#: The sizes an imperfection may be given: the machine's physics spans far less, and within
#: these every coefficient the real machine's elements are built with stays a number
#: (a lag's 1/tau, a leak's 1/(R C), the loads and gains multiplied through a board).
RANGES = {
    "pot_loading": (1e-9, 1e3),
    "finite_gain": (1.0, 1e15),
    "bandwidth": (1e-6, 1e12),  # Hz
    "leakage": (1e-6, 1e15),  # s
    "absorption": (1e-12, 1.0),
    "absorption_tau": (1e-6, 1e15),  # s
    "drift": (1e-15, 1e6),  # machine units per second
    "servo_lag": (1e-6, 1e12),  # Hz
}


@dataclass(frozen=True)
class NonIdeal:
    """Which imperfections the machine has (``None``/``False``: that one is off).

    ``clipping``, ``dial`` and ``fgen_segments`` use the profile's own
    clip level, pot resolution and function-generator segment count.
    """

    clipping: bool = False  # amplifier outputs saturate at the profile's clip level
    dial: bool = False  # pot settings rounded to the profile's dial resolution
    pot_loading: float | None = None  # R_pot / R_in of a gain-1 amplifier input
    set_under_load: bool = False  # the operators' procedure: dial set so the loaded output reads k
    finite_gain: float | None = None  # open-loop DC gain A of every amplifier
    bandwidth: float | None = None  # amplifier unity-gain bandwidth, Hz (summers and inverters lag)
    leakage: float | None = None  # integrating-capacitor leakage time constant R_leak*C, s
    absorption: float | None = None  # dielectric absorption: C_a / C of the absorption branch
    absorption_tau: float = 10.0  # R_a*C_a of the absorption branch, s (used when absorption is on)
    drift: float | None = None  # integrator drift, machine units per second (OP and HOLD)
    servo_lag: float | None = None  # servo bandwidth, Hz (a lag on a multiplier's x, a resolver's angle)
    multiplier_error: float | None = None  # static gain error of a servo (0.005: +0.5 %) on the same path
    fgen_segments: bool = False  # tables re-fitted to the profile's segment count
    transport_pade: bool = False  # transport delays as their Padé networks (each delay's pade= order)

    def __post_init__(self):
        # a size the machine's elements could not be built with is refused here, however given
        for name, (low, high) in RANGES.items():
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and low <= value <= high):
                raise ProfileError(f"non-ideality {name}={value!r}: expected {low:g} to {high:g}{_unit(name)} (or off)")
        if self.multiplier_error is not None and not -1 < self.multiplier_error < 1:
            raise ProfileError(f"non-ideality multiplier_error={self.multiplier_error!r}: expected a fraction between -1 and 1")

    # -- switching ---------------------------------------------------------------------
    def active(self) -> list[str]:
        """The names of the imperfections that are on, in the order of :data:`EFFECTS`."""
        return [name for name in EFFECTS if _is_on(getattr(self, name))]

    @property
    def any(self) -> bool:
        return bool(self.active())

    def off(self) -> NonIdeal:
        """Every imperfection off (the procedures and branch constants kept)."""
        return replace(self, **{name: _OFF[name] for name in EFFECTS})

    def only(self, name: str) -> NonIdeal:
        """This one imperfection as set here, every other one off."""
        if name not in EFFECTS:
            raise ProfileError(f"unknown non-ideality {name!r}, expected one of: {', '.join(EFFECTS)}")
        return replace(self.off(), **{name: getattr(self, name)})

    def describe(self) -> str:
        """One line: what is on, with its size."""
        on = self.active()
        if not on:
            return "every non-ideality off"
        return ", ".join(EFFECTS[name].describe(self) for name in on)


@dataclass(frozen=True)
class Effect:
    """One imperfection: its field, what it is, its unit, and its REAC value."""

    name: str
    what: str
    unit: str = ""
    flag: bool = False  # on/off only (its size is the profile's)

    def describe(self, ni: NonIdeal) -> str:
        value = getattr(ni, self.name)
        if self.flag:
            text = self.what
        else:
            text = f"{self.what} {value:g}{(' ' + self.unit) if self.unit else ''}"
        if self.name == "pot_loading" and ni.set_under_load:
            text += " (pots set under load)"
        if self.name == "absorption":
            text += f" (tau {ni.absorption_tau:g} s)"
        return text


#: Every imperfection, in the order reports list them.
EFFECTS: dict[str, Effect] = {
    e.name: e
    for e in (
        Effect("clipping", "clipping at the profile's clip level", flag=True),
        Effect("dial", "pot dials rounded to the profile's resolution", flag=True),
        Effect("pot_loading", "pot loading R_pot/R_in ="),
        Effect("finite_gain", "finite amplifier gain A ="),
        Effect("bandwidth", "amplifier bandwidth", "Hz"),
        Effect("leakage", "capacitor leakage tau", "s"),
        Effect("absorption", "dielectric absorption C_a/C ="),
        Effect("drift", "integrator drift", "machine units/s"),
        Effect("servo_lag", "servo bandwidth (multipliers, resolvers)", "Hz"),
        Effect("multiplier_error", "servo static gain error (multipliers, resolvers)"),
        Effect("fgen_segments", "function tables re-fitted to the profile's segment count", flag=True),
        Effect("transport_pade", "transport delays as their Padé networks", flag=True),
    )
}

_OFF = {name: (False if e.flag else None) for name, e in EFFECTS.items()}


def _is_on(value) -> bool:
    return value is not None and value is not False


#: The REAC's imperfections (see docs/machine-profiles.md for each source or assumption).
REAC_NONIDEAL = NonIdeal(
    clipping=True,  # assumption: "a little beyond 100 V" (1.1, the profile's clip)
    dial=True,  # sourced: ten-turn dials set to 3-4 digits
    pot_loading=0.03,  # assumption: 30 kOhm pots into 1 MOhm gain-1 input resistors
    set_under_load=True,  # sourced: pots were set under load by reading their output
    finite_gain=2e4,  # assumption: keeps a gain-10 summer within the memo's 0.1 % per operation
    bandwidth=1e4,  # assumption: 10 kHz unity-gain bandwidth of a DC amplifier of the period
    leakage=1e5,  # assumption: R_leak*C of a good integrating capacitor
    absorption=5e-4,  # assumption: polystyrene-like dielectric
    absorption_tau=10.0,  # assumption
    drift=5e-5,  # assumption: 5 mV/s at the output of an integrator with RC = 1 s
    servo_lag=2.0,  # sourced range 0.5-4 Hz; 2 Hz taken
    multiplier_error=0.005,  # sourced "static error about 0.5 %", taken as a gain error
    fgen_segments=True,  # assumption: ten-segment diode function generators (the profile's 10)
    transport_pade=True,  # sourced practice: a delay was patched as a Padé network of amplifiers
)


def _unit(name: str) -> str:
    unit = EFFECTS[name].unit if name in EFFECTS else "s"  # (absorption_tau)
    return f" {unit}" if unit else ""


def parse_nonideal(items, base: NonIdeal | None, what: str = "--nonideal") -> NonIdeal:
    """Apply ``["finite_gain=1e4", "drift=off", "bandwidth=on", "off", ...]`` to ``base``.

    ``off`` (or ``all=off``) switches everything off, ``on`` (``all=on``)
    everything on at the REAC's values; ``NAME=on`` takes the REAC's value of
    one, ``NAME=off`` switches it off, ``NAME=NUMBER`` sets its size.
    ``set_under_load=on|off`` and ``absorption_tau=SECONDS`` set the procedure
    and the branch constant.  Anything else is a :class:`ProfileError`.
    """
    ni = base if base is not None else NonIdeal()
    known = [*EFFECTS, "set_under_load", "absorption_tau"]
    for item in items or ():
        name, sep, value = str(item).partition("=")
        name, value = name.strip(), value.strip().lower()
        if not sep:
            name, value = "all", name.lower()
        if name == "all":
            if value == "off":
                ni = ni.off()
            elif value == "on":
                ni = replace(REAC_NONIDEAL, set_under_load=ni.set_under_load, absorption_tau=ni.absorption_tau)
            else:
                raise ProfileError(f"{what} {item!r}: expected on or off for all non-idealities")
            continue
        if name not in known:
            raise ProfileError(f"{what} {item!r}: unknown non-ideality {name!r}{did_you_mean(name, known)}, "
                               f"expected one of: all, {', '.join(known)}")
        flag = name in ("set_under_load",) or (name in EFFECTS and EFFECTS[name].flag)
        if value in ("off", "no", "false", "0") and flag:
            ni = replace(ni, **{name: False})
        elif value in ("on", "yes", "true", "1") and flag:
            ni = replace(ni, **{name: True})
        elif flag:
            raise ProfileError(f"{what} {item!r}: {name} is on or off")
        elif value == "off":
            if name == "absorption_tau":
                raise ProfileError(f"{what} {item!r}: absorption_tau is a time constant; switch absorption off instead")
            ni = replace(ni, **{name: None})
        elif value == "on":
            ni = replace(ni, **{name: getattr(REAC_NONIDEAL, name)})
        else:
            try:
                number = float(value)
            except ValueError:
                raise ProfileError(f"{what} {item!r}: expected on, off or a number") from None
            if name == "multiplier_error":
                if not (math.isfinite(number) and -1 < number < 1):
                    raise ProfileError(f"{what} {item!r}: expected a fraction between -1 and 1 (0.005 is +0.5 %)")
            elif not (math.isfinite(number) and number > 0):
                raise ProfileError(f"{what} {item!r}: expected a positive number (or off)")
            elif not RANGES[name][0] <= number <= RANGES[name][1]:
                low, high = RANGES[name]
                raise ProfileError(f"{what} {item!r}: expected {name} from {low:g} to {high:g}{_unit(name)} (or off)")
            ni = replace(ni, **{name: number})
    return ni


def effect_fields() -> list[str]:
    """Every field of :class:`NonIdeal` (for documentation tests)."""
    return [f.name for f in fields(NonIdeal)]
