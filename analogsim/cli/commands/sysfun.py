"""`analogsim sysfun`: the set-up that computes a problem's system function."""

from __future__ import annotations

from ._common import add_timeout

from ...io.files import check_writable, write_output
from ...io.output import write_text

import sys

from ...errors import AnalogsimError
from ._common import number_option, time_scale_option

#: The highest ``--omega``, rad per unit of the independent variable.
MAX_OMEGA = 1e6
#: How `--max` names the derivatives of H (both parts): H, H', H'' ...
_MAX_HELP = "maximum of a derivative of H, both parts: H=0.2, H'=0.05 (default: estimated)"


def _assignments(items, option: str) -> list[tuple[str, str]]:
    out = []
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise AnalogsimError(f"{option} {item!r}: expected NAME=VALUE")
        out.append((name.strip(), value.strip()))
    return out


def _maxima(items) -> dict[int, float]:
    from ...expr import parse_expr

    out = {}
    for name, value in _assignments(items, "--max"):
        base = name.rstrip("'")
        if base != "H":
            raise AnalogsimError(f"--max {name}={value}: expected H, H', H'' ... (one maximum for both parts)")
        order = len(name) - len(base)
        try:
            out[order] = parse_expr(value).value()
        except AnalogsimError as err:
            raise AnalogsimError(f"--max {name}={value}: {err.message}") from None
        number_option(out[order], f"--max {name}", "a finite maximum, problem units")
    return out


def _inits(items, env: dict[str, float]) -> dict[str, float]:
    from ...expr import parse_expr

    out = {}
    for name, value in _assignments(items, "--init"):
        try:
            out[name] = parse_expr(value).value(env)
        except AnalogsimError as err:
            raise AnalogsimError(f"--init {name}={value}: {err.message} (params of the problem and omega may be used)") from None
        number_option(out[name], f"--init {name}", "a finite initial value, problem units")
    return out


def run(args) -> int:
    from pathlib import Path

    from ...problem import load_problem
    from ...scaling.sysfun import system_function_board

    omega = number_option(args.omega, "--omega", f"a frequency above 0 and up to {MAX_OMEGA:g} rad per unit", 0.0, MAX_OMEGA, above=True)
    time_scale = time_scale_option(args.time_scale)
    source = load_problem(args.problem)
    out = Path(args.output)
    if out.suffix != ".board":
        raise AnalogsimError(f"-o {out}: a board file ends in .board")
    problem_out = out.with_suffix(".problem")
    if problem_out.resolve() == Path(args.problem).resolve():
        raise AnalogsimError(
            f"-o {out}: its problem file {problem_out} would overwrite the source problem; choose another board name"
        )
    for path, what in ((problem_out, "problem file"), (out, "board")):  # before anything is computed
        check_writable(path, what, [args.problem], "-o")
    env = {**source.params, "omega": omega}
    setup = system_function_board(
        source,
        omega,
        input=args.input,
        output=args.output_var,
        start=args.start,
        init=_inits(args.init, env),
        maxima=_maxima(args.max),
        time_scale=time_scale,
        problem_ref=problem_out.name,
        problem_path=str(problem_out),
    )
    write_output(problem_out, "problem file", lambda: write_text(problem_out, setup.problem_text), reading=[args.problem], option="-o")  # (analogsim.io.files)
    write_output(out, "board", lambda: write_text(out, setup.board_text), reading=[args.problem], option="-o")
    system = setup.sfp.system
    for w in setup.warnings:
        print(f"{args.problem}: warning: {w}", file=sys.stderr)
    unit = source.independent.unit
    print(f"wrote {problem_out}: equation (26) of {system.output} per {system.input} at omega = {args.omega:g}"
          f"{' rad/' + unit if unit else ''}, {setup.sfp.start_name} start")
    print(f"wrote {out} (time scale {setup.scaled.time_scale:g} {unit or 'units'} per machine second; "
          f"`analogsim check {out}` runs it against {problem_out.name})")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("sysfun", help="build the board that computes the system function of A(p,t) y = B(p,t) x")
    p.add_argument("problem", help="a .problem file: the output's eq linear in the output and the input")
    p.add_argument("--omega", type=float, required=True, help="frequency, rad per unit of the independent variable")
    p.add_argument("-o", "--output", required=True, help="the board to write (.board); its problem goes beside it (.problem)")
    p.add_argument("--input", help="the input: a variable, table or function (default: the other variable of the eq)")
    p.add_argument("--output-var", metavar="NAME", help="the output variable (default: the only one, or the one whose eq uses another)")
    p.add_argument("--start", choices=("zero", "frozen"), default="zero",
                   help="zero: input switched on at the start, system at rest (default); frozen: H = H_f, derivatives 0")
    p.add_argument("--init", action="append", metavar="NAME=EXPR",
                   help="replace one initial value (Hr, Hi, Hr', ...; problem units; params and omega may be used)")
    p.add_argument("--max", action="append", metavar="NAME=VALUE", help=_MAX_HELP)
    p.add_argument("--time-scale", type=float, help="problem units per machine second (default: chosen)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    p.set_defaults(func=run)
