"""Netlists of other analog-computer ecosystems, in and out.

- :mod:`.dda` -- Bernd Ulmann's traditional DDA language (read and written),
- :mod:`.lucidac` -- the LUCIDAC hybrid computer's JSON circuit configuration (read).

An imported circuit is an ordinary :class:`~analogsim.netlist.ir.Board`, so it is
checked, run, plotted and exported like any other; docs/interop.md gives the
rule for every element of each format.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import Location, ParseError
from ..netlist.ir import Board
from ..netlist.parser import parse_board, read_text
from .build import fit_profile
from .dda import looks_like_dda, read_dda, write_dda
from .lucidac import looks_like_lucidac, read_lucidac

__all__ = ["FORMATS", "detect_format", "load_circuit", "load_any", "read_circuit", "write_dda", "fit_profile"]

#: format name -> file extension
FORMATS = {"board": ".board", "dda": ".dda", "lucidac": ".json", "problem": ".problem"}


def detect_format(path, text: str | None = None) -> str:
    """``board``, ``dda``, ``lucidac`` or ``problem``: by extension, else by content."""
    suffix = Path(str(path)).suffix.lower()
    for name, ext in FORMATS.items():
        if suffix == ext:
            return name
    if text is None:
        return "board"
    if looks_like_lucidac(text):
        return "lucidac"
    if looks_like_dda(text):
        return "dda"
    return "board"


def read_circuit(text: str, path: str, fmt: str, profile: str | None = None) -> Board:
    """The board of ``text`` in format ``fmt`` (``dda`` or ``lucidac``)."""
    if fmt == "dda":
        return read_dda(text, path, profile=profile)
    if fmt == "lucidac":
        return read_lucidac(text, path, profile=profile)
    raise ParseError(f"{fmt!r} is not a netlist format to import (expected dda or lucidac)")


def load_circuit(path, fmt: str | None = None, profile: str | None = None) -> Board:
    """Read a DDA program or LUCIDAC configuration file into a board."""
    text = read_text(path, "netlist")
    fmt = fmt or detect_format(path, text)
    if fmt in ("board", "problem"):
        raise ParseError(
            f"this is a {fmt} file; import reads DDA programs (.dda) and LUCIDAC configurations (.json) "
            "(give --format for another extension)",
            _loc(path),
        )
    return read_circuit(text, str(path), fmt, profile)


def load_any(path) -> Board:
    """A board from any file the command line takes: a ``.board``, a DDA program
    or a LUCIDAC configuration (by extension, else by content)."""
    text = read_text(path, "board" if Path(str(path)).suffix in (".board", "") else "netlist")
    fmt = detect_format(path, text)
    if fmt == "problem":
        raise ParseError("a problem file: `analogsim scale` makes a board of it", _loc(path))
    if fmt == "board":
        return parse_board(text, str(path))
    return read_circuit(text, str(path), fmt)


def _loc(path) -> Location:
    return Location(str(path))
