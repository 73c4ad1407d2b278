"""Patchboard text: grammar table, parser, immutable representation, writer.

Importing it registers the board format (``.board``) with
:mod:`analogsim.io.formats`.
"""

from ..errors import DiagnosticsError
from ..io.formats import BOARD, Format, register
from .grammar import FILE_EXTENSION, STATEMENTS
from .ir import Board, Channel, Comment, Element, Include, Input, Param, Table, TimeBase
from .parser import load_board, parse_board
from .writer import write_board

__all__ = [
    "FILE_EXTENSION",
    "STATEMENTS",
    "Board",
    "Channel",
    "Comment",
    "Element",
    "Include",
    "Input",
    "Param",
    "Table",
    "TimeBase",
    "check_fully",
    "load_board",
    "parse_board",
    "write_board",
]


def check_fully(board: Board) -> Board:
    """``board`` through every check pass and the compiler (the steps the
    package binds, see :func:`.ir.bind_pipeline`); a DiagnosticsError with all
    the diagnostics when one is an error."""
    diags = board.lint()
    if any(d.severity == "error" for d in diags):
        raise DiagnosticsError(diags)
    board.compile()
    return board


def _write(board: Board, **options) -> str:
    return write_board(board)


register(
    Format(
        "board",
        (FILE_EXTENSION,),
        BOARD,
        "board",
        read=load_board,
        parse=parse_board,
        check=check_fully,
        write=_write,
        fallback=True,
    )
)
