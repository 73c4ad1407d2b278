"""`analogsim import`: a DDA program or LUCIDAC configuration written as a board."""

from __future__ import annotations

import sys

from ...errors import AnalogsimError
from ...io.files import check_writable, write_output
from ...io.output import write_text
from ...io.formats import formats


def run(args) -> int:
    from pathlib import Path

    from ...check import check_board, errors_of
    from ...errors import DiagnosticsError
    from ...interop import fit_profile, load_circuit

    out = Path(args.output)
    if out.suffix != ".board":
        raise AnalogsimError(f"-o {out}: a board file ends in .board")
    check_writable(out, "board", [args.file], "-o")  # before the netlist is read and patched
    board = load_circuit(args.file, fmt=args.format, profile=args.profile)
    if args.profile:
        fit_profile(board, args.profile)
    diags = check_board(board)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    for d in diags:
        print(d, file=sys.stderr)
    write_output(out, "board", lambda: write_text(out, board.write()), reading=[args.file], option="-o")  # one-line errors (analogsim.io.files)
    channels = ", ".join(ch.name for ch in board.channels) or "none"
    print(f"wrote {out} ({len(board.elements)} elements; channels {channels})")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("import", help="write a DDA program or LUCIDAC configuration (JSON) as a board")
    p.add_argument("file", help="a traditional DDA program (.dda) or a LUCIDAC circuit configuration (.json)")
    p.add_argument("-o", "--output", required=True, help="the board to write (.board)")
    p.add_argument(
        "--format",
        choices=[f.name for f in formats() if f.imported],
        help="the file's format (default: by extension, else by content)",
    )
    p.add_argument("--profile", help="the machine to patch it for (default ideal); refused if it has too few elements")
    p.set_defaults(func=run)
