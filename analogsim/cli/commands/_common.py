"""Helpers shared by the commands."""

from __future__ import annotations


def load_any(path: str):
    """A board from a file: a ``.board``, a DDA program or a LUCIDAC configuration
    (by extension, else by content; see analogsim.io.formats)."""
    from ...io.formats import read_board

    return read_board(path)
