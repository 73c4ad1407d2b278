"""The text of the generated functions: straight-line code, one assignment per net.

Only synthetic names (``n3``, ``x[1]``, ``_k0``) and numeric literals appear in
it -- no text of the board reaches the generated source.  The functions work
element-wise, so the same source evaluates one state vector, a batch of them
(sweeps, ensembles), or a whole trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

__all__ = ["Emitted", "batch_source", "members_source", "one_state_source"]


@dataclass(frozen=True)
class Emitted:
    """Each net's code and each state's derivative, in schedule order."""

    net_names: list[str]
    names: dict[str, str]  # net -> its synthetic name
    exprs: dict[str, str]  # net -> its code (not for the nets read from the state)
    derivs: list[str]  # each state's derivative
    integrated: dict[str, int]  # net -> the state it is read from (integrator outputs not frozen)
    clip: float | None
    # the functions of the algebraic loops implicit elements close, which their code calls
    # (analogsim.compile.schedule.loop_functions): lines ahead of every generated function
    helpers: tuple[str, ...] = ()

    def body(self, read: Callable[[int], str]) -> tuple[list[str], list[str]]:
        """The lines that compute every net, and the derivatives; ``read(i)``: the code
        that reads state i (a row of members, or one float)."""
        body = []
        for net in self.net_names:
            name = self.names[net]
            if net in self.integrated:
                value = read(self.integrated[net])
                body.append(f"    {name} = _clip({value})" if self.clip else f"    {name} = {value}")
            else:
                body.append(f"    {name} = {self.exprs[net]}")
        return body, [f"_sat({read(i)}, {d})" if self.clip else d for i, d in enumerate(self.derivs)]

    @property
    def all_nets(self) -> str:
        return ", ".join(self.names[n] for n in self.net_names)


def _rhs_batch(body: list[str], derivs: list[str]) -> list[str]:
    lines = ["def _rhs_batch(t, y):", "    x = y.reshape(_N, -1)", *body, "    _d = _empty(x.shape)"]
    lines += [f"    _d[{i}] = {d}" for i, d in enumerate(derivs)]
    return lines + ["    return _d.reshape(-1)", ""]


def _with_states(lines: list[str], derivs: list[str]) -> str:
    return "\n".join(lines).replace("_N,", f"{max(len(derivs), 1)},")


def one_state_source(emitted: Emitted, body: list[str], derivs: list[str], folded=None) -> str:
    """``_nets``, ``_rhs`` and ``_rhs_batch``; ``folded``: (lines, rates) of a folded ``_rhs`` (analogsim.compile.fold)."""
    lines = [*emitted.helpers, "def _nets(t, x):", *body, f"    return ({emitted.all_nets},)", ""]
    rhs_body, rates = folded if folded is not None else (body, derivs)
    # one state: the values as Python floats, whose arithmetic costs a fraction of numpy scalars
    lines += ["def _rhs(t, x):", "    x = x.tolist()", *rhs_body, f"    return _array([{', '.join(rates)}])", ""]
    return _with_states(lines + _rhs_batch(body, derivs), derivs)


def batch_source(emitted: Emitted, body: list[str], derivs: list[str], rhs_body=None) -> str:
    """``_nets_batch(t, x)`` and ``_rhs_batch(t, y)`` for one instant and a batch of members
    (``rhs_body``: the right-hand side's own lines, if they are not ``body``: analogsim.compile.fold)."""
    lines = [*emitted.helpers, "def _nets_batch(t, x):", *body, f"    return ({emitted.all_nets},)", ""]
    return _with_states(lines + _rhs_batch(body if rhs_body is None else rhs_body, derivs), derivs)


def members_source(emitted: Emitted, body: list[str]) -> str:
    """``_nets_members(t, x)``: many instants of every member."""
    return "\n".join([*emitted.helpers, "def _nets_members(t, x):", *body, f"    return ({emitted.all_nets},)", ""])
