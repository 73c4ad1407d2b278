"""The order of evaluation, each element's code in that order, and the ICs."""

from __future__ import annotations

import networkx as nx

from ..check import SettingResolver
from ..elements import ELEMENTS
from ..errors import BoardError
from ..netlist.ir import Element
from .codegen import Emitted
from .context import EmitContext

__all__ = ["emit_board", "initial_conditions", "loop_functions", "schedule"]


def schedule(graph: nx.DiGraph) -> list[str]:
    """The nets in evaluation order: the algebraic network's generations, each sorted."""
    return [net for level in nx.topological_generations(graph) for net in sorted(level)]


def emit_board(ctx: EmitContext, net_names: list[str], drivers, states: list[Element], freeze, held, clip) -> Emitted:
    """Every net's code (frozen nets: their value; held ones: one per member) and
    every state's derivative, element by element through their ``emit`` hooks."""
    exprs: dict[str, str] = {}
    for net in net_names:
        el = drivers[net]
        rule = ELEMENTS[el.kind]
        if net in held:  # one value per member: a per-member constant, member 0's in the one-state code
            exprs[net] = ctx.held(el, held[net])
        elif net in freeze:
            exprs[net] = ctx.literal(freeze[net], f"the value net {net} is frozen at")
        elif not rule.integrates:
            expr = ctx.emit(el)
            exprs[net] = f"_clip({expr})" if clip and rule.watched else expr
    derivs = ["0.0" if el.output in freeze else ctx.emit(el) for el in states]
    integrated = {el.output: i for i, el in enumerate(states) if el.output not in freeze}
    helpers = loop_functions(ctx, net_names, exprs)
    return Emitted(net_names, ctx.names, exprs, derivs, integrated, clip, helpers)


def loop_functions(ctx: EmitContext, net_names: list[str], exprs: dict[str, str]) -> tuple[str, ...]:
    """The lines of the function of each loop an implicit element closes (``EmitContext.loop``):
    from the element's output, the loop's nets in schedule order, each as the board computes
    it, and then the residual the element's code drives to zero."""
    lines: list[str] = []
    for name, z, loop, outside, residual in ctx.loops:
        lines.append(f"def {name}({', '.join(ctx.net(n) for n in (z, *outside))}):")
        lines += [f"    {ctx.net(n)} = {exprs[n]}" for n in net_names if n in loop]
        lines += [f"    return {residual}", ""]
    return tuple(lines)


def initial_conditions(states: list[Element], resolver: SettingResolver, graph: nx.DiGraph):
    """``(numbers, nets)``: each state's IC, a number or (in IC mode, through pots from
    the references) a net; an IC net that depends on an integrator is a BoardError."""
    ic_numbers: dict[int, float] = {}
    ic_nets: dict[int, str] = {}
    state_outputs = {el.output for el in states}
    for i, el in enumerate(states):
        net, value = resolver.net_or_number(el, "ic")
        if net is None:
            ic_numbers[i] = value
            continue
        depends = (nx.ancestors(graph, net) | {net}) & state_outputs
        if depends:
            owners = ", ".join(sorted(e.designator for e in states if e.output in depends))
            raise BoardError(
                f"IC of {el.designator} comes from net {net!r}, which depends on integrator outputs "
                f"({owners}); in IC mode it must come from the references through pots",
                el.location,
            )
        ic_nets[i] = net
    return ic_numbers, ic_nets
