"""What the importers share: a circuit under construction, turned into an
ordinary :class:`~analogsim.netlist.ir.Board`.

An importer adds elements with nets of its own naming; the builder supplies
what the emulated machine needs and the source does not spell out -- sign
changers (every gain here is positive, so a negative coefficient reads an
inverted net ``-x``), the reference buses ``+ref``/``-ref`` for constants, pots
and summers for coefficients -- and numbers the designators by the period's
letters (A amplifiers, P pots, M multipliers, R references, S resolvers: each kind's prefix).

The board is produced as patchboard text and read by the board parser, so an
imported board is checked by exactly the rules a written one is; every
statement remembers the line of the source it came from, and every location
(of an element, an input, a channel, a param) is moved back to that line of
the source file, so diagnostics name the DDA or JSON file, not the text made
from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ..elements import ELEMENTS
from ..errors import AnalogsimError, Diagnostic, DiagnosticsError, Location, ParseError
from ..machine.profiles import get_profile
from ..netlist.ir import Board
from ..netlist.parser import parse_board
from ..netlist.writer import format_number

__all__ = ["CircuitBuilder", "Statement", "fit_profile"]

@dataclass
class _Element:
    kind: str
    output: str
    inputs: list[tuple[str, float]]
    settings: list[tuple[str, str]]
    comment: str
    location: Location
    owner: tuple
    designator: str | None = None


@dataclass
class Statement:
    """A line of board text to emit (a header, a param, a channel), and where it came from."""

    text: str
    location: Location


@dataclass
class CircuitBuilder:
    """Elements under construction; :meth:`board` turns them into a Board."""

    path: str
    first_number: dict[str, int] = field(default_factory=dict)  # first free number per letter
    elements: list[_Element] = field(default_factory=list)
    driven: dict[str, _Element] = field(default_factory=dict)
    negations: dict[str, str] = field(default_factory=dict)
    buses: dict[int, str] = field(default_factory=dict)
    bus_names: dict[int, str] = field(default_factory=dict)  # sign -> net name to use for the bus
    bus_owner: dict[int, tuple] = field(default_factory=dict)
    renames: dict[str, str] = field(default_factory=dict)  # net -> name it is written under
    _seq: int = 0

    # -- elements ---------------------------------------------------------------------
    def add(self, kind: str, output: str, inputs=(), settings=(), comment="", location=None, owner=(), designator=None) -> str:
        """Add an element driving ``output`` (``inputs``: (net, positive gain) pairs)."""
        loc = location or Location(self.path)
        if output in self.driven:
            first = self.driven[output]
            raise ParseError(f"{output!r} is defined twice (first at line {first.location.line})", loc)
        self._seq += 1
        el = _Element(kind, output, [(n, float(g)) for n, g in inputs], list(settings), comment, loc, (*owner, self._seq), designator)
        self.elements.append(el)
        self.driven[output] = el
        return output

    def negated(self, net: str, location: Location, owner: tuple) -> str:
        """A net carrying ``-net``: the other reference bus, a sign changer already
        placed, or a new one (``-x`` for ``x``)."""
        for sign, bus in self.buses.items():
            if bus == net:
                return self.bus(-sign, location)
        if net in self.negations:
            return self.negations[net]
        name = self._fresh(net[1:] if net.startswith("-") and len(net) > 1 else f"-{net}")
        self.add("inv", name, [(net, 1.0)], (), "sign changer", location, owner)
        self.negations[net], self.negations[name] = name, net
        return name

    def bus(self, sign: int, location: Location | None = None) -> str:
        """The +1 or -1 reference bus (a ``ref`` element, placed when first used)."""
        sign = 1 if sign >= 0 else -1
        if sign not in self.buses:
            name = self.bus_names.get(sign) or ("+ref" if sign > 0 else "-ref")
            owner = self.bus_owner.get(sign, (-1,))
            self.add("ref", name, (), [("value", "+1" if sign > 0 else "-1")], "reference bus", location, owner)
            self.buses[sign] = name
        return self.buses[sign]

    def inputs(self, terms, scale: float, location: Location, owner: tuple) -> list[tuple[str, float]]:
        """Amplifier inputs whose weighted sum is ``scale * Σ c·net`` over ``terms``
        (net, c); a negative coefficient reads the inverted net.  Zero terms are dropped."""
        out = []
        for net, c in terms:
            g = c * scale
            if g > 0:
                out.append((net, g))
            elif g < 0:
                out.append((self.negated(net, location, owner), -g))
        return out

    def linear(self, terms, name: str, comment: str, location: Location, owner: tuple) -> str:
        """A net carrying ``Σ c·net`` (the implicit sum of coefficients), named ``name``
        unless it is a plain connection (one term with coefficient 1)."""
        terms = [(n, c) for n, c in terms if c != 0]
        if not terms:
            return self.add("pot", name, [(self.bus(1, location), 1.0)], [("k", "0")], comment or "nothing connected: 0", location, owner)
        if len(terms) == 1:
            net, c = terms[0]
            if c == 1:
                return net
            if c == -1:
                return self.add("inv", name, [(net, 1.0)], (), comment, location, owner)
            if 0 < c <= 1:
                return self.add("pot", name, [(net, 1.0)], [("k", format_number(c))], comment, location, owner)
        # a summer inverts: either it reads the inverted nets of the positive terms and
        # gives the sum, or it reads the negative ones and a sign changer follows.
        def new_inverters(sign):
            return sum(1 for n, c in terms if c * sign > 0 and n not in self.negations and n not in self.buses.values())

        if new_inverters(+1) <= new_inverters(-1) + 1:
            return self.add("sum", name, self.inputs(terms, -1.0, location, owner), (), comment, location, owner)
        inner = self.add("sum", self._fresh(f"-{name}"), self.inputs(terms, 1.0, location, owner), (), comment, location, owner)
        self.negations[inner] = name
        self.negations[name] = inner
        return self.add("inv", name, [(inner, 1.0)], (), "sign changer", location, owner)

    def constant(self, value: float, name: str | None, location: Location, owner: tuple) -> str:
        """A net carrying the constant ``value``: a pot on a reference bus (a summer
        beyond one machine unit); the bus itself for ±1 when no name is asked for."""
        sign = -1 if value < 0 else 1
        if name is None and abs(value) == 1:
            return self.bus(sign, location)
        name = name or self._fresh(f"const{len(self.elements) + 1}")
        if abs(value) <= 1:
            return self.add("pot", name, [(self.bus(sign, location), 1.0)], [("k", format_number(abs(value)))], "", location, owner)
        return self.add("sum", name, [(self.bus(-sign, location), abs(value))], (), "", location, owner)

    def _fresh(self, name: str) -> str:
        base, n = name, 1
        while name in self.driven or name in self.renames.values():
            n += 1
            name = f"{base}.{n}"
        return name

    # -- the board ----------------------------------------------------------------------
    def realize_gains(self, profile: str) -> None:
        """Coefficients as ``profile``'s machine sets them: an input gain it does not
        offer becomes a pot (k ≤ 1) in front of the smallest gain it offers above it
        (0.35 -> pot 0.35 on a gain-1 input, 3.5 -> pot 0.35 on a gain-10 input).
        Pots of the same net and setting are shared."""
        gains = get_profile(profile).gains
        if gains is None:
            return
        offered = sorted(gains)
        pots: dict[tuple[str, float], str] = {}
        for el in list(self.elements):
            if not ELEMENTS[el.kind].gains:
                continue
            for n, (net, g) in enumerate(el.inputs):
                if g in gains or g > offered[-1]:
                    continue  # offered, or beyond every gain (lint names it)
                big = next(G for G in offered if G >= g)
                k = g / big
                key = (net, k)
                if key not in pots:
                    pots[key] = self.add("pot", self._fresh(f"{net}.k"), [(net, 1.0)], [("k", format_number(k))],
                                         f"coefficient {format_number(g)} = {format_number(k)} x gain {format_number(big)}",
                                         el.location, el.owner[:-1])  # fmt: skip
                el.inputs[n] = (pots[key], big)

    def board(self, headers: list[Statement], params: list[Statement], channels: list[Statement], preamble: list[str] = (),
              profile: str | None = None) -> Board:  # fmt: skip
        """Number the designators, write the board text, read it back, and move every
        location to the source line it came from.  With ``profile``, coefficients are
        realized as that machine sets them (:meth:`realize_gains`)."""
        if profile:
            self.realize_gains(profile)
        elements = sorted(self.elements, key=lambda e: e.owner)
        self._number(elements)
        lines: list[str] = [f"# {p}" if p else "#" for p in preamble]
        where: dict[int, Location] = {}

        def emit(text: str, loc: Location) -> None:
            lines.append(text)
            where[len(lines)] = loc

        for st in [*headers, *params]:
            emit(st.text, st.location)
        if params:
            lines.append("")
        for el in elements:
            emit(self._element_line(el), el.location)
        if channels:
            lines.append("")
        for st in channels:
            emit(st.text, st.location)
        text = "\n".join(lines) + "\n"
        try:
            board = parse_board(text, self.path)
        except AnalogsimError as err:
            raise type(err)(err.message, where.get(err.location.line, Location(self.path))) from None
        return _relocate(board, where, Location(self.path))

    def _number(self, elements: list[_Element]) -> None:
        used = {el.designator for el in elements if el.designator}
        seen: set[str] = set()
        for el in elements:
            if el.designator and el.designator in seen:
                raise ParseError(f"designator {el.designator} is given to two elements", el.location)
            seen.add(el.designator)
        counters: dict[str, int] = {}
        for el in elements:
            if el.designator:
                continue
            letter = ELEMENTS[el.kind].prefix
            n = counters.get(letter, self.first_number.get(letter, 1))
            while f"{letter}{n}" in used:
                n += 1
            el.designator = f"{letter}{n}"
            used.add(el.designator)
            counters[letter] = n + 1

    def _element_line(self, el: _Element) -> str:
        name = self.renames.get
        words = [el.designator, el.kind, name(el.output, el.output)]
        words += [name(n, n) if g == 1.0 else f"{name(n, n)}*{format_number(g)}" for n, g in el.inputs]
        words += [f"{k}={name(v, v) if k == 'ic' and v in self.driven else v}" for k, v in el.settings]
        line = " ".join(words)
        return f"{line:<40} # {el.comment}" if el.comment else line


def _relocate(board: Board, where: dict[int, Location], default: Location) -> Board:
    """The board with every location moved from the generated text to the source."""

    def moved(loc: Location) -> Location:
        return where.get(loc.line, default)

    elements = tuple(
        replace(el, location=moved(el.location), inputs=tuple(replace(i, location=moved(el.location)) for i in el.inputs))
        for el in board.elements
    )
    return replace(
        board,
        elements=elements,
        channels=tuple(replace(ch, location=moved(ch.location)) for ch in board.channels),
        params=tuple(replace(p, location=moved(p.location)) for p in board.params),
        header_locations=tuple((k, moved(loc)) for k, loc in board.header_locations),
        comments=tuple(replace(c, location=default) for c in board.comments),
    )


def fit_profile(board: Board, profile: str) -> None:
    """Refuse a board that needs more elements of a family than ``profile`` offers,
    naming the family and its elements; the other findings are left to `lint`.

    Raises :class:`DiagnosticsError` with one error per family that does not fit.
    """
    prof = get_profile(profile)
    errors: list[Diagnostic] = []
    by_family: dict[str, list[str]] = {}
    for el in board.elements:
        by_family.setdefault(ELEMENTS[el.kind].family, []).append(el.designator)
    for family, designators in by_family.items():
        limit = prof.counts.get(family)
        if limit is not None and len(designators) > limit:
            shown = ", ".join(designators) if len(designators) <= 12 else ", ".join(designators[:12]) + ", …"
            errors.append(
                Diagnostic(
                    "error",
                    f"the circuit needs {len(designators)} {family} elements ({shown}); profile {prof.name} has {limit}",
                    Location(board.path),
                )
            )
    if errors:
        raise DiagnosticsError(errors)

