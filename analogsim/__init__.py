"""analogsim: an emulator of the REAC electronic analog computer.

>>> import analogsim
>>> board = analogsim.load("patchboards/harmonic_oscillator.board")   # doctest: +SKIP
>>> result = board.run(until=6.283185307179586)                        # doctest: +SKIP
>>> result.final["x"]                                                   # doctest: +SKIP
0.5
"""

# each registers its formats (analogsim.io.formats), in the order the registry lists them
from . import netlist, problem  # noqa: F401  isort: skip
from . import interop  # noqa: F401  isort: skip
from .check import check_board
from .compile import compile_board
from .errors import AnalogsimError
from .io import formats
from .netlist import Board, parse_board
from .netlist.ir import bind_pipeline
from .runtime.ensemble import run_ensemble
from .runtime.result import Overload, Result
from .runtime.run import Machine, run_board
from .runtime.sweep import sweep_board
from .draw.inline import board_svg

# the board's convenience methods (Board.run, ...) call the pipeline through these
bind_pipeline(
    lint=check_board,
    compile=compile_board,
    machine=Machine,
    run=run_board,
    sweep=sweep_board,
    ensemble=run_ensemble,
    svg=board_svg,  # what a notebook shows of a board (its computer diagram)
)

__all__ = ["AnalogsimError", "Board", "Overload", "Result", "load", "loads", "panel"]

__version__ = "0.1.0"


def load(path):
    """Read a file of any registered format (:mod:`analogsim.io.formats`): a
    board (``.board``, or a DDA program or LUCIDAC configuration, by suffix or
    content) or a problem file (``.problem``)."""
    return formats.load(path)


def loads(text: str, path: str = "<board>") -> Board:
    """Parse the text of a patchboard."""
    return parse_board(text, path)


def panel(board, profile=None, **options):
    """The machine's front panel for ``board`` (a Board or a path): a scope over one
    repetitive-operation cycle, a knob per pot and param, the mode switch and the
    overload lamps (:class:`analogsim.runtime.panel.Panel`; ``options``: ``params``,
    ``xy=(X, Y)``, ``period``, ``reset``, ``samples``, solver settings)."""
    from .runtime.panel import Panel

    return Panel(load(board) if isinstance(board, (str, bytes)) or hasattr(board, "__fspath__") else board, profile, **options)
