"""The subcommands of ``analogsim``, one module each.

Each module has ``add_parser(sub)``, which adds its subparser and sets
``func`` to the function that runs it (returning the exit status).
"""

from __future__ import annotations

import importlib

__all__ = ["COMMANDS", "add_all"]

#: In the order `analogsim --help` lists them.
COMMANDS = ["run", "lint", "check", "scale", "tables", "reproduce", "sysfun"]
COMMANDS += ["import_", "export"]  # netlists of other machines (analogsim/interop); `import_` is the `import` command
COMMANDS += ["adjoint"]  # adjoint boards of linear problems driven by white noise (analysis/adjoint.py)
COMMANDS += ["potset"]  # POT-SET mode of the real machine (analogsim/machine/potset.py)
COMMANDS += ["draw", "demo"]  # computer diagrams (analogsim/diagram), the demo gallery (analogsim/demos)
COMMANDS += ["panel"]  # the front panel: knobs in repetitive operation (analogsim/runtime/panel.py, draw/panel.py)


def add_all(sub) -> None:
    from ._help import add_examples

    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
        command = name.rstrip("_")
        add_examples(sub.choices[command], command)  # every --help ends with examples
