"""The options of a compile (params, frozen nets, a sweep) checked against the board."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..check import SettingResolver, check_board, errors_of, resolve_params
from ..errors import BoardError, DiagnosticsError, Location, did_you_mean
from ..machine.profiles import Profile
from ..netlist.ir import Board, Element

__all__ = ["Setup", "parse_assignments", "set_up"]


def parse_assignments(items, what: str) -> dict[str, float]:
    """``["NAME=VALUE", ...]`` (from the command line) -> dict; bad items raise."""
    out: dict[str, float] = {}
    for item in items or ():
        if isinstance(item, tuple):
            name, value = item
        else:
            name, sep, value = str(item).partition("=")
            if not sep:
                raise BoardError(f"--{what} {item!r}: expected NAME=VALUE")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise BoardError(f"--{what} {name}={value}: {value!r} is not a number") from None
        if not np.isfinite(number):
            raise BoardError(f"--{what} {name}={value}: expected a finite number")
        out[name.strip()] = number
    return out


@dataclass(frozen=True)
class Setup:
    """A checked board's compile options, resolved."""

    params: dict  # the params given (overrides of the board's)
    values: dict[str, float]  # every board param's value
    freeze: dict[str, float]  # nets held at one value (a held net: member 0's)
    held: dict[str, np.ndarray]  # nets held at one value per member (a sweep of a net)
    sweep: dict  # swept params -> one value per member
    drivers: dict[str, Element]
    resolver: SettingResolver


def check_freeze(freeze, drivers, board: Board) -> None:
    """A frozen net the board does not have is a BoardError."""
    for name in freeze:
        if name not in drivers:
            raise BoardError(f"--freeze {name}: no such net{did_you_mean(name, drivers)} (nets: {', '.join(sorted(drivers))})",
                             Location(board.path))


def set_up(board: Board, prof: Profile, params=None, freeze=None, sweep=None) -> Setup:
    """Check ``board`` (errors raise :class:`DiagnosticsError`) and its options; a swept name
    that is a net, not a param, is held at each member's value (a frozen altitude)."""
    params = dict(params or {})
    freeze = dict(freeze or {})
    diags = check_board(board, profile=prof, params=params)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    values = resolve_params(board, params)
    drivers = board.drivers()
    check_freeze(freeze, drivers, board)
    known = {p.name for p in board.params}
    held = {k: np.asarray(v, dtype=float) for k, v in (sweep or {}).items() if k not in known}
    for name in held:
        if name not in drivers:
            raise BoardError(f"--sweep {name}: neither a param nor a net of the board", Location(board.path))
    sweep = {k: v for k, v in (sweep or {}).items() if k in known}
    freeze.update({k: float(v[0]) for k, v in held.items()})  # member 0's, for the one-state code
    return Setup(params, values, freeze, held, sweep, drivers, SettingResolver(board, values, set(drivers)))
