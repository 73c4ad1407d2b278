"""The settings a diagram writes on each symbol."""

from __future__ import annotations

from ..check import SettingResolver, resolve_params
from ..elements import ELEMENTS
from ..errors import AnalogsimError
from ..netlist.ir import Board

__all__ = ["element_settings"]

#: kinds of settings written as they stand (a table's name), not read as numbers
_WORDS = ("table", "name")


def _fmt(value: float) -> str:
    """A setting as a programmer reads it off a four-digit dial."""
    text = f"{float(value) + 0.0:.4g}"  # (+ 0.0: no "-0")
    return text.replace("-", "−")


def element_settings(board: Board) -> dict[str, str | None]:
    """The settings text each symbol shows, from its kind's ``symbol.settings``
    (numbers where the board's params give them, else the formula as written);
    None where the kind writes none or a setting is patched to a net."""
    try:
        params = resolve_params(board)
    except AnalogsimError:
        params = None
    drivers = board.drivers()
    resolver = SettingResolver(board, params or {}, set(drivers))

    def number(el, key, written):
        if params is None:
            return written or ""
        try:
            return _fmt(resolver.number(el, key))
        except (AnalogsimError, KeyError, ZeroDivisionError, ValueError, OverflowError):
            return written or ""

    def text(el) -> str | None:
        rule = ELEMENTS[el.kind]
        template, values = rule.symbol.settings, {}
        for key in rule.symbol.shown:
            spec = rule.param_spec(key)
            written = el.param(key, spec.default if spec else None)
            if spec is None or spec.kind in _WORDS:
                value = written or ""
            elif spec.kind == "net-or-expr" and written in drivers:
                return None  # the wire into the symbol shows it
            else:
                value = number(el, key, written)
            if rule.symbol.signed and not value.startswith("−"):
                value = "+" + value.lstrip("+")
            values[key] = value
        return template.format_map(values) if template else None

    return {el.designator: text(el) for el in board.elements}
