"""`analogsim potset`: POT-SET mode, each pot fed one machine unit and read back."""

from __future__ import annotations

from ...io.files import add_allow_outside
from ._common import load_any as _load_any
from ._machine import add_nonideal, profile_of


def run(args) -> int:
    import json

    from ...compile import parse_assignments
    from ...verify.budget import resolve_profile
    from ...runtime.potset import potset, potset_text

    board = _load_any(args.board)
    profile = resolve_profile(board, profile_of(args, board))
    rows = potset(board, profile, params=parse_assignments(args.set, "set"))
    if args.json:
        print(json.dumps({"board": board.path, "profile": profile.name, "pots": rows}, indent=2))
    else:
        print(potset_text(rows, board, profile))
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("potset", help="POT-SET mode: every pot fed one machine unit, its dial and loaded output listed")
    p.add_argument("board", help="a board (.board), a DDA program (.dda) or a LUCIDAC configuration (.json)")
    p.add_argument("--profile", help="machine profile (default: the board's)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param")
    add_nonideal(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_allow_outside(p)
    p.set_defaults(func=run)
