"""Helpers shared by the commands."""

from __future__ import annotations


def load_any(path: str):
    """A board from a file."""
    from ..netlist import load_board

    return load_board(path)
