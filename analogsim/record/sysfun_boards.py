"""The system-function boards of the report's Figures 25 and 26, and how
``reproduce table1`` and ``reproduce fig30`` run them.

``patchboards/fig25_system_function_w0p1.board`` (equations (36)-(37) at
ω = 0.1 rad/km) and ``patchboards/fig26_system_function_w0p01.board``
(equations (36)-(37) at ω = 0.01 rad/km) are hand-wired from the report's
scaled equations -- (36) is the Hr equation and (37) the Hi equation, each
written for any ω, and each board sets both up at its own ω; their
time base runs 1 km of altitude per machine second from 2 km, and their
integrator ICs are board params in problem units (``Hr0``, ``Hi0``,
``dHr0``, ``dHi0``).

A **frozen run** holds the time base at one altitude (``freeze={"h": h/20}``)
and runs OP until the machine is at rest: every integrator's rate below
``1e-9`` machine units per second.  With the coefficients frozen the
set-up settles on the frozen system function (30) when ``a0, a1 > 0``; if it
does not settle (a diverging set-up, or one that is still moving after
``max_time`` machine seconds) the run stops and says so instead of hanging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import RunError
from ..netlist import load_board
from ..io.resources import patchboards_dir

__all__ = [
    "BOARD_FILES",
    "HM",
    "IC_PARAMS",
    "STEADY_TOL",
    "MAX_TIME",
    "CHUNK",
    "FrozenRun",
    "load_sysfun_board",
    "frozen_run",
    "clamp_ics",
    "channel_scale",
    "overload_dicts",
    "beyond_full_scale",
]

#: The board of each frequency (rad/km).
BOARD_FILES = {0.1: "fig25_system_function_w0p1.board", 0.01: "fig26_system_function_w0p01.board"}

#: Hm, the full scale of Hr and Hi (the report's maximum).
HM = 0.2

#: Board params holding the integrator ICs, in problem units, and the channel
#: whose scale converts each to machine units.
IC_PARAMS = {"Hr0": "Hr", "Hi0": "Hi", "dHr0": "dHr", "dHi0": "dHi"}

#: Steady state: every integrator rate below this (machine units per second).
STEADY_TOL = 1e-9
#: A frozen run that has not settled after this much machine time is abandoned.
#: The slowest usable altitude (9 km, a1 = 0.0099 per km) settles in about
#: 3,400 s at 1 km per second; this leaves a factor of 6.
MAX_TIME = 20000.0
#: OP is run in chunks of this many machine seconds between the rest checks.
CHUNK = 50.0
#: An integrator beyond this many machine units has diverged (the ideal
#: profile does not clip, so a diverging set-up would otherwise grow until
#: the numbers overflow).
BLOW_UP = 1e3


def load_sysfun_board(omega: float):
    """The Figure 25 (ω = 0.1) or Figure 26 (ω = 0.01) board."""
    try:
        name = BOARD_FILES[omega]
    except KeyError:
        raise RunError(f"no system-function board for omega = {omega:g} rad/km (there are {', '.join(map(str, BOARD_FILES))})") from None
    return load_board(patchboards_dir() / name)


def channel_scale(board, name: str) -> float:
    """Problem units per machine unit of the board's channel ``name``."""
    for ch in board.channels:
        if ch.name == name:
            return float(ch.scale)
    raise RunError(f"board {board.path} has no channel {name!r}")


def beyond_full_scale(overloads, level: float = 1.0) -> list:
    """The overloads whose peak is beyond ``level``.

    A net that sits exactly at one machine unit (a time base frozen at
    ``h/ = 1``, an IC set to the full reference) meets the overload event's
    root at once without ever exceeding full scale; it is not an overload.
    """
    return [o for o in overloads if abs(o.peak) > level]


def overload_dicts(overloads) -> list[dict]:
    """The overload log as short dicts: element, net, first time (machine s), signed peak (machine units)."""
    return [
        {"element": o.element, "net": o.net, "time_s": o.time, "peak": o.peak}
        for o in overloads
    ]


@dataclass
class FrozenRun:
    """The outcome of one frozen run.

    ``H`` is the settled value in problem units (None when the run did not
    settle); ``steady`` says whether it did; ``machine_time`` is how long OP
    lasted; ``message`` says why it stopped when it did not settle.
    """

    altitude_km: float
    H: complex | None
    steady: bool
    machine_time: float
    overloads: list = field(default_factory=list)
    message: str = ""


def frozen_run(
    board,
    altitude_km: float,
    profile: str | None = None,
    params: dict | None = None,
    tol: float = STEADY_TOL,
    max_time: float = MAX_TIME,
    chunk: float = CHUNK,
) -> FrozenRun:
    """Freeze the time base of ``board`` at ``altitude_km`` and run OP to rest.

    The integrators start from the board's ICs (its params, overridden by
    ``params``).  Returns the settled ``Hr + j Hi`` in problem units, or, if
    the machine is still moving after ``max_time`` seconds, diverges past
    :data:`BLOW_UP` machine units, or the solver fails, ``steady=False`` with
    the reason.  On a clipping profile a set-up that comes to rest with an
    amplifier saturated is not steady either: its rest is the clip, not (30).
    """
    h_scale = channel_scale(board, "h")
    machine = board.machine(profile=profile, params=params, freeze={"h": altitude_km / h_scale})
    compiled = machine.compiled
    message = ""
    steady = False
    try:
        while True:
            rate = float(np.max(np.abs(compiled.rhs(machine.t, machine.x)), initial=0.0))
            if rate < tol:
                steady = True
                break
            size = float(np.max(np.abs(machine.x), initial=0.0))
            if size > BLOW_UP or not math.isfinite(size):
                message = (
                    f"diverged: an integrator reached {size:.3g} machine units after {machine.t:g} s "
                    "(the frozen set-up is unstable)"
                )
                break
            if machine.t >= max_time:
                message = (
                    f"no steady state after {machine.t:g} s of machine time: the fastest integrator "
                    f"still moves at {rate:.3g} machine units per second"
                )
                break
            machine.op(chunk, samples=11)
    except RunError as err:
        message = f"the run failed: {err.message}"
    result = machine.result()
    clip = compiled.profile.clip
    if steady and clip is not None:
        values = compiled.net_values(machine.t, machine.x)
        stuck = [d for d, k in compiled.watched if abs(values[k]) >= clip - 1e-9]
        if stuck:
            steady = False
            message = f"came to rest with {', '.join(stuck)} saturated at the clip level: not the frozen system function"
    H = None
    if steady:
        final = result.final
        H = complex(final["Hr"] * channel_scale(board, "Hr"), final["Hi"] * channel_scale(board, "Hi"))
    overloads = beyond_full_scale(result.overloads, compiled.profile.overload)
    return FrozenRun(float(altitude_km), H, steady, float(machine.t), overloads, message)


def clamp_ics(board, ics: dict[str, float]) -> tuple[dict[str, float], list[str]]:
    """ICs (problem units) limited to what a pot from the reference can set.

    An integrator IC is a pot setting times the ±1 reference, so it cannot
    exceed one machine unit.  Returns the ICs with every one beyond that
    clamped to ±1 machine unit, and a sentence for each clamp.
    """
    out, notes = dict(ics), []
    for param, value in ics.items():
        scale = abs(channel_scale(board, IC_PARAMS[param]))
        machine = value / scale
        if abs(machine) > 1.0:
            clamped = math.copysign(scale, value)
            out[param] = clamped
            notes.append(
                f"{param} = {value:.6g} is {machine:+.4g} machine units, beyond the one machine unit a pot "
                f"from the reference can set: clamped to {clamped:+g} ({math.copysign(1.0, value):+g} machine unit)"
            )
    return out, notes
