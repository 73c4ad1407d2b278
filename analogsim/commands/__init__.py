"""The subcommands of ``analogsim``, one module each.

Each module has ``add_parser(sub)``, which adds its subparser and sets
``func`` to the function that runs it (returning the exit status).
"""

from __future__ import annotations

import importlib

__all__ = ["COMMANDS", "add_all"]

#: In the order `analogsim --help` lists them.
COMMANDS = ["run", "lint", "check", "scale", "tables", "reproduce"]


def add_all(sub) -> None:
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
