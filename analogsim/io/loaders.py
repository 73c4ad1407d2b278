"""Every kind of file analogsim reads, in one list.

A :class:`Loader` reads a file and checks it *completely* -- for a board:
parse, every check pass, and compilation of its right-hand side; for a
problem file: parse and build -- and either returns the object or raises an
:class:`~analogsim.errors.AnalogsimError` naming the file and line.  The
reliability tests fuzz every loader in :data:`LOADERS` with mutations of
every shipped file of its suffixes, so a new input format is fuzzed as soon
as it is registered here (one :func:`register` call).
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

__all__ = ["Loader", "LOADERS", "register", "loader_for", "load_checked"]


@dataclass(frozen=True)
class Loader:
    """One kind of input file.

    ``load(path)`` reads and fully checks it; ``lint`` says whether
    ``analogsim lint`` takes it and ``runs`` whether ``analogsim run`` does.
    """

    name: str
    suffixes: tuple[str, ...]
    load: Callable[[str], object]
    lint: bool = True
    runs: bool = False


LOADERS: list[Loader] = []


def register(loader: Loader) -> Loader:
    """Add (or replace, by name) a loader."""
    LOADERS[:] = [x for x in LOADERS if x.name != loader.name] + [loader]
    return loader


def loader_for(path) -> Loader | None:
    """The loader of a file, by its suffix."""
    suffix = Path(str(path)).suffix.lower()
    return next((x for x in LOADERS if suffix in x.suffixes), None)


def load_checked(path):
    """Read and fully check ``path`` with the loader of its suffix."""
    loader = loader_for(path)
    if loader is None:
        from ..errors import ParseError, Location

        known = ", ".join(s for x in LOADERS for s in x.suffixes)
        raise ParseError(f"no reader for this kind of file (known: {known})", Location(str(path)))
    return loader.load(str(path))


def _checked_board(board):
    """A board through every check and the compiler (errors raise)."""
    from ..check import check_board, errors_of
    from ..errors import DiagnosticsError

    diags = check_board(board)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    board.compile()
    return board


def _load_board(path: str):
    from ..netlist import load_board

    return _checked_board(load_board(path))


def _load_problem(path: str):
    from ..problem import load_problem

    problem = load_problem(path)
    problem.rhs(problem.independent.start, problem.initial_state())  # the built right-hand side runs
    return problem


def _load_netlist(fmt: str):
    def load(path: str):
        from ..interop import load_circuit

        return _checked_board(load_circuit(path, fmt=fmt))

    return load


register(Loader("board", (".board",), _load_board, runs=True))
register(Loader("problem", (".problem",), _load_problem))
if importlib.util.find_spec(f"{__package__}.interop") is not None:  # imported formats (docs/interop.md)
    register(Loader("dda", (".dda",), _load_netlist("dda"), runs=True))
    register(Loader("lucidac", (".json",), _load_netlist("lucidac"), runs=True))
