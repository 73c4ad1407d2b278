"""`analogsim draw`."""

from __future__ import annotations

from ...errors import AnalogsimError, Location
from ._common import load_any as _load_any


def run(args) -> int:
    from ...diagram import draw_board

    board = _load_any(args.board)
    try:
        layout = draw_board(board, args.output, title=args.title)
    except OSError as err:  # (a name too long for the file system, a folder that cannot be made)
        raise AnalogsimError(f"cannot write the diagram (-o): {err.strerror or err}", Location(str(args.output))) from None
    n, c, r = len(layout.placed), layout.columns, layout.rows
    print(f"wrote {args.output} ({n} element{'s' * (n != 1)} in {c} column{'s' * (c != 1)} and {r} row{'s' * (r != 1)})")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("draw", help="draw a board's computer diagram with the period's symbols (SVG, PNG, PDF)")
    p.add_argument("board")
    p.add_argument("-o", "--output", required=True, help="the diagram to write: FILE.svg, FILE.png or FILE.pdf")
    p.add_argument("--title", help="the title over the diagram (default: the board's title)")
    p.set_defaults(func=run)
