"""What every element family declares: its line in the grammar, its equation,
and how it becomes straight-line code in the compiled right-hand side."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable

__all__ = ["ParamSpec", "ElementRule", "Emit", "Symbol", "TimeClass", "weighted_sum", "linear_sum"]


class TimeClass(IntEnum):
    """How a net depends on machine time in OP, ordered so that ``max`` combines them."""

    CONST = 0  # constant
    AFFINE = 1  # a + b·t (a time base, and what linear elements make of it)
    OTHER = 2  # anything else


@dataclass(frozen=True)
class ParamSpec:
    """A ``key=value`` setting of an element."""

    name: str
    kind: str  # "expr" (number or formula of board params), "net-or-expr", "table", "name", "int"
    required: bool = False
    default: str | None = None
    doc: str = ""
    # a sweep may give each member its own value of this setting (a pot's dial through the
    # batch right-hand side, an integrator's IC through the members' initial state)
    per_member: bool = False
    # the setting is a potentiometer's dial: POT-SET sets it, the scaling table lists it,
    # the real machine loads and rounds it
    dial: bool = False


@dataclass(frozen=True)
class Symbol:
    """How a kind is drawn on a computer diagram: the period symbol's shape (one of
    the shapes :mod:`analogsim.diagram.symbols` knows; any other is drawn as a
    labelled box by the generic path) and the text written in it."""

    shape: str = "box"
    label: str = ""


#: ``emit(element, ctx) -> (lines, derivative-or-None)``; see :mod:`analogsim.compile`.
Emit = Callable


@dataclass(frozen=True)
class ElementRule:
    """One row of the element table of the patchboard grammar."""

    kind: str
    aliases: tuple[str, ...]
    prefix: str  # designator letter(s) of the period's diagrams
    family: str  # "amplifier", "pot", "multiplier", "function", "source"
    min_inputs: int
    max_inputs: int | None  # None: limited only by the profile
    gains: bool  # whether inputs carry input gains
    ports: tuple[str, ...] = ()  # names of fixed input ports (empty: in1, in2, ...)
    params: tuple[ParamSpec, ...] = ()
    equation: str = ""
    doc: str = ""
    integrates: bool = False  # its output is a state of the machine
    watched: bool = True  # an amplifier stands behind its output: overload lamp and clipping
    emit: Emit | None = field(default=None, compare=False, repr=False)
    # optional: findings on the settings, ``validate(el, resolver, profile) -> [(severity, message)]``
    validate: Callable | None = field(default=None, compare=False, repr=False)
    # optional: where the element switches, ``switching(el, resolver) -> [(((net, coef), ...), offset, what)]``;
    # the run stops the solver where a ``Σ coef·net + offset`` changes sign (see analogsim.runtime.switching)
    switching: Callable | None = field(default=None, compare=False, repr=False)
    # optional, for a linear element: ``linear(el, ctx) -> ([(input net, coefficient), ...], constant)``,
    # its output (an integrator's: its rate) as a linear form of its inputs (see analogsim.compile.fold)
    linear: Callable | None = field(default=None, compare=False, repr=False)
    # optional: how the output depends on machine time, ``timing(el, inputs) -> TimeClass`` given
    # the classes of its inputs in port order (None: it may vary any way, TimeClass.OTHER)
    timing: Callable | None = field(default=None, compare=False, repr=False)
    # optional: array operations of its code, ``ops(el) -> int`` (to weigh a folded right-hand side)
    ops: Callable | None = field(default=None, compare=False, repr=False)
    # optional: solver segment boundaries, ``corners(el, board) -> [(port index, breakpoints), ...]``:
    # where the input of that port crosses a breakpoint the output has a corner
    corners: Callable | None = field(default=None, compare=False, repr=False)
    # optional: the element on the real machine, ``realize(el, ctx) -> [Element, ...]``
    # (see analogsim.compile.real); None: the same on every profile ("ideal only")
    realize: Callable | None = field(default=None, compare=False, repr=False)
    # its symbol on a computer diagram
    symbol: Symbol = field(default=Symbol(), compare=False)
    # optional, for an element with a discrete state of its own (a relay with hysteresis):
    # ``memory(el, resolver) -> analogsim.elements.modes.Memory``; its code reads the state
    # the runtime keeps (``ModeLock.state``; see analogsim.runtime.switching)
    memory: Callable | None = field(default=None, compare=False, repr=False)

    def port(self, index: int) -> str:
        if self.ports:
            return self.ports[index] if index < len(self.ports) else f"in{index + 1}"
        return f"in{index + 1}"

    def param_spec(self, name: str) -> ParamSpec | None:
        for spec in self.params:
            if spec.name == name:
                return spec
        return None

    @property
    def inputs_text(self) -> str:
        if self.max_inputs == self.min_inputs:
            return str(self.min_inputs)
        if self.max_inputs is None:
            return f"{self.min_inputs} or more"
        return f"{self.min_inputs} to {self.max_inputs}"


def weighted_sum(el, ctx) -> str:
    """The code of ``Σ gᵢ·inᵢ`` over an amplifier's inputs ("0.0" with none)."""
    terms = [ctx.gained(inp) for inp in el.inputs]
    return " + ".join(terms) if terms else "0.0"


def linear_sum(el, ctx):
    """An inverting amplifier's output (an integrator's: its rate) as a linear form of its inputs."""
    return [(inp.net, -float(inp.gain)) for inp in el.inputs], 0.0
