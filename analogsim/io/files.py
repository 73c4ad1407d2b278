"""Where analogsim reads and writes files.

**Reading.** :func:`read_text` reads every text file analogsim takes (boards,
their blocks and tables, problem files, DDA programs, LUCIDAC configurations):
only a regular file within its size limit, UTF-8, one error naming the file
(and the line of a bad byte) for anything else.  What the errors say is the
file's own (:class:`TextRules`); the default speaks of a "board file", or of
the ``kind`` given.

A board or problem file names other files (``table ... file=``,
``problem PATH``, ``include``); they resolve relative to the file that names
them and may not lie outside its folder -- no absolute paths, no ``..`` out
of it, no symbolic link pointing out of it -- so that a board received from
someone else reads nothing but what sits beside it.  The user (never the
file) may lift this: ``--allow-outside`` on the command line, or
:func:`allow_outside` in Python::

    with analogsim.io.files.allow_outside():
        board = analogsim.load("study/run3.board")   # its tables in ../data/

:func:`resolve_inside` is that rule (the jail), with the naming file's own
messages (:class:`FolderRules`).

**Writing.** Nothing is written but the paths the user gives (``--csv``,
``--plot``, ``-o``); :func:`write_output` turns every way writing can fail
into one :class:`~analogsim.errors.AnalogsimError` and refuses to overwrite
a file the command is reading.  Every file is written whole or not at all
(:mod:`analogsim.io.output`).
"""

from __future__ import annotations

import errno
import os
import stat
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from ..errors import AnalogsimError, Location, ParseError
from .output import check_output, note_input

__all__ = [
    "TextRules",
    "DOCUMENT",
    "read_text",
    "decode_text",
    "FolderRules",
    "resolve_inside",
    "allow_outside",
    "outside_allowed",
    "write_output",
    "check_writable",
    "output_folder",
    "add_allow_outside",
    "MAX_FILE_BYTES",
    "ABSENT",
]

#: The size limit of a text file (a board of the period had some tens of elements).
MAX_FILE_BYTES = 1_000_000

#: The failures of stat() that Path.exists() takes for "no such file" (a missing
#: folder on the way, a symlink loop), for :attr:`TextRules.absent_errnos`.
ABSENT = frozenset({errno.ENOENT, errno.ENOTDIR, errno.EBADF, errno.ELOOP})


@dataclass(frozen=True)
class TextRules:
    """How one kind of text file is read, and what its errors say.

    The messages are templates; they may use ``{kind}`` (the word the caller
    names the file with), ``{path}`` (as given), ``{size}``, ``{limit}``,
    ``{reason}`` (the system's), ``{byte}`` (the first one not UTF-8) and any
    word the caller passes to :func:`read_text`.  Errors about the file as a
    whole are of class ``error``; those at a line of it are ParseErrors.
    """

    missing: str
    unreadable: str
    too_big: str
    not_utf8: str
    folder: str = ""  # default: the irregular message
    irregular: str = ""  # not a regular file (a FIFO, a device); default: the missing message
    nul: str = ""  # empty: a NUL byte is left to the file's parser
    nul_line: bool = True  # the NUL error names its line
    utf8_column: bool = False  # the UTF-8 error names its column too
    absent_errnos: frozenset = frozenset({errno.ENOENT})  # which failures of stat() mean "missing"
    error: type[AnalogsimError] = ParseError
    limit: int = MAX_FILE_BYTES


#: Boards and the files read like them (blocks, a board's tables, DDA programs, LUCIDAC configurations).
DOCUMENT = TextRules(
    missing="no such {kind} file",
    unreadable="cannot read {kind} file: {reason}",
    too_big="{kind} file is {size} bytes, more than the limit of {limit}",
    not_utf8="byte 0x{byte:02x} is not UTF-8 text",
    folder="is a folder, expected a {kind} file",
    irregular="is not a regular file, expected a {kind} file",
    nul="a NUL byte: this is not a {kind} text file",
)


def read_text(
    path: str | os.PathLike,
    kind: str = "board",
    rules: TextRules = DOCUMENT,
    *,
    where: Location | None = None,
    shown: str | None = None,
    **words,
) -> str:
    """The text of ``path``, or one error for every way reading it can fail.

    Errors about the file as a whole are located at ``where`` (default: the
    file); those at a line of it name ``shown`` (default: ``path``).
    """
    p = Path(path)
    fields = {"kind": kind, "path": str(path), "limit": rules.limit, **words}
    where = where or Location(str(path))

    def fail(template: str, **more) -> AnalogsimError:
        return rules.error(template.format(**fields, **more), where)

    try:
        st = p.stat()
    except OSError as err:
        if err.errno in rules.absent_errnos:
            raise fail(rules.missing) from None
        raise fail(rules.unreadable, reason=err.strerror or err) from None
    except ValueError:  # a NUL in the name
        raise fail(rules.missing) from None
    irregular = rules.irregular or rules.missing
    if stat.S_ISDIR(st.st_mode):
        raise fail(rules.folder or irregular)
    if not stat.S_ISREG(st.st_mode):  # a FIFO or a device would block or never end
        raise fail(irregular)
    if st.st_size > rules.limit:
        raise fail(rules.too_big, size=st.st_size)
    try:
        data = p.read_bytes()
    except OSError as err:
        raise fail(rules.unreadable, reason=err.strerror or err) from None
    note_input(p, f"{kind} file this command reads")  # no output may replace it (analogsim.io.output)
    return decode_text(data, shown or str(path), kind, rules, where=where, **words)


def decode_text(
    data: bytes, path: str, kind: str = "board", rules: TextRules = DOCUMENT, *, where: Location | None = None, **words
) -> str:
    """``data`` (the bytes of ``path``) as text: within the size limit, without
    NUL bytes if the rules refuse them, UTF-8 (a byte-order mark dropped)."""
    fields = {"kind": kind, "path": path, "limit": rules.limit, **words}
    where = where or Location(path)
    if len(data) > rules.limit:
        raise rules.error(rules.too_big.format(**fields, size=len(data)), where)
    if rules.nul and b"\x00" in data:
        line = data.count(b"\n", 0, data.index(b"\x00")) + 1
        raise ParseError(rules.nul.format(**fields), Location(path, line) if rules.nul_line else Location(path))
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        col = err.start - (data.rfind(b"\n", 0, err.start) + 1) + 1 if rules.utf8_column else None
        message = rules.not_utf8.format(**fields, byte=data[err.start])
        raise ParseError(message, Location(path, line, col)) from None


@dataclass(frozen=True)
class FolderRules:
    """What the refusals of :func:`resolve_inside` say, for one kind of naming file.

    Templates of ``{name}`` (the path as written), ``{root}`` (the folder) and,
    for ``unresolvable``, ``{err}``.
    """

    outside: str
    unresolvable: str
    absolute: str = ""  # empty: an absolute path is refused as outside
    empty: str = ""  # empty: an empty name is left to the reader (it names the folder)


def resolve_inside(
    name: str,
    where: Location,
    rules: FolderRules,
    *,
    beside: str | None = None,
    folder: str | os.PathLike | None = None,
    allow: bool = False,
) -> Path:
    """The file ``name`` names, relative to ``folder`` (or to the folder of the
    file ``beside``, or the current folder), refused if it lies outside it --
    unless the user allows that (``allow``, :func:`allow_outside`)."""
    if rules.empty and (not name or "\x00" in name):
        raise ParseError(rules.empty.format(name=name), where)
    allowed = allow or outside_allowed()
    if rules.absolute and not allowed and Path(name).is_absolute():
        raise ParseError(rules.absolute.format(name=name), where)
    try:
        if folder is not None:
            root = Path(folder).resolve()
        elif beside and not beside.startswith("<"):
            root = Path(beside).resolve().parent
        else:
            root = Path.cwd()
        target = (root / name).resolve()
    except (OSError, RuntimeError, ValueError) as err:  # a symlink loop, a name too long
        raise ParseError(rules.unresolvable.format(name=name, err=err), where) from None
    if not allowed and not target.is_relative_to(root):
        raise ParseError(rules.outside.format(name=name, root=str(root)), where)
    return target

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


def check_writable(path: str | os.PathLike, what: str, reading: Iterable = (), option: str | None = None) -> None:
    """Refuse ``path`` before anything is computed if the output cannot be written there: it
    would replace a file the command reads, it is a folder, or the nearest folder on its
    way that exists is not a folder one may write in (missing folders are made when writing)."""
    if option:
        what = f"{what} ({option})"
    target = Path(path)
    loc = Location(str(path))
    check_output(path, what, reading)
    try:
        if target.is_dir():
            raise AnalogsimError(f"is a folder; expected a path for the {what}", loc)
        folder = target.absolute().parent
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        if not folder.is_dir():
            raise AnalogsimError(f"cannot write the {what}: {str(folder)!r} is not a folder", loc)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise AnalogsimError(f"cannot write the {what}: folder {str(folder)!r} is not writable", loc)
    except OSError as err:  # a name too long, a NUL in it
        raise AnalogsimError(f"cannot write the {what}: {err.strerror or err}", loc) from None
    except ValueError as err:
        raise AnalogsimError(f"cannot write the {what}: {err}", loc) from None


def output_folder(path: str | os.PathLike, what: str = "plots", option: str | None = None) -> Path:
    """The folder ``path`` for the command's ``what`` (``--plot DIR``), made if missing; one error
    naming the option if it cannot be (a file in the way, no permission)."""
    shown = f"{what} ({option})" if option else what
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise AnalogsimError(f"cannot make the folder for the {shown}: a file is in the way", Location(str(path))) from None
    except OSError as err:
        raise AnalogsimError(f"cannot make the folder for the {shown}: {err.strerror or err}", Location(str(path))) from None
    except ValueError as err:
        raise AnalogsimError(f"cannot make the folder for the {shown}: {err}", Location(str(path))) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise AnalogsimError(f"cannot write the {shown}: the folder is not writable", Location(str(path)))
    return folder


def write_output(path: str | os.PathLike, what: str, write: Callable[[], object], reading: Iterable = (),
                 option: str | None = None):
    """Call ``write()`` (which writes ``path``, whole or not at all: :mod:`analogsim.io.output`),
    reporting failures as one error; returns what ``write()`` returns.

    ``what`` names the output in messages ("CSV file", "plot"), with the
    command's ``option`` that gave the path (``--csv``); it may not
    replace a file the command reads (those noted while reading, and ``reading``).
    Missing folders on the way are made (``-o results/run1/x.csv`` works in an empty folder).
    """
    check_writable(path, what, reading, option)
    if option:
        what = f"{what} ({option})"
    loc = Location(str(path))
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        return write()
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
