"""Setting a compiled board's pots and params anew without compiling it again.

A sweep's compile (``compile_board(..., sweep=...)``) names every setting that
depends on a swept param as a per-member constant: an array that every batch
namespace shares, with member 0's value in the one-state code.  Setting those
constants in place, the ICs and the time bases' rates anew is what turning a
dial does on the machine: the patching stays, only the settings move.  The
control panel (:mod:`analogsim.runtime.panel`) turns its knobs this way.
"""

from __future__ import annotations

from dataclasses import replace

from ..check import SettingResolver, resolve_params
from ..errors import AnalogsimError
from .board import CompiledBoard
from .context import round_to_dial
from .timing import timing_of

__all__ = ["retune"]


def retune(compiled: CompiledBoard, params: dict) -> CompiledBoard:
    """``compiled`` with every board param as ``params`` give them (the board's own for
    those not given): its dials set anew in place, its ICs and timing worked out again.

    Only the one-state code (a single machine's run) follows: the returned board has no
    batch functions.  ``compiled`` must be a sweep's compile of the params that change
    (its ``knobs``); the old record shares the namespaces and so changes too."""
    knobs = compiled.knobs
    if knobs is None:
        raise AnalogsimError("this compiled board has no settings to set anew: compile it with sweep= of its params")
    board = compiled.board
    values = resolve_params(board, params)
    drivers = board.drivers()
    resolver = SettingResolver(board, values, set(drivers))
    resolution = compiled.profile.pot_resolution
    for name, (el, key) in knobs.settings.items():
        k = round_to_dial(resolver.number(el, key), resolution)  # as a fresh compile sets the dial
        knobs.arrays[name][...] = k
        knobs.one_state[name] = k
    states = compiled.layout.states
    ic_numbers = {i: resolver.net_or_number(states[i], "ic")[1] for i in compiled.layout.ic_numbers}
    layout = replace(compiled.layout, ic_numbers=ic_numbers)
    x0 = layout.initial_state(compiled.functions.nets_point)
    timing = timing_of(board, layout, drivers, compiled.freeze, compiled.functions.rhs, x0, compiled.timing.sources)
    return replace(compiled, params=values, layout=layout, timing=timing, batch=None)
