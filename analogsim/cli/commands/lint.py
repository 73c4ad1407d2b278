"""`analogsim lint`."""

from __future__ import annotations

from ...errors import AnalogsimError, Diagnostic, DiagnosticsError
from ...io.files import add_allow_outside
from ...io.formats import BOARD, format_for
from ._common import load_any as _load_any


def run(args) -> int:
    status = 0
    for path in args.files:
        diags = _lint_one(path, args.profile)
        for d in diags:
            print(d)
        if any(d.severity == "error" for d in diags):
            status = 2
        elif diags:
            status = max(status, 1)
    return status


def _lint_one(path: str, profile: str | None) -> list[Diagnostic]:
    fmt = format_for(path)
    if fmt is not None and fmt.makes != BOARD:  # a problem file, a data table beside the boards
        return _errors_of(fmt.read, path)
    try:
        board = _load_any(path)
        return board.lint(profile=profile)
    except DiagnosticsError as err:
        return err.diagnostics
    except AnalogsimError as err:
        return [Diagnostic("error", err.message, err.location)]


def _errors_of(read, path: str) -> list[Diagnostic]:
    """The one error of reading ``path`` with ``read`` (files with no warnings of their own)."""
    try:
        read(path)
    except AnalogsimError as err:
        return [Diagnostic("error", err.message, err.location)]
    return []


def add_parser(sub) -> None:
    p = sub.add_parser("lint", help="check boards, problem files and CSV tables; exit 0 clean, 1 warnings, 2 errors")
    p.add_argument("files", nargs="+", help="boards, problem files and CSV tables")
    p.add_argument("--profile", help="check against this profile instead of the board's")
    add_allow_outside(p)
    p.set_defaults(func=run)
