"""The immutable representation of a patchboard.

Every statement remembers where it came from (:class:`~analogsim.errors.Location`),
but locations take no part in equality, so a board that is written out and
read back compares equal to the original.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator

from ..errors import Location
from ..expr import Expr

__all__ = [
    "Input",
    "Element",
    "Channel",
    "Table",
    "Param",
    "TimeBase",
    "Comment",
    "Include",
    "Board",
]

_NOWHERE = Location()


@dataclass(frozen=True)
class Input:
    """One patch cord into an element: the net it comes from and its input gain."""

    net: str
    gain: float = 1.0
    location: Location = field(default=_NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class Element:
    """One computing element: designator, kind, output net, inputs, settings."""

    designator: str
    kind: str
    output: str
    inputs: tuple[Input, ...] = ()
    params: tuple[tuple[str, str], ...] = ()  # (name, text as written), in order
    comment: str = ""
    location: Location = field(default=_NOWHERE, compare=False, repr=False)

    def param(self, name: str, default: str | None = None) -> str | None:
        for key, value in self.params:
            if key == name:
                return value
        return default


@dataclass(frozen=True)
class Channel:
    """A recorder channel: a net, and how many problem units one machine unit stands for."""

    name: str
    net: str
    scale: float = 1.0
    unit: str = ""
    var: str = ""  # the problem variable it shows; empty: same as name
    comment: str = ""
    location: Location = field(default=_NOWHERE, compare=False, repr=False)

    @property
    def variable(self) -> str:
        return self.var or self.name


@dataclass(frozen=True)
class Table:
    """A function-generator table in machine units: breakpoints ``x`` and values ``y``."""

    name: str
    x: tuple[float, ...]
    y: tuple[float, ...]
    source: tuple[tuple[str, str], ...] = ()  # file=..., x=..., y=..., xscale=..., yscale=...
    comment: str = ""
    location: Location = field(default=_NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class Param:
    """A board parameter, settable from the command line (``--set NAME=VALUE``)."""

    name: str
    expr: Expr
    comment: str = ""
    location: Location = field(default=_NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class TimeBase:
    """How machine seconds map onto the problem's independent variable:
    ``t_problem = start + per_second * t_machine``."""

    unit: str = "s"
    per_second: float = 1.0
    start: float = 0.0
    location: Location = field(default=_NOWHERE, compare=False, repr=False)

    def to_problem(self, t_machine):
        return self.start + self.per_second * t_machine


@dataclass(frozen=True)
class Comment:
    """A whole-line comment, kept so that a written board keeps its notes."""

    text: str
    location: Location = field(default=_NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class Include:
    """An ``include`` statement, as written: a block (another board) placed on this
    board under ``prefix``.  Its elements, params and tables are flattened into the
    board when it is read; the statement itself is what the writer writes back."""

    prefix: str
    path: str
    bindings: tuple[tuple[str, str], ...] = ()  # (block net or param, text as written), in order
    comment: str = ""
    location: Location = field(default=_NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class Board:
    """A whole patchboard, as read.  Methods run the pipeline on it."""

    path: str | None = field(default=None, compare=False)
    title: str = ""
    profile: str = "ideal"
    operate: Expr | None = None
    time: TimeBase = TimeBase()
    problem: str = ""  # problem file the board implements, relative to the board
    params: tuple[Param, ...] = ()
    tables: tuple[Table, ...] = ()
    elements: tuple[Element, ...] = ()
    channels: tuple[Channel, ...] = ()
    includes: tuple[Include, ...] = ()  # blocks placed with `include` (already flattened into the above)
    comments: tuple[Comment, ...] = field(default=(), compare=False)
    order: tuple[tuple[str, int], ...] = field(default=(), compare=False, repr=False)
    header_locations: tuple[tuple[str, Location], ...] = field(default=(), compare=False, repr=False)
    header_comments: tuple[tuple[str, str], ...] = field(default=(), compare=False, repr=False)

    # -- lookups -------------------------------------------------------------------
    def element(self, designator: str) -> Element:
        for el in self.elements:
            if el.designator == designator:
                return el
        raise KeyError(designator)

    def table(self, name: str) -> Table:
        for tb in self.tables:
            if tb.name == name:
                return tb
        raise KeyError(name)

    def header_location(self, keyword: str) -> Location:
        for key, loc in self.header_locations:
            if key == keyword:
                return loc
        return Location(self.path)

    def drivers(self) -> dict[str, Element]:
        """Net name -> the element whose output it is (first one, if doubly driven)."""
        out: dict[str, Element] = {}
        for el in self.elements:
            out.setdefault(el.output, el)
        return out

    def nets(self) -> Iterator[str]:
        seen = set()
        for el in self.elements:
            for name in (el.output, *(i.net for i in el.inputs)):
                if name not in seen:
                    seen.add(name)
                    yield name

    def with_elements(self, elements) -> "Board":
        return replace(self, elements=tuple(elements))

    # -- the pipeline --------------------------------------------------------------
    # The steps above the board (check, compile, run) are bound by the package when it is
    # imported (analogsim/__init__.py), so that this representation imports none of them.
    def lint(self, profile: str | None = None):
        """All diagnostics of the check passes (a list; empty when clean)."""
        return _step("lint")(self, profile=profile)

    def compile(self, profile: str | None = None, params=None, freeze=None):
        return _step("compile")(self, profile=profile, params=params, freeze=freeze)

    def machine(self, profile: str | None = None, params=None, freeze=None, **solver):
        """A machine patched with this board, in IC mode, ready for OP/HOLD."""
        return _step("machine")(self.compile(profile, params, freeze), **solver)

    def run(self, until=None, profile: str | None = None, params=None, freeze=None, **solver):
        """IC, then OP for ``until`` machine seconds (default: the board's operate time)."""
        return _step("run")(self, until=until, profile=profile, params=params, freeze=freeze, **solver)

    def sweep(self, param: str, values, until=None, profile: str | None = None, params=None, **solver):
        """Run once per value of ``param``, all members in one batched solve (see :mod:`analogsim.runtime.sweep`)."""
        return _step("sweep")(self, param, values, until=until, profile=profile, params=params, **solver)

    def ensemble(self, members: int, until=None, t_eval=None, profile: str | None = None, params=None, **solver):
        """``members`` runs with independent noise records, in one batched solve (see :mod:`analogsim.runtime.ensemble`)."""
        return _step("ensemble")(self, members, until=until, t_eval=t_eval, profile=profile, params=params, **solver)

    def write(self) -> str:
        from .writer import write_board

        return write_board(self)

    # -- what a notebook shows: the computer diagram, else the board's text (never an error)
    def _repr_svg_(self) -> str | None:
        draw = _PIPELINE.get("svg")
        return draw(self) if draw is not None else None

    def _repr_pretty_(self, p, cycle: bool) -> None:
        try:
            text = self.write()
        except Exception:  # noqa: BLE001  (display never raises)
            text = f"Board({self.path or self.title or 'unnamed'})"
        p.text(text.rstrip("\n"))


#: name -> callable: the pipeline's steps, bound by :func:`bind_pipeline`.
_PIPELINE: dict = {}


def bind_pipeline(**steps) -> None:
    """Give :class:`Board`'s convenience methods the steps they call (``lint``,
    ``compile``, ``machine``, ``run``, ``sweep``, ``ensemble``)."""
    _PIPELINE.update(steps)


def _step(name: str):
    return _PIPELINE[name]
