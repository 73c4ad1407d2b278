"""`analogsim check`."""

from __future__ import annotations

from ...io.files import add_allow_outside
from ._common import add_timeout, budgets_epilog
from ._common import load_any as _load_any
from ._common import number_option
from ._machine import add_nonideal, profile_of


def run(args) -> int:
    from ...verify.compare import check_board
    from ...compile import parse_assignments

    number_option(args.tolerance, "--tolerance", "a pass mark in percent of full scale, above 0 and up to 100", 0.0, 100.0, above=True)
    board = _load_any(args.board)
    profile = profile_of(args, board)  # with --nonideal: the real machine changed
    if _real_machine(board, profile):  # the error budget: each imperfection alone (analogsim.verify.budget)
        from ...verify.budget import error_budget

        report = error_budget(board, profile=profile, params=parse_assignments(args.set, "set"), tolerance_pct=args.tolerance)
    else:
        report = check_board(board, profile=profile, params=parse_assignments(args.set, "set"), tolerance_pct=args.tolerance)
    if args.json:
        import json

        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(report.to_text())
    return 0 if report.passed else 1


def _real_machine(board, profile) -> bool:
    from ...verify.budget import resolve_profile

    return resolve_profile(board, profile).nonideal is not None


def add_parser(sub) -> None:
    import argparse

    p = sub.add_parser("check", help="compare a board with the exact solution of its problem (exit 1 if it fails)",
                       epilog=budgets_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("board", help="a board naming its problem file (`problem FILE.problem`)")
    p.add_argument("--profile", help="machine profile (default: the board's)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param (shared problem params follow)")
    p.add_argument("--tolerance", type=float, default=0.1, help="pass mark, percent of full scale (default 0.1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_nonideal(p)
    add_allow_outside(p)
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    p.set_defaults(func=run)
