"""The command line: a thin layer over the library.

Exit status: 0 success, 1 a finding (lint warnings, a failed check), 2 bad
input (one line per error, never a traceback).
"""

from __future__ import annotations

import argparse
import sys

from .errors import AnalogsimError, Diagnostic, DiagnosticsError

__all__ = ["main", "build_parser"]


def _load_any(path: str):
    """A board from a file."""
    from .netlist import load_board

    return load_board(path)


def _parse_holds(items) -> list[tuple[float, float]]:
    holds = []
    for item in items or ():
        at, sep, dur = item.partition(":")
        try:
            holds.append((float(at), float(dur)))
        except ValueError:
            raise AnalogsimError(f"--hold {item!r}: expected AT:DURATION in machine seconds") from None
        if not sep:
            raise AnalogsimError(f"--hold {item!r}: expected AT:DURATION in machine seconds")
    return holds


def cmd_run(args) -> int:
    from .compile import parse_assignments

    board = _load_any(args.board)
    result = board.run(
        until=args.until,
        profile=args.profile,
        params=parse_assignments(args.set, "set"),
        freeze=parse_assignments(args.freeze, "freeze"),
        samples=args.samples,
        holds=_parse_holds(args.hold),
        method=args.method,
        rtol=args.rtol,
        atol=args.atol,
    )
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        result.plot(args.plot)
    if args.json:
        print(result.to_json())
    else:
        for name, value in result.final.items():
            print(f"{name:>12} = {value:+.9f}  (machine units, t = {result.t_end:g} s)")
        for over in result.overloads:
            print(over)
        if not result.overloads:
            print("no overloads")
    for over in result.overloads if args.json else ():
        print(over, file=sys.stderr)
    return 0


def cmd_lint(args) -> int:
    status = 0
    for path in args.files:
        diags = _lint_one(path, args.profile)
        for d in diags:
            print(d)
        if any(d.severity == "error" for d in diags):
            status = 2
        elif diags:
            status = max(status, 1)
    return status


def _lint_one(path: str, profile: str | None) -> list[Diagnostic]:
    if str(path).endswith(".problem"):
        return _lint_problem(path)
    try:
        board = _load_any(path)
        return board.lint(profile=profile)
    except DiagnosticsError as err:
        return err.diagnostics
    except AnalogsimError as err:
        return [Diagnostic("error", err.message, err.location)]


def cmd_check(args) -> int:
    from .compare import check_board
    from .compile import parse_assignments

    board = _load_any(args.board)
    report = check_board(board, profile=args.profile, params=parse_assignments(args.set, "set"), tolerance_pct=args.tolerance)
    if args.json:
        import json

        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(report.to_text())
    return 0 if report.passed else 1


def cmd_scale(args) -> int:
    import os
    from pathlib import Path

    from .problem import load_problem
    from .scaling.scaler import scale_problem

    problem = load_problem(args.problem)
    out = Path(args.output)
    if out.suffix != ".board":
        raise AnalogsimError(f"-o {out}: a board file ends in .board")
    ref = os.path.relpath(Path(args.problem).resolve(), out.resolve().parent)
    scaled = scale_problem(problem, time_scale=args.time_scale, problem_ref=ref)
    out.write_text(scaled.text)
    for w in scaled.warnings:
        print(f"{args.problem}: warning: {w}", file=sys.stderr)
    if ref.startswith(".."):
        print(f"{out}: warning: its problem {ref} lies outside the board's folder; `check` needs it beside the board", file=sys.stderr)
    print(f"wrote {out} (time scale {scaled.time_scale:g} {problem.independent.unit or 'units'} per machine second)")
    return 0


def cmd_tables(args) -> int:
    from pathlib import Path

    from .netlist import load_board
    from .resources import patchboards_dir, repo_root
    from .scaling import stale_tables, write_tables

    boards = [Path(b) for b in args.boards] or sorted(patchboards_dir().glob("*.board"))
    root = repo_root()
    folder = Path(args.out) if args.out else (root / "scaling_tables" if root else Path("scaling_tables"))
    if args.check:
        stale = stale_tables(boards, folder, load_board)
        for p in stale:
            print(f"{p}: stale: differs from its board (run `analogsim tables`)")
        if not stale:
            print(f"{len(boards)} scaling tables up to date in {folder}")
        return 1 if stale else 0
    for p in write_tables(boards, folder, load_board):
        print(f"wrote {p}")
    return 0


def cmd_reproduce(args) -> int:
    import json

    from . import record

    if args.name == "list":
        for name, (_, description) in record.REGISTRY.items():
            print(f"{name:<20} {description}")
        return 0
    if args.plot:
        from pathlib import Path

        Path(args.plot).mkdir(parents=True, exist_ok=True)
    rep = record.reproduce(args.name, plot_dir=args.plot, profile=args.profile or "ideal")
    print(json.dumps(rep.to_dict(), indent=2, default=_json_default) if args.json else rep.to_text())
    return 0


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def _lint_problem(path: str) -> list[Diagnostic]:
    from .problem import load_problem

    try:
        load_problem(path)
    except AnalogsimError as err:
        return [Diagnostic("error", err.message, err.location)]
    return []


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="analogsim", description="Emulate the REAC electronic analog computer.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run a board: IC, then OP (with optional HOLDs)")
    run.add_argument("board")
    run.add_argument("--until", type=float, help="machine seconds of OP (default: the board's operate time)")
    run.add_argument("--profile", help="machine profile: ideal, reac (default: the board's)")
    run.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param")
    run.add_argument("--freeze", action="append", metavar="NET=VALUE", help="hold a net at a value")
    run.add_argument("--hold", action="append", metavar="AT:DURATION", help="HOLD mode at machine time AT for DURATION s")
    run.add_argument("--samples", type=int, help="samples over the run (default 1001)")
    run.add_argument("--method", help="solve_ivp method (default DOP853)")
    run.add_argument("--rtol", type=float, help="relative tolerance (default 1e-10)")
    run.add_argument("--atol", type=float, help="absolute tolerance, machine units (default 1e-12)")
    run.add_argument("--csv", help="write the channels to a CSV file")
    run.add_argument("--plot", help="draw a strip chart (PNG/SVG/PDF)")
    run.add_argument("--json", action="store_true", help="print one JSON object")
    run.set_defaults(func=cmd_run)

    lint = sub.add_parser("lint", help="check boards; exit 0 clean, 1 warnings, 2 errors")
    lint.add_argument("files", nargs="+")
    lint.add_argument("--profile", help="check against this profile instead of the board's")
    lint.set_defaults(func=cmd_lint)

    check = sub.add_parser("check", help="compare a board with the exact solution of its problem (exit 1 if it fails)")
    check.add_argument("board")
    check.add_argument("--profile", help="machine profile (default: the board's)")
    check.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param (shared problem params follow)")
    check.add_argument("--tolerance", type=float, default=0.1, help="pass mark, percent of full scale (default 0.1)")
    check.add_argument("--json", action="store_true", help="print one JSON object")
    check.set_defaults(func=cmd_check)

    scale = sub.add_parser("scale", help="scale a problem into a runnable board")
    scale.add_argument("problem", help="a .problem file")
    scale.add_argument("-o", "--output", required=True, help="the board to write (.board)")
    scale.add_argument("--time-scale", type=float, help="problem units per machine second (default: chosen)")
    scale.set_defaults(func=cmd_scale)

    tables = sub.add_parser("tables", help="regenerate the scaling tables (or --check them)")
    tables.add_argument("boards", nargs="*", help="boards (default: every board in patchboards/)")
    tables.add_argument("--check", action="store_true", help="exit 1 naming every stale table")
    tables.add_argument("--out", help="folder of the tables (default: scaling_tables/)")
    tables.set_defaults(func=cmd_tables)

    rep = sub.add_parser("reproduce", help="reproduce a historical result beside the record (`reproduce list`)")
    rep.add_argument("name", help="a result name, or `list`")
    rep.add_argument("--json", action="store_true", help="print one JSON object (its `rows` a list of objects)")
    rep.add_argument("--plot", metavar="DIR", help="write the result's plots into DIR")
    rep.add_argument("--profile", help="machine profile for the emulated runs (default ideal)")
    rep.set_defaults(func=cmd_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except DiagnosticsError as err:
        for d in err.diagnostics:
            if d.severity == "error":
                print(d, file=sys.stderr)
        return 2
    except AnalogsimError as err:
        print(err, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
