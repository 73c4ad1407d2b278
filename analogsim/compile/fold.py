"""Linear folding: a batch right-hand side with the linear network multiplied out.

A patch of the period is mostly linear -- inverters, summers, pots between
the integrators, the multipliers and the function generators -- and it
spends an amplifier or a pot on every sign and every coefficient.  Element
by element, the generated code does the same: a chain ``pot → summer → pot
→ integrator input`` is four array operations per evaluation.  Folded, every
net the right-hand side needs is one linear form over the *atoms* -- the
integrator outputs, the outputs of the nonlinear elements (multipliers,
function generators, noise generators, comparators, limiters) and the
constant 1 -- with the coefficients multiplied out when the board is
compiled (a pot swept over the members gives an array of coefficients).
Only the atoms and the inputs of the nonlinear elements are computed; each
integrator's rate is one form.

Each element family says whether it is linear (``ElementRule.linear``:
``(terms, constant)``).  Folding changes the order of the additions, so a
folded right-hand side differs from the element-by-element one in the last
bits only.  It is used for the batch right-hand side of a sweep or an
ensemble on a machine without clipping, and only where it takes fewer
operations.
"""

from __future__ import annotations

import numpy as np

from ..elements import ELEMENTS

__all__ = ["element_ops", "fold_rhs"]

ONE = None  # the key of a form's constant term


def _combine(terms, const, forms):
    form: dict = {}
    if not (isinstance(const, float) and const == 0.0):
        form[ONE] = const
    for net, coef in terms:
        for atom, a in forms[net].items():
            form[atom] = form.get(atom, 0.0) + coef * a
    return {a: c for a, c in form.items() if not (isinstance(c, float) and c == 0.0)}


def _finite(form) -> bool:
    return all(np.isfinite(c).all() for c in form.values())


def _ops(form) -> int:
    """Array operations of a form's code: a product per coefficient other than ±1, an addition per term after the first."""
    products = sum(1 for a, c in form.items() if a is not ONE and not (isinstance(c, float) and abs(c) == 1.0))
    return products + max(len(form) - 1, 0)


def element_ops(board, freeze) -> int:
    """Array operations of the element-by-element right-hand side (to compare with a folded
    one): each element's ``ops`` hook (without one: one operation, none for an integrator)."""
    ops = 0
    for el in board.elements:
        rule = ELEMENTS[el.kind]
        if el.output not in freeze:
            ops += rule.ops(el) if rule.ops is not None else (0 if rule.integrates else 1)
    return ops


def fold_rhs(board, drivers, net_names, names, states, freeze, exprs, read, ctx):
    """``(lines, derivatives, constants, ops)`` of a folded batch right-hand side, or None
    if an element's family is not known to be linear or not, or an element closes an
    algebraic loop (``ElementRule.implicit``: its code reads the nets of its loop's function).

    ``exprs``: each non-integrator net's element-by-element code (the nonlinear
    elements' code is kept as it is); ``read(i)``: the code reading state i;
    ``constants``: the coefficient arrays the code names; ``ops``: its array operations."""
    if any(ELEMENTS[el.kind].implicit for el in board.elements):
        return None
    forms: dict[str, dict] = {}
    state_index = {el.output: i for i, el in enumerate(states)}
    nonlinear: list[str] = []
    for net in net_names:
        el = drivers[net]
        rule = ELEMENTS[el.kind]
        if net in freeze:  # (held at one value per member in a sweep of it: an array)
            value = freeze[net]
            forms[net] = {ONE: float(value) if np.ndim(value) == 0 else np.asarray(value, dtype=float)}
        elif rule.integrates or rule.linear is None:
            forms[net] = {net: 1.0}  # an atom
            if not rule.integrates:
                nonlinear.append(net)
        else:
            terms, const = rule.linear(el, ctx)
            forms[net] = _combine(terms, const, forms)
    rates = []
    for el in states:
        rule = ELEMENTS[el.kind]
        if el.output in freeze:
            rates.append({})
        elif rule.linear is None:
            return None
        else:
            terms, const = rule.linear(el, ctx)
            rates.append(_combine(terms, const, forms))
    if not all(_finite(form) for form in [*forms.values(), *rates]):
        # gains that multiply out beyond floating point: the element-by-element code
        # computes them as the machine would, and the run says where a value overflowed
        return None

    # what must be computed: the atoms the rates name, and for each nonlinear atom its inputs
    needed: set[str] = set()
    materialized: set[str] = set()  # linear nets a nonlinear element reads by name

    def need(form):
        for atom in form:
            if atom is not ONE and atom not in needed:
                needed.add(atom)
                if atom in nonlinear:
                    for inp in drivers[atom].inputs:
                        if inp.net not in forms or list(forms[inp.net]) != [inp.net]:
                            materialized.add(inp.net)
                        need(forms[inp.net])

    for form in rates:
        need(form)
    constants: dict[str, np.ndarray] = {}

    def coef_code(c) -> str:
        if isinstance(c, float):
            return repr(c)
        name = f"_lc{len(constants)}"
        constants[name] = np.asarray(c, dtype=float)
        return name

    def code(form) -> str:
        parts = []
        for atom, c in form.items():
            if atom is ONE:
                parts.append(coef_code(c))
            elif isinstance(c, float) and c == 1.0:
                parts.append(names[atom])
            elif isinstance(c, float) and c == -1.0:
                parts.append(f"-{names[atom]}")
            else:
                parts.append(f"{coef_code(c)}*{names[atom]}")
        return " + ".join(parts).replace("+ -", "- ") if parts else "0.0"

    lines, ops = [], 0
    for net in net_names:
        if net in needed and net in state_index:
            lines.append(f"    {names[net]} = {read(state_index[net])}")
        elif net in needed:
            lines.append(f"    {names[net]} = {exprs[net]}")
            ops += 1
        elif net in materialized:
            lines.append(f"    {names[net]} = {code(forms[net])}")
            ops += _ops(forms[net])
    derivatives = [code(form) for form in rates]
    ops += sum(_ops(form) for form in rates)
    return lines, derivatives, constants, ops
