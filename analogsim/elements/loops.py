"""The signal graph of a board and the algebraic loops its implicit elements close.

Nets are the nodes; every input of an element that does not integrate is an
edge from the net it reads to the element's output.  A closed path of such
edges is an algebraic loop: an error, unless an element whose output takes
the value that zeroes a function of its inputs (``ElementRule.implicit``, a
high-gain amplifier) lies on it and every closed path through those nets
passes through that one output.  The loop of such an element is the
strongly connected set of nets around its output; the *torn* graph cuts
the edges into that output from inside its loop and draws an edge from
every net the loop reads from outside, so that the output is computed after
everything its loop needs and before the nets of the loop, which follow from it.
"""

from __future__ import annotations

import networkx as nx

__all__ = ["signal_graph", "implicit_loops", "torn_graph"]


def _rules():
    from . import ELEMENTS  # (the registry imports every kind, this module among what they use)

    return ELEMENTS


def signal_graph(board) -> nx.MultiDiGraph:
    """Nets as nodes; an edge in -> out for every input of every element that does not integrate."""
    rules = _rules()
    graph = nx.MultiDiGraph()
    for el in board.elements:
        rule = rules[el.kind]
        graph.add_node(el.output)
        if rule.integrates:
            continue
        for i, inp in enumerate(el.inputs):
            graph.add_edge(inp.net, el.output, element=el.designator, port=rule.port(i))
    return graph


def implicit_loops(board, graph: nx.MultiDiGraph | None = None) -> dict:
    """Each implicit element that closes a loop and is the only one on it:
    its output net -> (the element, the other nets of its loop, a frozenset)."""
    rules = _rules()
    closing = {el.output: el for el in board.elements if rules[el.kind].implicit}
    if not closing:
        return {}
    graph = signal_graph(board) if graph is None else graph
    out = {}
    for component in nx.strongly_connected_components(graph):
        here = [net for net in component if net in closing]
        if len(here) == 1 and (len(component) > 1 or graph.has_edge(here[0], here[0])):
            out[here[0]] = (closing[here[0]], frozenset(component - {here[0]}))
    return out


def torn_graph(board) -> nx.MultiDiGraph:
    """The signal graph with every implicit element's loop torn at its output (see the module text)."""
    graph = signal_graph(board)
    for z, (el, loop) in implicit_loops(board, graph).items():
        graph.remove_edges_from([(u, v, k) for u, v, k in graph.in_edges(z, keys=True) if u in loop or u == z])
        outside = {u for net in loop for u, _ in graph.in_edges(net) if u not in loop and u != z}
        for u in sorted(outside):
            graph.add_edge(u, z, element=el.designator, port="loop")
    return graph


def loop_order(board, z: str, loop) -> list[str]:
    """The nets of the loop closed at ``z`` in an order that computes each after what it reads."""
    graph = nx.DiGraph()
    graph.add_nodes_from(loop)
    for u, v in signal_graph(board).subgraph(loop).edges():
        graph.add_edge(u, v)
    return list(nx.lexicographical_topological_sort(graph))
