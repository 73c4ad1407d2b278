"""Patchboard text: grammar table, parser, immutable representation, writer."""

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
    "load_board",
    "parse_board",
    "write_board",
]
