"""The check passes: a board's wiring as a graph (networkx), and its settings
against a machine profile.

Every pass appends :class:`~analogsim.errors.Diagnostic` objects; they are
reported together, errors and warnings, each with file, line and column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx

from ..elements import ELEMENTS
from ..elements.loops import implicit_loops, signal_graph, torn_graph
from ..errors import AnalogsimError, Diagnostic, Location, did_you_mean
from ..expr import parse_expr
from ..machine.profiles import Profile, get_profile
from ..netlist.ir import Board, Element

__all__ = ["check_board", "resolve_params", "algebraic_graph", "implicit_loops", "SettingResolver", "errors_of"]


def errors_of(diags: list[Diagnostic]) -> list[Diagnostic]:
    return [d for d in diags if d.severity == "error"]


def resolve_params(board: Board, overrides: dict[str, float] | None = None) -> dict[str, float]:
    """Board params in order, each formula seeing the ones before; ``overrides`` win.

    Raises :class:`AnalogsimError` for an unknown override or a bad formula.
    """
    overrides = dict(overrides or {})
    known = {p.name for p in board.params}
    for name in overrides:
        if name not in known:
            raise AnalogsimError(
                f"--set {name}: the board has no param {name!r}{did_you_mean(name, known)} (params: {', '.join(sorted(known)) or 'none'})",
                Location(board.path),
            )
    values: dict[str, float] = {}
    for p in board.params:
        if p.name in overrides:
            v = float(overrides[p.name])
            if not math.isfinite(v):
                raise AnalogsimError(f"--set {p.name}={v}: expected a finite number", p.location)
            values[p.name] = v
        else:
            values[p.name] = p.expr.value(values)
    return values


@dataclass
class SettingResolver:
    """Turns the text of element settings into numbers or net references."""

    board: Board
    params: dict[str, float]
    nets: set[str]

    def number(self, el: Element, key: str) -> float:
        spec = ELEMENTS[el.kind].param_spec(key)
        text = el.param(key, spec.default if spec else None)
        if text is None:
            raise KeyError(key)
        return parse_expr(text, self.location(el, key)).value(self.params)

    def net_or_number(self, el: Element, key: str) -> tuple[str | None, float | None]:
        spec = ELEMENTS[el.kind].param_spec(key)
        text = el.param(key, spec.default if spec else None)
        if text in self.nets:
            return text, None
        return None, parse_expr(text, self.location(el, key)).value(self.params)

    @staticmethod
    def location(el: Element, key: str) -> Location:
        return el.location


def algebraic_graph(board: Board) -> nx.MultiDiGraph:
    """Nets as nodes; an edge in -> out for every input of every element that
    does not integrate, each loop an implicit element closes torn at its output
    (:func:`analogsim.elements.loops.torn_graph`): a loop left in this graph is an
    algebraic loop."""
    return torn_graph(board)


def _tables_of(el: Element) -> list[str]:
    """The tables an element's settings name (settings of kind ``table``)."""
    return [el.param(spec.name) for spec in ELEMENTS[el.kind].params if spec.kind == "table"]


class _Checker:
    def __init__(self, board: Board, profile_name: str | None, params: dict[str, float] | None):
        self.board = board
        self.diags: list[Diagnostic] = []
        self.profile_name = profile_name or board.profile
        self.overrides = params
        self.here = Location(board.path)

    def error(self, message: str, location: Location | None) -> None:
        self.diags.append(Diagnostic("error", message, location or self.here))

    def warning(self, message: str, location: Location | None) -> None:
        self.diags.append(Diagnostic("warning", message, location or self.here))

    def run(self) -> list[Diagnostic]:
        profile = self.profile()
        params = self.params()
        drivers = self.drivers()
        self.inputs(drivers)
        self.readers(drivers)
        self.channels(drivers)
        self.loops()
        self.implicit()
        if params is not None:
            resolver = SettingResolver(self.board, params, set(drivers))
            self.settings(resolver, profile)
        if profile is not None:
            self.limits(profile)
        return sorted(self.diags, key=lambda d: (d.location.line or 0, d.location.col or 0))

    # -- passes -----------------------------------------------------------------------------
    def profile(self) -> Profile | None:
        if isinstance(self.profile_name, Profile):  # a profile object, as compile_board takes
            return self.profile_name
        try:
            return get_profile(self.profile_name, self.board.header_location("profile"))
        except AnalogsimError as err:
            self.error(err.message, err.location)
            return None

    def params(self) -> dict[str, float] | None:
        try:
            return resolve_params(self.board, self.overrides)
        except AnalogsimError as err:
            self.error(err.message, err.location)
            return None

    def drivers(self) -> dict[str, Element]:
        drivers: dict[str, Element] = {}
        for el in self.board.elements:
            first = drivers.get(el.output)
            if first is not None:
                self.error(
                    f"net {el.output!r} is driven by two outputs: {first.designator} (line "
                    f"{first.location.line}) and {el.designator}; expected one driver per net",
                    el.location,
                )
                continue
            drivers[el.output] = el
            rule = ELEMENTS[el.kind]
            if not el.designator.rsplit(".", 1)[-1].upper().startswith(rule.prefix):  # X1.A1: a block's A1
                self.warning(
                    f"{el.designator} is a {rule.kind}; the period's diagrams letter "
                    f"{rule.family}s {rule.prefix}…",
                    el.location,
                )
        return drivers

    def inputs(self, drivers: dict[str, Element]) -> None:
        for el in self.board.elements:
            rule = ELEMENTS[el.kind]
            for i, inp in enumerate(el.inputs):
                if inp.net not in drivers:
                    self.error(
                        f"{el.designator}.{rule.port(i)} reads net {inp.net!r}, which no element drives{did_you_mean(inp.net, drivers)}",
                        inp.location,
                    )
            for name in _tables_of(el):
                if name not in {t.name for t in self.board.tables}:
                    known = ", ".join(t.name for t in self.board.tables) or "none"
                    self.error(f"{el.designator} uses table {name!r}, which the board does not define (tables: {known})", el.location)

    def readers(self, drivers: dict[str, Element]) -> None:
        read = {inp.net for el in self.board.elements for inp in el.inputs}
        read |= {ch.net for ch in self.board.channels}
        read |= {el.param("ic") for el in self.board.elements if el.param("ic") in drivers}
        for net, el in drivers.items():
            if net not in read:
                self.warning(f"output {net!r} of {el.designator} is read by nothing (no input, IC or channel)", el.location)
        used = {name for el in self.board.elements for name in _tables_of(el)}
        for tb in self.board.tables:
            if tb.name not in used:
                self.warning(f"table {tb.name!r} is used by no function generator", tb.location)

    def channels(self, drivers: dict[str, Element]) -> None:
        for ch in self.board.channels:
            if ch.net not in drivers:
                self.error(f"channel {ch.name!r} records net {ch.net!r}, which no element drives{did_you_mean(ch.net, drivers)}",
                           ch.location)

    def loops(self) -> None:
        graph = algebraic_graph(self.board)
        for component in nx.strongly_connected_components(graph):
            sub = graph.subgraph(component)
            if len(component) == 1 and not sub.number_of_edges():
                continue
            cycle = nx.find_cycle(sub)
            steps = [f"{graph.edges[u, v, k]['element']}.{graph.edges[u, v, k]['port']} <- {u!r}" for u, v, k in cycle]
            first = self.board.drivers()[cycle[0][1]]
            self.error(
                "algebraic loop (a closed path through no integrator): " + ", ".join(steps)
                + "; break it with an integrator or re-patch (only a high-gain amplifier, alone on a loop, closes one)",
                first.location,
            )

    def implicit(self) -> None:
        """Every implicit element (a high-gain amplifier) closes a loop of its own."""
        graph = signal_graph(self.board)
        closed = implicit_loops(self.board, graph)
        implicit = {el.output: el for el in self.board.elements if ELEMENTS[el.kind].implicit}
        for net, el in implicit.items():
            if net in closed:
                continue
            component = next(c for c in nx.strongly_connected_components(graph) if net in c)
            sharing = [d for d in self.board.elements if d.output in component and d.output in implicit]
            others = [d.designator for d in sharing if d is not el]
            if others and sharing[0] is not el:
                continue  # (said once, at the first of them)
            if others:
                self.error(
                    f"{el.designator} and {', '.join(others)} close one algebraic loop together; a loop is solved "
                    "at one high-gain amplifier (solve them one after the other, or break the loop with an integrator)",
                    el.location,
                )
            else:
                self.error(
                    f"{el.designator} ({el.kind}) closes no loop: its output reaches none of its inputs, so nothing "
                    "sets it (patch its feedback through the elements that make the function, e.g. a multiplier)",
                    el.location,
                )

    def settings(self, resolver: SettingResolver, profile: Profile | None) -> None:
        for el in self.board.elements:
            try:
                self.validated(el, resolver, profile)
            except AnalogsimError as err:
                self.error(f"{el.designator}: {err.message}", el.location)

    def validated(self, el: Element, resolver: SettingResolver, profile: Profile | None) -> None:
        """The findings of an element family's own ``validate`` (elements/base.py)."""
        validate = ELEMENTS[el.kind].validate
        for severity, message in validate(el, resolver, profile) if validate else ():
            (self.error if severity == "error" else self.warning)(message, el.location)

    def limits(self, profile: Profile) -> None:
        counts: dict[str, int] = {}
        for el in self.board.elements:
            rule = ELEMENTS[el.kind]
            counts[rule.family] = counts.get(rule.family, 0) + 1
            if rule.gains and profile.gains is not None:
                for inp in el.inputs:
                    if inp.gain not in profile.gains:
                        offered = ", ".join(f"{x:g}" for x in sorted(profile.gains))
                        self.error(f"{el.designator}: input gain {inp.gain:g} is not available on {profile.name} (gains: {offered})", inp.location)
            if rule.family == "amplifier" and profile.max_amplifier_inputs and len(el.inputs) > profile.max_amplifier_inputs:
                self.error(f"{el.designator} has {len(el.inputs)} inputs; {profile.name} amplifiers have {profile.max_amplifier_inputs}", el.location)
        for family, n in counts.items():
            limit = profile.counts.get(family)
            if limit is not None and n > limit:
                self.error(f"the board uses {n} {family} elements; profile {profile.name} has {limit}", self.board.header_location("profile"))
        for tb in self.board.tables:
            if profile.fgen_max_segments and len(tb.x) - 1 > profile.fgen_max_segments and profile.nonideal is not None and profile.nonideal.fgen_segments:
                self.warning(
                    f"table {tb.name!r} has {len(tb.x) - 1} segments; {profile.name} function generators have "
                    f"{profile.fgen_max_segments}: it will be re-fitted to {profile.fgen_max_segments} segments",
                    tb.location,
                )
            elif profile.fgen_max_segments and len(tb.x) - 1 > profile.fgen_max_segments:
                self.error(f"table {tb.name!r} has {len(tb.x) - 1} segments; {profile.name} function generators have {profile.fgen_max_segments}", tb.location)
            if any(abs(y) > 1 for y in tb.y):
                self.warning(f"table {tb.name!r} has values beyond one machine unit", tb.location)


def check_board(board: Board, profile: str | Profile | None = None, params: dict[str, float] | None = None) -> list[Diagnostic]:
    """Every diagnostic of every pass, sorted by line."""
    return _Checker(board, profile, params).run()

