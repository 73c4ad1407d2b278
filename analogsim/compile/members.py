"""The members of a sweep or an ensemble: their params, and the nets that differ between them.

In a sweep or an ensemble most of the board is the same for every member
(the time base, the function generators it drives, whatever depends only on
them).  The per-instant batch functions evaluate that part once, as floats,
and only the nets downstream of a per-member setting, a per-member noise
record or a swept IC as arrays of members (see :func:`member_varying`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..check import SettingResolver, resolve_params
from ..elements import ELEMENTS
from ..errors import AnalogsimError, BoardError
from ..expr import parse_expr
from ..netlist.ir import Board, Element

__all__ = ["Members", "fixed_settings", "member_varying", "members_of", "swept_and_derived", "swept_settings"]


@dataclass(frozen=True)
class Members:
    """The members of one compile: one for a plain compile."""

    count: int = 1
    swept: dict[str, np.ndarray] = field(default_factory=dict)  # each swept param, one value per member
    depends: set[str] = field(default_factory=set)  # the swept params and the params computed from them
    params: dict[str, np.ndarray] = field(default_factory=dict)  # every param, one value per member
    ensemble: range | None = None  # the members of an ensemble (each with its own noise records) this compile is of


def swept_and_derived(board: Board, swept) -> set[str]:
    """The swept params and the board params computed from them (in order: each sees the ones before)."""
    depends = set(swept)
    for p in board.params:
        if p.expr.names & depends:
            depends.add(p.name)
    return depends


def swept_settings(el: Element, resolver: SettingResolver, depends: set[str]) -> list[str]:
    """The settings of ``el`` whose formula names a param of ``depends`` (a setting that is
    not a formula counts: it is taken as varying rather than guessed)."""
    rule = ELEMENTS[el.kind]
    out = []
    for key, text in el.params:
        spec = rule.param_spec(key)
        if spec is not None and spec.kind in ("table", "name"):
            continue
        if spec is not None and spec.kind == "net-or-expr" and text in resolver.nets:
            continue  # a net: an edge of the signal graph
        try:
            if parse_expr(text, el.location).names & depends:
                out.append(key)
        except AnalogsimError:
            out.append(key)
    return out


def fixed_settings(board: Board, resolver: SettingResolver, depends: set[str]) -> list[tuple[Element, str]]:
    """(element, setting) of every setting that names a param of ``depends`` but cannot
    differ between members (not ``ParamSpec.per_member``): compiled in, not varied."""
    out = []
    for el in board.elements:
        rule = ELEMENTS[el.kind]
        for key in swept_settings(el, resolver, depends):
            spec = rule.param_spec(key)
            if spec is None or not spec.per_member:
                out.append((el, key))
    return out


def members_of(board: Board, params: dict, sweep: dict, held: dict, ensemble, resolver: SettingResolver) -> Members:
    """The members of a compile: a sweep's (``sweep``: params, ``held``: nets, one value
    per member each) or an ensemble's (``ensemble``: a count, or a ``range`` of the
    ensemble's members: a chunk of a large one); a setting a sweep cannot vary is a BoardError."""
    count = len(next(iter(held.values()))) if held else 1
    if not sweep:
        return Members(count=count, ensemble=_span(ensemble))
    swept = {k: np.asarray(v, dtype=float) for k, v in sweep.items()}
    count = len(next(iter(swept.values())))
    depends = swept_and_derived(board, swept)
    each = [resolve_params(board, {**params, **{k: float(v[j]) for k, v in swept.items()}}) for j in range(count)]
    for el, key in fixed_settings(board, resolver, depends):  # what the batch cannot vary: said, not ignored
        raise BoardError(
            f"{el.designator}: its setting {key}={el.param(key)} depends on the swept param "
            f"({', '.join(sorted(swept))}); a sweep gives each member its own pot settings and "
            "integrator ICs only: run these values one at a time (--set)",
            el.location,
        )
    return Members(
        count=count,
        swept=swept,
        depends=depends,
        params={k: np.array([p[k] for p in each], dtype=float) for k in each[0]},
        ensemble=_span(ensemble),
    )


def _span(ensemble) -> range | None:
    if not ensemble:
        return None
    return ensemble if isinstance(ensemble, range) else range(int(ensemble))


def member_varying(board: Board, drivers, freeze, per_member: set[str], swept: set[str], resolver) -> set[str]:
    """The nets whose value may differ between the members of a sweep or an ensemble.

    A net varies if its element is a source of variation -- its code names a
    per-member constant (``per_member``: a swept pot, a noise generator of an
    ensemble), or one of its settings names a swept param (directly or through
    the board params computed from it: an integrator's IC, which the sweep
    gives each member, and any other setting, however the code uses it) -- or
    if one of its inputs varies, through integrators too (an IC taken from a
    net counts as an input).  A frozen net varies only if it is held at one value per member (a sweep of it).
    """
    depends = swept_and_derived(board, swept)
    root = ("members",)  # not a net name: the common origin of every variation
    graph = nx.DiGraph()
    graph.add_node(root)
    for el in board.elements:
        graph.add_node(el.output)
        if el.output in freeze:
            if el.designator in per_member:  # held at one value per member
                graph.add_edge(root, el.output)
            continue
        for inp in el.inputs:
            graph.add_edge(inp.net, el.output)
        if ELEMENTS[el.kind].integrates:
            net, _ = resolver.net_or_number(el, "ic")
            if net is not None:
                graph.add_edge(net, el.output)
        if el.designator in per_member or (depends and swept_settings(el, resolver, depends)):
            graph.add_edge(root, el.output)
    return {net for net in nx.descendants(graph, root) if net in drivers}
