"""`analogsim adjoint`."""

from __future__ import annotations

from ._common import add_timeout

from ...io.files import check_writable, write_output
from ...io.output import write_text

import sys

from ...errors import AnalogsimError
from ._common import number_option, time_scale_option


def run(args) -> int:
    import os
    from pathlib import Path

    from ...analysis.adjoint import adjoint_problem
    from ...problem import load_problem
    from ...scaling.adjoint_board import adjoint_board

    intensity = number_option(args.intensity, "--intensity", "a positive finite noise intensity", 0.0, above=True)
    time_scale = time_scale_option(args.time_scale)
    out = Path(args.output)
    if out.suffix != ".board":
        raise AnalogsimError(f"-o {out}: a board file ends in .board")
    target = Path(args.problem_out) if args.problem_out else out.with_suffix(".problem")
    if target.suffix != ".problem":
        raise AnalogsimError(f"--problem-out {target}: a problem file ends in .problem")
    if target.resolve() == Path(args.problem).resolve():
        raise AnalogsimError(
            f"{target}: the adjoint problem would overwrite the forward problem; name the board differently "
            "or give --problem-out"
        )
    check_writable(target, "problem file", [args.problem], "--problem-out" if args.problem_out else "-o")  # before computing
    check_writable(out, "board", [args.problem], "-o")
    forward = load_problem(args.problem)
    adjoint = adjoint_problem(forward, args.input, args.output_var, intensity=intensity, path=str(target))
    ref = os.path.relpath(target.resolve(), out.resolve().parent)
    patched = adjoint_board(adjoint, time_scale=time_scale, problem_ref=ref)
    write_output(target, "problem file", lambda: write_text(target, adjoint.text), reading=[args.problem],
                 option="--problem-out" if args.problem_out else "-o")  # (analogsim.io.files)
    write_output(out, "board", lambda: write_text(out, patched.text), reading=[args.problem], option="-o")
    for w in (*adjoint.system.warnings, *patched.warnings):
        print(f"{args.problem}: warning: {w}", file=sys.stderr)
    if ref.startswith(".."):
        print(f"{out}: warning: its problem {ref} lies outside the board's folder; the board is read only with --allow-outside", file=sys.stderr)
    t1 = adjoint.names.t1
    print(f"wrote {out} and {target} (time scale {patched.time_scale:g} {forward.independent.unit or 'units'} "
          f"per machine second; output instant: --set {t1}=VALUE, default {adjoint.t_top:g})")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "adjoint",
        help="the adjoint board (weighting function, variance) of a linear problem driven by white noise",
        description="Derive the adjoint of a linear time-varying problem in state-space form, s' = A(t) s + B(t) x, "
        "with one white-noise input x (a table or function of the problem, whose values are not used) and one "
        "output (a state), and patch it: one run per output instant t1 (a board param) gives the weighting "
        "function g(t1, tau) and, in an integrator, the variance of the output at t1 for the noise switched on "
        "at the problem's start.  Writes the board and, beside it, the adjoint problem it is checked against.",
    )
    p.add_argument("problem", help="the forward problem (.problem), in state-space form")
    p.add_argument("--input", required=True, metavar="NAME", help="the table or function that is the white-noise input")
    p.add_argument("--output", dest="output_var", required=True, metavar="STATE", help="the output: a state (y, or y' below its order)")
    p.add_argument("-o", dest="output", required=True, metavar="BOARD", help="the board to write (.board)")
    p.add_argument("--problem-out", metavar="FILE", help="the adjoint problem to write (default: beside the board, .problem)")
    p.add_argument("--intensity", type=float, default=1.0, help="noise intensity Q, E[x(t)x(t')] = Q δ(t - t') (default 1)")
    p.add_argument("--time-scale", type=float, help="problem units per machine second (default: chosen)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    p.set_defaults(func=run)
