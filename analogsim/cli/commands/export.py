"""`analogsim export`: a board written as a traditional DDA program."""

from __future__ import annotations

from ...io.files import write_output

from ._common import load_any as _load_any


def run(args) -> int:
    from pathlib import Path

    from ...interop import write_dda

    board = _load_any(args.board)
    text = write_dda(board, dt=args.dt)
    if args.output:
        write_output(args.output, "DDA program", lambda: Path(args.output).write_text(text), reading=[args.board])  # (analogsim.io.files)
        print(f"wrote {args.output}")
    else:
        print(text, end="")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("export", help="write a board as a traditional DDA program")
    p.add_argument("board", help="a board (or a DDA program or LUCIDAC configuration)")
    p.add_argument("--to", required=True, choices=["dda"], help="the format to write")
    p.add_argument("-o", "--output", help="the file to write (default: standard output)")
    p.add_argument("--dt", type=float, default=1e-3, help="the DDA time step, machine seconds (default 0.001)")
    p.set_defaults(func=run)
