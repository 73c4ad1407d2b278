"""Where analogsim reads and writes files.

**Reading.** A board or problem file names other files (``table ... file=``,
``problem PATH``, ``include``); they resolve relative to the file that names
them and may not lie outside its folder -- no absolute paths, no ``..`` out
of it, no symbolic link pointing out of it -- so that a board received from
someone else reads nothing but what sits beside it.  The user (never the
file) may lift this: ``--allow-outside`` on the command line, or
:func:`allow_outside` in Python::

    with analogsim.io.files.allow_outside():
        board = analogsim.load("study/run3.board")   # its tables in ../data/

Only regular files are read (a FIFO or a device would block or never end).

**Writing.** Nothing is written but the paths the user gives (``--csv``,
``--plot``, ``-o``); :func:`write_output` turns every way writing can fail
into one :class:`~analogsim.errors.AnalogsimError` and refuses to overwrite
a file the command is reading.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Callable, Iterable

from ..errors import AnalogsimError, Location

__all__ = ["allow_outside", "outside_allowed", "write_output", "add_allow_outside"]

_ALLOW_OUTSIDE: ContextVar[bool] = ContextVar("analogsim_allow_outside", default=False)


def outside_allowed() -> bool:
    """Whether files named in boards and problems may lie outside their folder."""
    return _ALLOW_OUTSIDE.get()


@contextmanager
def allow_outside(enabled: bool = True):
    """Within the block, files named in boards and problems may lie anywhere."""
    token = _ALLOW_OUTSIDE.set(bool(enabled))
    try:
        yield
    finally:
        _ALLOW_OUTSIDE.reset(token)


def write_output(path: str | os.PathLike, what: str, write: Callable[[], object], reading: Iterable = ()) -> None:
    """Call ``write()`` (which writes ``path``), reporting failures as one error.

    ``what`` names the output in messages ("CSV file", "plot"); ``reading``
    lists the files the command reads, which the output may not replace.
    """
    target = Path(path)
    loc = Location(str(path))
    try:
        resolved = target.resolve()
        for src in reading:
            if src and not str(src).startswith("<") and Path(src).resolve() == resolved:
                raise AnalogsimError(f"the {what} would overwrite {src}, which this command reads; give another path", loc)
    except (OSError, RuntimeError, ValueError) as err:
        raise AnalogsimError(f"cannot write the {what}: {err}", loc) from None
    if target.is_dir():
        raise AnalogsimError(f"is a folder; expected a path for the {what}", loc)
    if not target.parent.is_dir():
        raise AnalogsimError(f"cannot write the {what}: folder {str(target.parent)!r} does not exist", loc)
    try:
        write()
    except OSError as err:
        raise AnalogsimError(f"cannot write the {what}: {err.strerror or err}", loc) from None
    except ValueError as err:  # e.g. a plot format matplotlib does not know
        raise AnalogsimError(f"cannot write the {what}: {err}", loc) from None


def add_allow_outside(parser) -> None:
    """The ``--allow-outside`` option of a command that reads boards or problems."""
    parser.add_argument(
        "--allow-outside",
        action="store_true",
        help="let files named in the board (tables, includes, its problem) lie outside its folder",
    )
