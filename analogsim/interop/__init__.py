"""Netlists of other analog-computer ecosystems, in and out.

- :mod:`.dda` -- Bernd Ulmann's traditional DDA language (read and written),
- :mod:`.lucidac` -- the LUCIDAC hybrid computer's JSON circuit configuration (read).

An imported circuit is an ordinary :class:`~analogsim.netlist.ir.Board`, so it is
checked, run, plotted and exported like any other; docs/interop.md gives the
rule for every element of each format.  Importing the package registers both
formats with :mod:`analogsim.io.formats`.
"""

from __future__ import annotations

from ..errors import Location, ParseError
from ..io.files import read_text
from ..io.formats import BOARD, Format, detect, formats, read_board, register
from ..netlist import check_fully
from ..netlist.ir import Board
from .build import fit_profile
from .dda import load_dda, looks_like_dda, read_dda, write_dda
from .lucidac import load_lucidac, looks_like_lucidac, read_lucidac

__all__ = ["detect_format", "load_circuit", "load_any", "read_circuit", "write_dda", "fit_profile"]

#: A board from any file the command line takes: a ``.board``, a DDA program or a
#: LUCIDAC configuration (by extension, else by content).
load_any = read_board


def detect_format(path, text: str | None = None) -> str:
    """The name of a file's format (``board``, ``dda``, ``lucidac``, ``problem`` ...):
    by extension, else by content, else ``board``."""
    return detect(path, text).name


def _imported() -> list[Format]:
    return [f for f in formats() if f.imported]


def read_circuit(text: str, path: str, fmt: str, profile: str | None = None) -> Board:
    """The board of ``text`` in format ``fmt`` (``dda`` or ``lucidac``)."""
    entry = next((f for f in _imported() if f.name == fmt), None)
    if entry is None:
        expected = " or ".join(f.name for f in _imported())
        raise ParseError(f"{fmt!r} is not a netlist format to import (expected {expected})")
    return entry.parse(text, path, profile=profile)


def load_circuit(path, fmt: str | None = None, profile: str | None = None) -> Board:
    """Read a DDA program or LUCIDAC configuration file into a board."""
    text = read_text(path, "netlist")
    fmt = fmt or detect_format(path, text)
    if any(f.name == fmt and not f.imported for f in formats()):
        kinds = [f"{f.what}s ({f.suffixes[0]})" for f in _imported()]
        raise ParseError(
            f"this is a {fmt} file; import reads {' and '.join(kinds)} (give --format for another extension)",
            Location(str(path)),
        )
    return read_circuit(text, str(path), fmt, profile)


def _write_dda(board: Board, dt: float = 1e-3, **options) -> str:
    return write_dda(board, dt=dt)


register(
    Format(
        "dda",
        (".dda",),
        BOARD,
        "DDA program",
        read=load_dda,
        parse=read_dda,
        check=check_fully,
        detect=looks_like_dda,
        write=_write_dda,
        imported=True,
    )
)
register(
    Format(
        "lucidac",
        (".json",),
        BOARD,
        "LUCIDAC configuration",
        read=load_lucidac,
        parse=read_lucidac,
        check=check_fully,
        detect=looks_like_lucidac,
        imported=True,
    )
)
