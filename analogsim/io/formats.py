"""Every kind of file analogsim reads and writes, in one registry.

A :class:`Format` is one entry: its name, suffixes, how to tell it by
content, its reader and its writer (or None).  The package that knows a
format registers it here with :func:`register` when it is imported --
:mod:`analogsim.netlist` the board, :mod:`analogsim.problem` the problem
file, :mod:`analogsim.interop` DDA programs and LUCIDAC configurations, this
package the CSV table -- and ``import analogsim`` imports them all, so the
registry is complete whenever any part of analogsim is in use.  Everything
that depends on the list of formats asks it: :func:`analogsim.load`,
``analogsim lint``, ``import`` and ``export --to`` and their choices, and
the fuzz tests, which feed mutations of every shipped file of every format
to its full check (:meth:`Format.load`).

Nothing here knows a format by name: this package sits below the others.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import AnalogsimError, Location, ParseError
from .files import read_text

__all__ = [
    "Format",
    "BOARD",
    "PROBLEM",
    "TABLE",
    "register",
    "formats",
    "named",
    "format_for",
    "detect",
    "read_board",
    "read_as",
    "load",
    "load_checked",
    "writable",
    "formats_markdown",
    "DOC_BEGIN",
    "DOC_END",
]

#: What reading a file gives (:attr:`Format.makes`).
BOARD, PROBLEM, TABLE = "board", "problem", "table"


@dataclass(frozen=True)
class Format:
    """One kind of file.

    ``read(path)`` gives the object it holds, parsed (a board, a problem, a
    table); ``parse(text, path, **options)`` the same from its text, for
    formats read where a board is wanted (``profile=`` for an imported one);
    ``check(obj)`` runs everything else a loader checks (every check pass and
    compilation for a board) and raises at the first fault; ``detect(text)``
    tells the format by content when the suffix does not; ``write(obj,
    **options)`` gives its text (``dt=`` for a DDA program; options a writer
    does not use are ignored), None where analogsim does not write it.
    """

    name: str
    suffixes: tuple[str, ...]
    makes: str  # BOARD, PROBLEM or TABLE
    what: str  # how messages name one such file: "DDA program"
    read: Callable[[str], object]
    parse: Callable[..., object] | None = None
    check: Callable[[object], object] | None = None
    detect: Callable[[str], bool] | None = None
    write: Callable[..., str] | None = None
    imported: bool = False  # `analogsim import` turns it into a board file
    fallback: bool = False  # the format of a file that neither suffix nor content tells
    as_board: str = ""  # what is said where a board is wanted of it

    @property
    def runs(self) -> bool:
        """Whether ``analogsim run`` takes it (it holds a board)."""
        return self.makes == BOARD

    @property
    def standalone(self) -> bool:
        """Whether it is read on its own; a table is read by the files that name it."""
        return self.makes != TABLE

    def load(self, path) -> object:
        """Read and fully check ``path``; an :class:`~analogsim.errors.AnalogsimError` for any fault."""
        obj = self.read(str(path))
        return self.check(obj) if self.check is not None else obj


_FORMATS: list[Format] = []


def register(fmt: Format) -> Format:
    """Add a format, or replace the one of its name (keeping its place)."""
    for i, old in enumerate(_FORMATS):
        if old.name == fmt.name:
            _FORMATS[i] = fmt
            return fmt
    _FORMATS.append(fmt)
    return fmt


def formats() -> tuple[Format, ...]:
    """Every registered format, in the order registered, tables last."""
    return tuple(sorted(_FORMATS, key=lambda f: not f.standalone))


def named(name: str) -> Format:
    """The format called ``name``; one error naming the known ones otherwise."""
    for fmt in _FORMATS:
        if fmt.name == name:
            return fmt
    raise AnalogsimError(f"no format {name!r} (formats: {', '.join(f.name for f in formats())})")


def writable() -> tuple[Format, ...]:
    """The formats analogsim writes."""
    return tuple(f for f in formats() if f.write is not None)


def format_for(path) -> Format | None:
    """The format of a file by its suffix (any case), None for a suffix no format has."""
    suffix = Path(str(path)).suffix.lower()
    return next((f for f in _FORMATS if suffix in f.suffixes), None)


def _fallback() -> Format:
    return next(f for f in _FORMATS if f.fallback)


def detect(path, text: str | None = None) -> Format:
    """The format of a file given on its own: by suffix, else by content
    (``text``), else the fallback (a board)."""
    fmt = format_for(path)
    if fmt is not None and fmt.standalone:
        return fmt
    if text is not None:
        for fmt in _FORMATS:
            if fmt.detect is not None and fmt.detect(text):
                return fmt
    return _fallback()


def read_board(path):
    """The board a file holds: a board file or any format that reads into one
    (by suffix, else by content)."""
    native = _fallback()
    # the file is named as the board it most likely is, else by the generic word
    kind = native.what if Path(str(path)).suffix in (*native.suffixes, "") else "netlist"
    text = read_text(path, kind)
    fmt = detect(path, text)
    if fmt.makes != BOARD or fmt.parse is None:
        raise ParseError(fmt.as_board or f"a {fmt.what}, not a board", Location(str(path)))
    return fmt.parse(text, str(path))


def read_as(path, makes: str):
    """What a file holds, refused unless it is a ``makes`` (a board from any
    format that reads into one)."""
    if makes == BOARD:
        return read_board(path)
    fmt = format_for(path)
    if fmt is None or fmt.makes != makes:
        suffixes = ", ".join(s for f in _FORMATS if f.makes == makes for s in f.suffixes)
        raise ParseError(f"not a {makes} file (expected {suffixes})", Location(str(path)))
    return fmt.read(str(path))


def load(path):
    """What a file holds, read by the format of its suffix, else as a board
    (whose format its content tells)."""
    fmt = format_for(path)
    if fmt is None or not fmt.standalone:
        return read_board(path)
    return fmt.read(str(path))


def load_checked(path):
    """Read and fully check ``path`` with the format of its suffix."""
    fmt = format_for(path)
    if fmt is None:
        known = ", ".join(s for f in formats() for s in f.suffixes)
        raise ParseError(f"no reader for this kind of file (known: {known})", Location(str(path)))
    return fmt.load(path)


DOC_BEGIN = "<!-- formats table: generated from analogsim/io/formats.py -->"
DOC_END = "<!-- end of formats table -->"


def formats_markdown() -> str:
    """The table of formats in ``docs/formats.md`` (a test keeps the two in step)."""
    lines = [
        "| format | suffixes | a file is | read into | when the suffix does not tell | `import` | `export --to` |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for f in formats():
        told = "the fallback" if f.fallback else "by content" if f.detect else "—"
        lines.append(
            f"| `{f.name}` | {', '.join(f'`{s}`' for s in f.suffixes)} | a {f.what} | a {f.makes} | {told} "
            f"| {'reads it' if f.imported else '—'} | {'writes it' if f.write else '—'} |"
        )
    return "\n".join(lines)

