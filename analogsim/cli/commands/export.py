"""`analogsim export`: a file written in another format (a board as a DDA program ...)."""

from __future__ import annotations

from ...errors import AnalogsimError, did_you_mean
from ...io.files import add_allow_outside, check_writable, write_output
from ...io.output import write_text
from ...io.formats import formats, read_as, writable


def run(args) -> int:
    written = ", ".join(f.name for f in writable())
    target = next((f for f in formats() if f.name == args.to), None)
    if target is None:
        raise AnalogsimError(f"--to {args.to}: no such format{did_you_mean(args.to, [f.name for f in writable()])} "
                             f"(analogsim writes {written})")
    if target.write is None:
        raise AnalogsimError(f"--to {target.name}: analogsim reads {target.what}s but does not write them (it writes {written})")
    if args.output:
        check_writable(args.output, target.what, [args.board], "-o")  # before the board is read and translated
    source = read_as(args.board, target.makes)
    text = target.write(source, dt=args.dt)
    if args.output:
        write_output(args.output, target.what, lambda: write_text(args.output, text), reading=[args.board], option="-o")
        print(f"wrote {args.output}")
    else:
        print(text, end="")
    return 0


def add_parser(sub) -> None:
    names = ", ".join(f.name for f in formats())
    p = sub.add_parser("export", help="write a board or problem file in another format (--to)")
    p.add_argument("board", help="a board (or a DDA program or LUCIDAC configuration; a problem file for --to problem)")
    p.add_argument(
        "--to",
        required=True,
        metavar="FORMAT",
        help=f"the format to write: {', '.join(f.name for f in writable())} (of the formats {names})",
    )
    p.add_argument("-o", "--output", help="the file to write (default: standard output)")
    p.add_argument("--dt", type=float, default=1e-3, help="the DDA time step, machine seconds (default 0.001)")
    add_allow_outside(p)
    p.set_defaults(func=run)
