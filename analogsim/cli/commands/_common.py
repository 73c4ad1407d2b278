"""Helpers shared by the commands."""

from __future__ import annotations

from ...deadline import DEFAULT_SECONDS


def load_any(path: str):
    """A board from a file: a ``.board``, a DDA program or a LUCIDAC configuration
    (by extension, else by content; see analogsim.io.formats)."""
    from ...io.formats import read_board

    return read_board(path)


def add_timeout(p) -> None:
    """``--timeout``: the command's wall-clock budget (analogsim.deadline; every command has one)."""
    p.add_argument(
        "--timeout",
        type=float,
        metavar="SECONDS",
        help=f"wall-time limit of the whole command (default {DEFAULT_SECONDS:g} s; 0: none)",
    )


def budgets_epilog() -> str:
    """The budgets of a run on every profile, for a command's ``--help``."""
    from ...runtime.guard import profile_budgets

    return "budgets, by profile (docs/reliability.md):\n" + "\n".join(f"  {line}" for line in profile_budgets())
