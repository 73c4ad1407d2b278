"""`analogsim draw`."""

from __future__ import annotations

from ...io.files import add_allow_outside, write_output
from ._common import load_any as _load_any


def run(args) -> int:
    from ...diagram import draw_board

    board = _load_any(args.board)
    layout = write_output(args.output, "diagram", lambda: draw_board(board, args.output, title=args.title))
    n, c, r = len(layout.placed), layout.columns, layout.rows
    print(f"wrote {args.output} ({n} element{'s' * (n != 1)} in {c} column{'s' * (c != 1)} and {r} row{'s' * (r != 1)})")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("draw", help="draw a board's computer diagram with the period's symbols (SVG, PNG, PDF)")
    p.add_argument("board")
    p.add_argument("-o", "--output", required=True, help="the diagram to write: FILE.svg, FILE.png or FILE.pdf")
    p.add_argument("--title", help="the title over the diagram (default: the board's title)")
    add_allow_outside(p)
    p.set_defaults(func=run)
