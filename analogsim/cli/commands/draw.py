"""`analogsim draw`."""

from __future__ import annotations

from ...errors import AnalogsimError
from ...io.files import add_allow_outside, check_writable, write_output
from ._common import load_any as _load_any


def run(args) -> int:
    from ...diagram import DPI, draw_board, layout_board
    from ...diagram.figures import figures
    from ...diagram.geometry import geometry, write_geometry

    if not (args.output or args.geometry or args.stats):
        raise AnalogsimError("draw: nothing to do; give -o FILE, --geometry FILE.json or --stats")
    dpi = DPI if args.dpi is None else args.dpi
    if not 20 <= dpi <= 2400:
        raise AnalogsimError(f"--dpi {args.dpi:g}: expected a resolution from 20 to 2400 dots per inch")
    if args.geometry and not str(args.geometry).lower().endswith(".json"):
        raise AnalogsimError(f"--geometry {args.geometry}: the geometry is written as .json")
    for path, what, option in ((args.output, "diagram", "-o"), (args.geometry, "geometry", "--geometry")):
        if path:
            check_writable(path, what, [args.board], option)  # before the layout is computed
    board = _load_any(args.board)
    if args.output:
        layout = write_output(args.output, "diagram", lambda: draw_board(board, args.output, title=args.title, dpi=dpi), option="-o")
        n, c, r = len(layout.placed), layout.columns, layout.rows
        print(f"wrote {args.output} ({n} element{'s' * (n != 1)} in {c} column{'s' * (c != 1)} and {r} row{'s' * (r != 1)})")
    else:
        layout = layout_board(board, args.title)
    if args.geometry:
        write_output(args.geometry, "geometry", lambda: write_geometry(layout, args.geometry), option="--geometry")
        print(f"wrote {args.geometry}")
    if args.stats:
        print(figures(geometry(layout)).to_text())
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("draw", help="draw a board's computer diagram with the period's symbols (SVG, PNG, PDF)")
    p.add_argument("board", help="a board (.board), a DDA program (.dda) or a LUCIDAC configuration (.json)")
    p.add_argument("-o", "--output", help="the diagram to write: FILE.svg, FILE.png or FILE.pdf")
    p.add_argument("--title", help="the title over the diagram (default: the board's title)")
    p.add_argument("--dpi", type=float, default=None, help="the resolution of a PNG (default 200)")
    p.add_argument("--geometry", metavar="FILE.json", help="also write what is drawn (boxes, wires, junctions) in points of the sheet")
    p.add_argument("--stats", action="store_true", help="print the figures of the drawing: crossings, near-parallel runs, wires through boxes, bends, length")
    add_allow_outside(p)
    p.set_defaults(func=run)
