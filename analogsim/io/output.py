"""Where analogsim writes: whole files or nothing, and never over an input.

**Atomic replacement.** Every file analogsim writes (CSV records, JSON,
plots and diagrams, boards, problem files, scaling tables, exports) is
written to a temporary file beside its target and renamed onto it only once
it is complete (:func:`replacing`, and on it :func:`open_replacing`,
:func:`write_text` and :func:`save_figure`).  A write that fails midway -- a
full disk, an error of the writer -- leaves the old file as it was and no
partial file behind.  A target that is a symbolic link keeps the link: the
file it points to is replaced.

**Inputs.** While :func:`tracking_inputs` is in force (the command line
keeps it for the whole of a command) every file read through
:func:`analogsim.io.files.read_text` is noted, with the files a board names
without reading them (its ``problem``); an output that would replace one of
them is refused before anything is written, naming the input
(:func:`check_output`).
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Iterable, Iterator

from ..errors import AnalogsimError, Location

__all__ = [
    "headless_backend",
    "figure_bytes",
    "tracking_inputs",
    "note_input",
    "inputs",
    "check_output",
    "replacing",
    "open_replacing",
    "write_text",
    "save_figure",
]

#: The least resolution of a raster picture (PNG), dots per inch.
DPI = 150

#: real path -> (the path as the command named it, what it is), while inputs are tracked.
_INPUTS: ContextVar[dict | None] = ContextVar("analogsim_inputs", default=None)


@contextmanager
def tracking_inputs():
    """Within the block, every file read (or named by a board) is remembered as an input."""
    token = _INPUTS.set({})
    try:
        yield
    finally:
        _INPUTS.reset(token)


def _real(path) -> str | None:
    try:
        return os.path.realpath(os.fspath(path))
    except (OSError, ValueError, TypeError):  # a NUL in the name, a name too long
        return None


def note_input(path, what: str) -> None:
    """``path`` is an input of the command; ``what`` says so in a refusal
    ("board file this command reads", "problem file the board names")."""
    known = _INPUTS.get()
    if known is None or not path or str(path).startswith("<"):
        return
    real = _real(path)
    if real is not None:
        known.setdefault(real, (_shown(path), what))


def _shown(path) -> str:
    """``path`` as a message shows it: relative to the current folder when it lies inside it."""
    try:
        rel = os.path.relpath(os.fspath(path))
    except (OSError, ValueError, TypeError):
        return str(path)
    return str(path) if rel.startswith("..") else rel


def inputs() -> dict[str, tuple[str, str]]:
    """The inputs noted so far: real path -> (path as named, what it is)."""
    return dict(_INPUTS.get() or {})


def check_output(path, what: str = "output", reading: Iterable = ()) -> None:
    """Refuse ``path`` if it is (or links to) a file the command reads: the inputs
    noted (:func:`note_input`) and the files ``reading`` names."""
    real = _real(path)
    if real is None:
        return  # the write itself says what is wrong with the name
    known = inputs()
    for src in reading:
        if src and not str(src).startswith("<"):
            known.setdefault(_real(src) or "", (str(src), "file this command reads"))
    if real in known:
        shown, kind = known[real]
        article = "an" if kind[:1].lower() in "aeiou" else "a"
        raise AnalogsimError(
            f"the {what} would overwrite {shown}, {article} {kind}; give another path",
            Location(str(path)),
        )


def _mode_for(target: Path) -> int:
    """The permissions the file gets: those of the file it replaces, else the umask's."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


@contextmanager
def replacing(path, what: str = "output") -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write the whole file to;
    renamed onto ``path`` when the block ends, removed if it raises."""
    check_output(path, what)
    given = Path(path)
    target = Path(_real(given) or given)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".part{target.suffix}", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with open(tmp, "rb") as fh:  # the data on disk before the name points at it
            os.fsync(fh.fileno())
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise


@contextmanager
def open_replacing(path, mode: str = "w", what: str = "output", **kwargs):
    """``open()`` of a temporary file that replaces ``path`` once closed without error."""
    with replacing(path, what) as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh


def write_text(path, text: str, encoding: str = "utf-8", what: str = "output") -> None:
    """Replace ``path`` with ``text``, whole or not at all."""
    with open_replacing(path, "w", what, encoding=encoding, newline="") as fh:
        fh.write(text)


def headless_backend() -> None:
    """Pictures for files are drawn on matplotlib's Agg, which needs no display, unless
    pyplot is already in use: a notebook's or a window's backend is kept (switching
    would close its figures, the control panel's among them)."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")


def figure_bytes(fig, fmt: str, **kwargs) -> bytes:
    """``fig`` drawn in memory as ``fmt`` (png, svg): a picture for a notebook, no file."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, **kwargs)
    return buf.getvalue()


def save_figure(fig, path, what: str = "plot", **kwargs) -> None:
    """``fig.savefig(path)`` through a temporary file (the format from ``path``'s suffix;
    raster images at :data:`DPI` unless asked for more)."""
    kwargs.setdefault("format", Path(path).suffix.lstrip(".").lower() or "png")
    kwargs["dpi"] = max(float(kwargs.get("dpi") or DPI), DPI)
    with replacing(path, what) as tmp:
        fig.savefig(tmp, **kwargs)
