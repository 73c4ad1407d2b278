"""`analogsim scale`."""

from __future__ import annotations

from ._common import add_timeout

from ...io.files import check_writable, write_output
from ...io.output import write_text

import sys

from ...errors import AnalogsimError
from ._common import time_scale_option

def run(args) -> int:
    import os
    from pathlib import Path

    from ...problem import load_problem
    from ...scaling.scaler import scale_problem

    time_scale = time_scale_option(args.time_scale)
    problem = load_problem(args.problem)
    out = Path(args.output)
    if out.suffix != ".board":
        raise AnalogsimError(f"-o {out}: a board file ends in .board")
    check_writable(out, "board", [args.problem], "-o")  # before the scaler runs
    ref = os.path.relpath(Path(args.problem).resolve(), out.resolve().parent)
    scaled = scale_problem(problem, time_scale=time_scale, problem_ref=ref)
    write_output(out, "board", lambda: write_text(out, scaled.text), reading=[args.problem], option="-o")  # one-line errors (analogsim.io.files)
    for w in scaled.warnings:
        print(f"{args.problem}: warning: {w}", file=sys.stderr)
    if ref.startswith(".."):
        print(f"{out}: warning: its problem {ref} lies outside the board's folder; the board is read only with --allow-outside", file=sys.stderr)
    print(f"wrote {out} (time scale {scaled.time_scale:g} {problem.independent.unit or 'units'} per machine second)")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("scale", help="scale a problem into a runnable board")
    p.add_argument("problem", help="a .problem file")
    p.add_argument("-o", "--output", required=True, help="the board to write (.board)")
    p.add_argument("--time-scale", type=float, help="problem units per machine second (default: chosen)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    p.set_defaults(func=run)
