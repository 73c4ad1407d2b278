"""The command line: a thin layer over the library (one module per command
in :mod:`analogsim.cli.commands`).

Exit status: 0 success, 1 a finding (lint warnings, a failed check), 2 bad
input (one line per error, never a traceback), 3 an overload lamp lit in
``run --fail-on-overload``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from ..deadline import DEFAULT_SECONDS, deadline
from ..errors import AnalogsimError, DiagnosticsError
from ..io.files import allow_outside
from ..io.output import tracking_inputs

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    from .commands import add_all

    from .. import __version__

    parser = argparse.ArgumentParser(prog="analogsim", description="Emulate the REAC electronic analog computer.",
                                     epilog="`analogsim COMMAND --help` describes a command, with examples.")
    parser.add_argument("--version", action="version", version=f"analogsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    add_all(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        # the user's --allow-outside (analogsim.io.files); every file read is an input no output
        # may replace (analogsim.io.output); the command's wall-clock budget (analogsim.deadline);
        # numpy's overflow warnings silenced: every non-finite value that matters is reported by
        # the checks and run guards
        _check_profile(getattr(args, "profile", None))
        seconds = getattr(args, "timeout", None)
        with allow_outside(getattr(args, "allow_outside", False)), tracking_inputs(), \
                deadline(DEFAULT_SECONDS if seconds is None else seconds), np.errstate(all="ignore"):
            return args.func(args)
    except DiagnosticsError as err:
        for d in err.diagnostics:
            if d.severity == "error":
                print(d, file=sys.stderr)
        return 2
    except AnalogsimError as err:
        print(err, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader stopped reading (`analogsim run ... | head`): nothing more to say; the
        # interpreter's own flush at exit must not fail on the closed pipe either
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _check_profile(name) -> None:
    """``--profile NAME``, blamed on the option (not on the board's profile line) when unknown."""
    from ..errors import did_you_mean
    from ..machine.profiles import PROFILES

    if isinstance(name, str) and name not in PROFILES:
        raise AnalogsimError(f"--profile {name}: unknown machine profile{did_you_mean(name, PROFILES)}, "
                             f"expected one of: {', '.join(PROFILES)}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
