"""The emit context: what element hooks may ask for while code is generated.

Its public methods are those of :class:`analogsim.elements.base.EmitContext`;
the constants it collects are the compiler's, which builds the namespaces the
generated code runs in from them.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..check import SettingResolver
from ..elements import ELEMENTS
from ..elements.loops import implicit_loops
from ..elements.history import Histories
from ..elements.modes import ModeLock
from ..errors import BoardError, Location
from ..expr import parse_expr
from ..machine.profiles import Profile
from ..netlist.ir import Board, Element
from .members import Members

__all__ = ["EmitContext", "round_to_dial"]


def round_to_dial(k, resolution: float | None):
    """A pot setting (or an array of them) as the dial sets it: to its steps (None: exact)."""
    if resolution:
        k = np.round(np.asarray(k) / resolution) * resolution
    return float(k) if np.ndim(k) == 0 else k


class EmitContext:
    """What element emitters may ask for while code is generated (see
    :class:`analogsim.elements.base.EmitContext`), and what they leave: the
    constants the code names, in every variant the compiler builds."""

    def __init__(self, names: dict[str, str], resolver: SettingResolver, profile: Profile, board: Board, members: Members):
        self.names = names
        self.resolver = resolver
        self.profile = profile
        self.board = board
        self.members = members
        self.ensemble = members.ensemble
        self.constants: dict[str, object] = {}  # in every variant
        self.scalar_constants: dict[str, object] = {}  # faster twins for one state at a time
        self.batch_constants: dict[str, object] = {}  # one value per member, in the batch variants
        self.ensemble_constants: dict[str, object] = {}  # an ensemble's per-member twins
        self.segment_sources: list[Callable] = []
        self.lock: ModeLock | None = None  # made by the first switching element
        self.pasts: Histories | None = None  # made by the first transport delay
        self.made: dict[str, set[str]] = {}  # designator -> the constants its code names
        self.per_member: set[str] = set()  # designators whose code names a per-member constant
        # per-member constant -> (element, setting) it is the dial of (analogsim.compile.retune sets it anew)
        self.settings: dict[str, tuple[Element, str]] = {}
        self._setting: tuple[Element, str] | None = None  # the setting member_values last gave values of
        self._current: Element | None = None  # the element whose code is being written
        # (function, output net, the loop's other nets, the nets it reads from outside, residual)
        self.loops: list[tuple[str, str, frozenset, tuple[str, ...], str]] = []
        self._implicit: dict | None = None

    # -- what the hooks use
    def net(self, name: str) -> str:
        return self.names[name]

    def gained(self, inp) -> str:
        ref = self.net(inp.net)
        return ref if inp.gain == 1.0 else f"{self.literal(inp.gain, f'the gain of its input {inp.net}')}*{ref}"

    def literal(self, value, what: str = "a coefficient") -> str:
        """``value`` as a number of the generated code; one beyond floating point is
        refused, naming the element whose code it is and what it is."""
        number = float(value)
        if not math.isfinite(number):
            el = self._current
            who = f"{el.designator}: " if el is not None else ""
            raise BoardError(
                f"{who}{what} comes to {number} on this machine, beyond floating point: the gains, settings "
                "or imperfections that make it are too large or too small",
                el.location if el is not None else Location(self.board.path),
            )
        return repr(number)

    def number(self, el: Element, key: str) -> float:
        return self.resolver.number(el, key)

    def dial(self, k):
        return round_to_dial(k, self.profile.pot_resolution)

    def member_values(self, el: Element, key: str):
        """The setting's value for every member of a sweep, or None if it does not depend on one."""
        members = self.members
        if not members.swept:
            return None
        expr = parse_expr(el.param(key), el.location)
        if not expr.names & members.depends:
            return None
        # each member's params, those computed from the swept ones included, as a run of that member
        # gets them, evaluated once over all members (the evaluator takes arrays)
        self._setting = (el, key)
        return np.array(np.broadcast_to(expr.evaluate(members.params), (members.count,)), dtype=float)

    def constant(self, prefix: str, value, scalar=None, members=None) -> str:
        name = f"{prefix}{len(self.constants)}"
        self.constants[name] = value
        if scalar is not None:
            self.scalar_constants[name] = scalar
        if members is not None and self.ensemble:
            self.ensemble_constants[name] = members(self.ensemble)
        return name

    def member_constant(self, prefix: str, values) -> str:
        name = f"{prefix}{len(self.batch_constants)}"
        self.batch_constants[name] = values
        if self._setting is not None:  # the values of a setting (else a held net's)
            self.settings[name], self._setting = self._setting, None
        self.constants.setdefault(name, float(values[0]))
        return name

    def table(self, name: str):
        return self.board.table(name)

    def add_segment_source(self, times: Callable) -> None:
        self.segment_sources.append(times)

    def modes(self) -> ModeLock:
        if self.lock is None:
            self.lock = ModeLock()
            self.constants["_switch"] = self.lock.switch
            self.constants["_limit"] = self.lock.limit
        return self.lock

    def histories(self) -> Histories:
        if self.pasts is None:
            self.pasts = Histories()
            self.add_segment_source(self.pasts.corners)
        return self.pasts

    def loop(self, el: Element, residual: str) -> tuple[str, str]:
        if self._implicit is None:
            self._implicit = implicit_loops(self.board)
        _, nets = self._implicit[el.output]
        drivers = self.board.drivers()
        inside = nets | {el.output}
        read = {inp.net for d in (el, *(drivers[n] for n in nets)) for inp in d.inputs}
        order = {net: i for i, net in enumerate(self.names)}  # (the schedule's)
        outside = tuple(sorted((n for n in read if n not in inside), key=order.__getitem__))
        name = f"_loop{len(self.loops)}"
        self.loops.append((name, el.output, nets, outside, residual))
        return name, "".join(f"{self.net(n)}, " for n in outside).rstrip()

    # -- what the compiler uses
    def emit(self, el: Element) -> str:
        """The element's code, noting the constants it names and whether one is per member."""
        before = (set(self.constants), len(self.batch_constants), len(self.ensemble_constants))
        self._current = el
        try:
            expr = ELEMENTS[el.kind].emit(el, self)
        finally:
            self._current = self._setting = None
        self.made[el.designator] = set(self.constants) - before[0]
        if len(self.batch_constants) > before[1] or len(self.ensemble_constants) > before[2]:
            self.per_member.add(el.designator)
        return expr

    def held(self, el: Element, values) -> str:
        """The code of a net held at one value per member (member 0's in the one-state code)."""
        self.per_member.add(el.designator)
        return self.member_constant("_fz", values)

    def one_state(self) -> dict[str, object]:
        """The constants of the one-state code (member 0's, with the scalar twins)."""
        return {**self.constants, **self.scalar_constants}

    def batch(self, noise: bool = True) -> dict[str, object]:
        """The constants of the batch code: every member's (``noise=False``: member 0's noise records)."""
        return {**self.constants, **self.batch_constants, **(self.ensemble_constants if noise else {})}
