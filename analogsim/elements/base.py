"""What every element family declares: its line in the grammar, its equation,
and how it becomes straight-line code in the compiled right-hand side."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

__all__ = ["ParamSpec", "ElementRule", "Emit"]


@dataclass(frozen=True)
class ParamSpec:
    """A ``key=value`` setting of an element."""

    name: str
    kind: str  # "expr" (number or formula of board params), "net-or-expr", "table", "name", "int"
    required: bool = False
    default: str | None = None
    doc: str = ""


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
