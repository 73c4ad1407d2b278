"""POT-SET mode: each pot fed one machine unit and read back, as the
operators set them.

The POT-SET switch disconnects a pot's input from its source and connects it
to the +100 V reference; the pot's load (the input resistors it feeds) stays
connected, so what the operator reads is what the pot will deliver in OP.
Here each pot's input net is held at one machine unit (``freeze``), the
board is compiled on the profile as for a run, and the pot's output is read
from the network.  Pots fed by other pots are read in later passes, so that
holding one pot's input never holds another pot's output.
"""

from __future__ import annotations

from ..check import SettingResolver, resolve_params
from ..compile import compile_board
from ..compile.real import RealizedBoard
from ..elements import ELEMENTS
from ..machine.profiles import Profile
from ..netlist.ir import Board, Element
from ..verify.budget import resolve_profile

__all__ = ["potset", "potset_text"]


def _pots(board: Board) -> list[tuple[Element, str]]:
    """The elements with a dial (``ParamSpec.dial``: the pots), each with its dial's setting name."""
    dialled = [(el, ELEMENTS[el.kind].dial_param) for el in board.elements]
    return [(el, dial) for el, dial in dialled if dial is not None]


def _passes(board: Board) -> list[dict[str, list[str]]]:
    """Groups of pots to read together: input net -> pots fed by it, no group
    holding a net that is the output of a pot read in it."""
    pots = [el for el, _ in _pots(board)]
    pot_outputs = {el.output for el in pots}
    first: dict[str, list[str]] = {}
    later: list[dict[str, list[str]]] = []
    for el in pots:
        net = el.inputs[0].net
        if net in pot_outputs:
            later.append({net: [el.designator]})
        else:
            first.setdefault(net, []).append(el.designator)
    return ([first] if first else []) + later


def potset(board: Board, profile: str | Profile | None = None, params=None) -> list[dict]:
    """Every pot of ``board`` set on ``profile``'s machine and read with one
    machine unit in: one row per pot, in board order, with ``pot``, ``k`` (the
    setting the board asks for), ``dial`` (where the dial is set), ``load``
    (Rp/Rl of what it feeds), ``reads`` (the loaded output) and ``error``
    (``reads - k``, machine units)."""
    prof = resolve_profile(board, profile)
    values = resolve_params(board, params)
    resolver = SettingResolver(board, values, set(board.drivers()))
    read: dict[str, float] = {}
    settings: dict[str, object] = {}
    for group in _passes(board):
        compiled = compile_board(board, profile=prof, params=params, freeze={net: 1.0 for net in group})
        nets = compiled.net_values(0.0, compiled.initial_state())
        if isinstance(compiled, RealizedBoard):
            settings.update({p.designator: p for p in compiled.realization.pots})
        for pots in group.values():
            for d in pots:
                read[d] = float(nets[compiled.net_index(board.element(d).output)])
    rows = []
    for el, dial_name in _pots(board):
        k = float(resolver.number(el, dial_name))
        setting = settings.get(el.designator)
        if setting is not None:
            dial, load = setting.dial, setting.load_ratio
        else:  # a profile without imperfections: the dial as the compiler sets it
            step = prof.pot_resolution
            dial, load = (round(k / step) * step if step else k), 0.0
        rows.append({
            "pot": el.designator,
            "k": k,
            "dial": float(dial),
            "load": float(load),
            "reads": read[el.designator],
            "error": read[el.designator] - k,
        })
    return rows


def potset_text(rows: list[dict], board: Board, profile: Profile) -> str:
    """The rows as the operator's sheet."""
    lines = [f"POT-SET {board.path or '<board>'} ({profile.name} profile): each pot fed +1 machine unit (100 V)"]
    lines.append(f"  {'pot':<6} {'wanted k':>10} {'dial':>10} {'Rp/Rl':>8} {'reads':>12} {'error':>11}")
    for r in rows:
        lines.append(
            f"  {r['pot']:<6} {r['k']:>10.6f} {r['dial']:>10.4f} {r['load']:>8.4g} {r['reads']:>12.8f} {r['error']:>+11.2e}"
        )
    if not rows:
        lines.append("  (the board has no pots)")
    return "\n".join(lines)
