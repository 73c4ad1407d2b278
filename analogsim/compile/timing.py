"""How the nets depend on machine time: time bases, their constant rates, and
the breakpoints they pass (solver segment boundaries)."""

from __future__ import annotations

import numpy as np

from ..elements import ELEMENTS, TimeClass
from ..netlist.ir import Board, Element
from .board import StateLayout, Timing

__all__ = ["corners_of", "time_classes", "timing_of"]


def _steps(el: Element, frozen: bool):
    """The classification of one net: yields the input nets it needs, receives their classes."""
    rule = ELEMENTS[el.kind]
    if frozen:
        return TimeClass.CONST
    if rule.timing is None:
        return TimeClass.OTHER
    inputs = []
    for inp in el.inputs:
        inputs.append((yield inp.net))
    return rule.timing(el, inputs)


def time_classes(net_names: list[str], drivers: dict[str, Element], freeze) -> dict[str, TimeClass]:
    """Each net's :class:`TimeClass`, from its element's ``timing`` hook (a kind without
    one: OTHER); a net on a loop through itself is OTHER."""
    kind: dict[str, TimeClass] = {}

    def start(net: str):
        kind[net] = TimeClass.OTHER  # provisional; breaks cycles through integrators
        return net, _steps(drivers[net], net in freeze)

    # depth first with an explicit stack: integrator chains may be thousands long
    for root in net_names:
        if root in kind:
            continue
        stack = [start(root)]
        answer = None
        while stack:
            net, steps = stack[-1]
            try:
                need = steps.send(answer)
            except StopIteration as done:
                kind[net] = answer = done.value
                stack.pop()
                continue
            if need in kind:
                answer = kind[need]
            else:
                stack.append(start(need))
                answer = None
    return kind


def corners_of(board: Board, net_names: list[str]) -> list[tuple[int, tuple[float, ...]]]:
    """(net index, breakpoints) of every element input where the output has corners."""
    out = []
    for el in board.elements:
        rule = ELEMENTS[el.kind]
        for port, breakpoints in rule.corners(el, board) if rule.corners else ():
            out.append((net_names.index(el.inputs[port].net), breakpoints))
    return out


def timing_of(board: Board, layout: StateLayout, drivers, freeze, rhs, x0: np.ndarray, sources) -> Timing:
    """The board's :class:`Timing`: its affine nets and the constant rates of its time
    bases (``rhs`` at the initial state ``x0``), its corners and ``sources``."""
    kind = time_classes(layout.net_names, drivers, freeze)
    rates = np.zeros(layout.n_states)
    dx = rhs(0.0, x0)
    for i, el in enumerate(layout.states):
        if kind[el.output] == TimeClass.AFFINE and el.output not in freeze:
            rates[i] = dx[i]
    return Timing(
        affine_nets=frozenset(k for k, n in enumerate(layout.net_names) if kind[n] == TimeClass.AFFINE),
        rates=rates,
        corners=corners_of(board, layout.net_names),
        sources=list(sources),
    )
