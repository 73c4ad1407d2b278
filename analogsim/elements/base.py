"""What every element family declares: its line in the grammar, its equation,
and how it becomes straight-line code in the compiled right-hand side."""

from __future__ import annotations

import string
from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING, Callable, Protocol, runtime_checkable

if TYPE_CHECKING:
    from .history import Histories
    from .modes import ModeLock

__all__ = [
    "EmitContext",
    "ParamSpec",
    "ElementRule",
    "Emit",
    "Symbol",
    "TimeClass",
    "weighted_sum",
    "linear_sum",
    "weighted_ops",
    "one_op",
    "same_as_inputs",
]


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
    labelled box by the generic path), the text written in it, and the settings
    written on or beside it (the shape decides where)."""

    shape: str = "box"
    label: str = ""
    # the settings as they read on the diagram: a template of the kind's params,
    # e.g. "IC {ic}" or "{lo} … {hi}"; a setting patched to a net is not written
    # (its wire shows it), and then neither is the rest of the template
    settings: str = ""
    # numbers written with their sign, "+" included (the reference buses)
    signed: bool = False
    # drawn in the column just before the element it feeds (pots, references)
    precedes: bool = False

    @property
    def shown(self) -> tuple[str, ...]:
        """The names of the params its settings template writes, in order."""
        return tuple(name for _, name, _, _ in string.Formatter().parse(self.settings) if name)


@runtime_checkable
class EmitContext(Protocol):
    """What an element's ``emit`` and ``linear`` hooks may ask of the compiler.

    The generated code names nets and constants only by synthetic names; a hook
    gets them here and returns the code of its element's output (an
    integrator's: its derivative) as one expression.
    """

    def net(self, name: str) -> str:
        """The code that reads net ``name``."""

    def gained(self, inp) -> str:
        """The code of an input times its gain (the net alone for gain 1)."""

    def number(self, el, key: str) -> float:
        """The setting ``key`` of ``el`` as a number (its default if unset)."""

    def literal(self, value, what: str = "a coefficient") -> str:
        """The code of the number ``value``; one beyond floating point is refused
        (a :class:`~analogsim.errors.BoardError` naming the element and ``what``)."""

    def dial(self, k):
        """``k`` rounded to the profile's pot resolution (a float, or an array of them)."""

    def member_values(self, el, key: str):
        """The setting's value for each member of a sweep, or None if it is the same for all."""

    def constant(self, prefix: str, value, scalar=None, members=None) -> str:
        """A name for ``value`` in the generated code; ``scalar``: a faster twin for one
        state at a time; ``members(m)``: its variant for an ensemble of ``m`` members."""

    def member_constant(self, prefix: str, values) -> str:
        """A name for one value per member (member 0's in the one-state code)."""

    def table(self, name: str):
        """The board's table ``name``."""

    def add_segment_source(self, times: Callable) -> None:
        """More solver segment boundaries: ``times(t0, t1)`` gives those in ``(t0, t1)``."""

    def modes(self) -> "ModeLock":
        """The board's switch positions (one lock per compile, which the runtime locks);
        the generated code reaches it through ``_switch`` and ``_limit``."""

    def histories(self) -> "Histories":
        """The pasts of the board's transport delays (one store per compile, which the
        runtime records a single run into; a sweep or an ensemble of the board is refused)."""

    def loop(self, el, residual: str) -> tuple[str, str]:
        """For an element whose output closes an algebraic loop (``ElementRule.implicit``):
        ``(function, arguments)``, the name of a generated function ``function(z, *args)``
        that computes the loop's nets from the output ``z`` and returns ``residual`` (code
        of those nets and the element's other inputs), and the code of the arguments it
        takes besides ``z`` (the nets the loop reads from outside it), a tuple's items."""


#: ``emit(element, ctx) -> code`` (the element an :class:`analogsim.netlist.ir.Element`);
#: see :mod:`analogsim.compile`.
Emit = Callable[[object, EmitContext], str]


@dataclass(frozen=True)
class ElementRule:
    """One row of the element table of the patchboard grammar.

    A kind without ``realize`` is ideal only: the real machine
    (:mod:`analogsim.compile.real`) passes it through unchanged, with no
    imperfection of its own.
    """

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
    # its output takes the value that zeroes a function of its inputs (a high-gain amplifier):
    # the algebraic loop it closes through other elements is solved, not refused
    # (analogsim.check.implicit_loops), its code a root finder over ``EmitContext.loop``
    implicit: bool = False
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
    # optional: array operations of its code, ``ops(el) -> int`` (to weigh a folded right-hand side;
    # None: one operation, none for an integrator, whose code is its derivative's)
    ops: Callable | None = field(default=None, compare=False, repr=False)
    # optional: solver segment boundaries, ``corners(el, board) -> [(port index, breakpoints), ...]``:
    # where the input of that port crosses a breakpoint the output has a corner
    corners: Callable | None = field(default=None, compare=False, repr=False)
    # optional: the element on the real machine, ``realize(el, ctx) -> [Element, ...]``: the
    # elements that stand for it with the profile's imperfections built in, ``ctx`` an
    # analogsim.compile.real.RealizeContext; None: "ideal only", the element is passed through
    # unchanged on every profile
    realize: Callable | None = field(default=None, compare=False, repr=False)
    # its symbol on a computer diagram
    symbol: Symbol = field(default=Symbol(), compare=False)
    # optional, for an element with a discrete state of its own (a relay with hysteresis):
    # ``memory(el, resolver) -> analogsim.elements.modes.Memory``; its code reads the state
    # the runtime keeps (``ModeLock.state``; see analogsim.runtime.switching)
    memory: Callable | None = field(default=None, compare=False, repr=False)
    # optional, for an element that holds a record of its own while a run goes on (a noise
    # generator): ``footprint(el, resolver, until, rows) -> bytes`` over ``until`` machine
    # seconds for ``rows`` realizations side by side (an ensemble's members), for the memory
    # estimate of a sweep or an ensemble (analogsim.runtime.footprint)
    footprint: Callable | None = field(default=None, compare=False, repr=False)
    # optional, for an element with ``corners``: ``extremes(el, board, ranges) -> (low, high)``, the
    # least and the greatest output while each input with corners stays within its range (``ranges``:
    # one ``(lo, hi)`` pair of arrays per port the ``corners`` hook names, in its order); the overload
    # lamps bound the output over a solver step with it (analogsim.runtime.peaks).  None: the output
    # is taken to be unbounded over a step in which an input passes a breakpoint
    extremes: Callable | None = field(default=None, compare=False, repr=False)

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
    def dial_param(self) -> str | None:
        """The name of the setting that is a dial (``ParamSpec.dial``); None: it has none."""
        return next((spec.name for spec in self.params if spec.dial), None)

    @property
    def inputs_text(self) -> str:
        if self.max_inputs == self.min_inputs:
            return str(self.min_inputs)
        if self.max_inputs is None:
            return f"{self.min_inputs} or more"
        return f"{self.min_inputs} to {self.max_inputs}"


def weighted_sum(el, ctx: EmitContext) -> str:
    """The code of ``Σ gᵢ·inᵢ`` over an amplifier's inputs ("0.0" with none)."""
    terms = [ctx.gained(inp) for inp in el.inputs]
    return " + ".join(terms) if terms else "0.0"


def linear_sum(el, ctx: EmitContext):
    """An inverting amplifier's output (an integrator's: its rate) as a linear form of its inputs."""
    return [(inp.net, -float(inp.gain)) for inp in el.inputs], 0.0


def weighted_ops(el) -> int:
    """Array operations of ``-(Σ gᵢ·inᵢ)``: an addition per input after the first, a
    product per gain other than 1, the sign change."""
    return max(len(el.inputs) - 1, 0) + sum(1 for inp in el.inputs if inp.gain != 1.0) + 1


def one_op(el) -> int:
    """One array operation: a product, a sign change, a call."""
    return 1


def same_as_inputs(el, inputs) -> TimeClass:
    """The time class of a linear element's output: the widest of its inputs'."""
    return max(inputs, default=TimeClass.CONST)
