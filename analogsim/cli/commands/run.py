"""`analogsim run`."""

from __future__ import annotations

import math
import sys

import numpy as np

from ...errors import AnalogsimError
from ...io.files import add_allow_outside, check_writable, write_output
from ...runtime.footprint import MEMORY_FRACTION

from ._common import add_timeout, budgets_epilog, count_option, number_option
from ._common import load_any as _load_any
from ._machine import add_nonideal, profile_of, run_repetitive
from ._study import add_study_options, study_options


#: The longest run the options may ask for, machine seconds.
MAX_UNTIL = 1e9
#: The largest divergence level, machine units (its square must stay a number).
MAX_DIVERGE = 1e100


def _parse_holds(items) -> list[tuple[float, float]]:
    holds = []
    for item in items or ():
        at, sep, dur = item.partition(":")
        try:
            hold = (float(at), float(dur))
        except ValueError:
            raise AnalogsimError(f"--hold {item!r}: expected AT:DURATION in machine seconds") from None
        if not sep or not all(math.isfinite(v) and 0 <= v <= MAX_UNTIL for v in hold):
            raise AnalogsimError(f"--hold {item!r}: expected AT:DURATION, two finite machine seconds from 0 to {MAX_UNTIL:g}")
        holds.append(hold)
    return holds


def _check_options(args) -> None:
    """The numbers of the options, each where it is read: finite and in range (one error naming it)."""
    from ...runtime.guard import MAX_SAMPLES

    number_option(args.until, "--until", f"a positive number of machine seconds up to {MAX_UNTIL:g}", 0.0, MAX_UNTIL, above=True)
    count_option(args.samples, "--samples", "a whole number of samples", 2, MAX_SAMPLES)
    number_option(args.diverge, "--diverge", f"a level in machine units from 0 (never) to {MAX_DIVERGE:g}", 0.0, MAX_DIVERGE)


def run(args) -> int:
    from ...compile import parse_assignments

    _check_options(args)  # (--samples 0 is refused there, not taken for "the default")
    board = _load_any(args.board)
    for path, what, option in ((args.csv, "CSV file", "--csv"), (args.plot, "plot", "--plot")):  # refused before the run
        if path:
            check_writable(path, what, [args.board], option)
    args.profile = profile_of(args, board)  # with --nonideal: the real machine changed (commands/_machine.py)
    batch = [flag for flag, on in (("--sweep", args.sweep), ("--ensemble", args.ensemble is not None)) if on]
    single = [flag for flag, on in (("--csv", args.csv), ("--plot", args.plot), ("--hold", args.hold), ("--freeze", args.freeze), ("--rep", args.rep)) if on]
    if len(batch) > 1:
        raise AnalogsimError("--sweep and --ensemble do not go together: a batched run is a sweep or an ensemble")
    if batch and single:
        raise AnalogsimError(
            f"{batch[0]} and {', '.join(single)} do not go together: {', '.join(single)} "
            f"{'are' if len(single) > 1 else 'is'} for a single run (a batch prints its table, or gives --json)"
        )
    if args.traces and not args.json:
        raise AnalogsimError("--traces is a part of --json: give --json --traces (or --csv FILE for a table of every sample)")
    if args.traces and args.rep:
        raise AnalogsimError("--traces and --rep do not go together: --rep --csv FILE writes every sample of every cycle")
    if args.machine_units and not args.csv:
        raise AnalogsimError("--machine-units says what --csv writes: give it with --csv FILE")
    if args.rep:  # repetitive operation
        record = run_repetitive(args, board, args.profile, parse_assignments(args.set, "set"), parse_assignments(args.freeze, "freeze"))
    elif args.sweep:
        record = _sweep(args, board, parse_assignments(args.set, "set"))
    elif args.ensemble is not None:
        record = _ensemble(args, board, parse_assignments(args.set, "set"))
    else:
        record = _single(args, board)
    # for scripts and CI: a lit lamp is a failure when asked (exit 3, docs/reliability.md)
    return OVERLOAD_STATUS if args.fail_on_overload and record.overloads else 0


#: The exit status of ``run --fail-on-overload`` when a lamp lit.
OVERLOAD_STATUS = 3


def final_lines(result) -> list[str]:
    """A single run's last values: problem units first, machine units beside them."""
    when = f"t = {result.t_end:g} s"
    if not result.time_is_machine_time:
        when += f" (problem time {result.problem_t_end:g}{_unit(result.time_unit)})"
    lines = [f"final values at {when}:"]
    problem = result.final_problem
    for name, value in result.final.items():
        shown = f"{problem[name]:+.6g}{_unit(result.units.get(name, ''))}"
        lines.append(f"{name:>12} = {shown:<18} ({value:+.6g} MU)")
    return lines


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _single(args, board):
    from ...compile import parse_assignments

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
        max_steps=args.max_steps,  # the run guards (analogsim.runtime.guard)
        diverge=args.diverge,
    )
    said = sys.stderr if args.json else sys.stdout  # stdout is the JSON's alone
    if args.csv:  # outputs only where the user said, failures as one line (analogsim.io.files)
        write_output(args.csv, "CSV file", lambda: result.to_csv(args.csv, machine_units=args.machine_units),
                     reading=[args.board], option="--csv")
        print(f"wrote {args.csv}", file=said)
    if args.plot:
        write_output(args.plot, "plot", lambda: result.plot(args.plot), reading=[args.board], option="--plot")
        print(f"wrote {args.plot}", file=said)
    if args.json:
        print(result.to_json(traces=args.traces))
    else:
        print("\n".join(final_lines(result)))
        for over in result.overloads:
            print(over)
        if not result.overloads:
            print("no overloads")
        for note in result.notes:
            print(f"note: {note}")
    for over in result.overloads if args.json else ():
        print(over, file=sys.stderr)
    return result


def _sweep(args, board, params):
    from ...runtime.sweep import parse_sweep, sweep_board

    name, values = parse_sweep(args.sweep)
    with study_options(args) as study:  # blocks, workers, a cluster (commands/_study.py)
        result = sweep_board(
            board, name, values, until=args.until, profile=args.profile, params=params,
            samples=args.samples or 1001, progress=not args.quiet, memory=args.memory,
            method=args.method, rtol=args.rtol, atol=args.atol,
            max_steps=args.max_steps, diverge=args.diverge,  # the run guards (analogsim.runtime.guard)
            **study,
        )
    if args.json:
        print(result.to_json(traces=args.traces))
    else:
        units = "  ".join(f"{c} [{result.units.get(c) or '1'}]" for c in result.final)
        print(f"final values at t = {result.t_end:g} s, problem units: {units}")
        final = result.final_problem
        for j, v in enumerate(result.values):
            finals = "  ".join(f"{c}={final[c][j]:+.6g}" for c in result.final)
            lamps = ", ".join(f"{o.element}@{o.time:.6g}s" for o in result.overloads_of(j)) or "no overloads"
            print(f"{name}={v:<12g} {finals}  {lamps}")
    return result


def _ensemble(args, board, params):
    import json

    from ...runtime.ensemble import run_ensemble

    with study_options(args) as study:  # blocks, workers, a cluster (commands/_study.py)
        result = run_ensemble(
            board, args.ensemble, until=args.until, profile=args.profile, params=params,
            samples=args.samples, progress=not args.quiet, memory=args.memory,
            method=args.method, rtol=args.rtol, atol=args.atol,
            max_steps=args.max_steps, diverge=args.diverge,  # the run guards (analogsim.runtime.guard)
            **study,
        )
    final = {
        name: {"mean": float(result.mean(name)[-1]), "std": float(np.sqrt(result.variance(name)[-1])), "unit": result.units[name]}
        for name in result.scales
    }
    if args.json:
        print(json.dumps({**result.to_dict(traces=args.traces), "final": final}, indent=2))
        return result
    print(f"ensemble of {result.members} members, at t = {result.t[-1]:g} s (problem units):")
    for name, f in final.items():
        unit = f" {f['unit']}" if f["unit"] else ""
        print(f"{name:>12}: mean {f['mean']:+.6g}{unit}, standard deviation {f['std']:.6g}{unit}")
    lit = sorted({o.member for o in result.overloads})
    for over in result.overloads[:10]:
        print(over)
    if len(result.overloads) > 10:
        print(f"... {len(result.overloads) - 10} more overloads")
    print(f"{len(lit)} of {result.members} members overloaded" if lit else "no overloads")
    for note in result.notes:
        print(f"note: {note}")
    return result


def add_parser(sub) -> None:
    import argparse

    p = sub.add_parser("run", help="run a board: IC, then OP (with optional HOLDs)", epilog=budgets_epilog(),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("board", help="a board (.board), a DDA program (.dda) or a LUCIDAC configuration (.json)")
    p.add_argument("--until", type=float, help="machine seconds of OP (default: the board's operate time)")
    p.add_argument("--profile", help="machine profile: ideal, reac (default: the board's)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param")
    p.add_argument("--freeze", action="append", metavar="NET=VALUE", help="hold a net at a value")
    p.add_argument("--hold", action="append", metavar="AT:DURATION", help="HOLD mode at machine time AT for DURATION s")
    p.add_argument("--samples", type=int, help="samples over the run (default 1001)")
    p.add_argument("--method", help="solve_ivp method (default DOP853)")
    p.add_argument("--rtol", type=float, help="relative tolerance (default 1e-10)")
    p.add_argument("--atol", type=float, help="absolute tolerance, machine units (default 1e-12)")
    p.add_argument("--csv", help="write the channels to a CSV file")
    p.add_argument("--plot", help="draw a strip chart (PNG/SVG/PDF)")
    p.add_argument("--machine-units", action="store_true",
                   help="--csv in machine units (columns t, then each channel) instead of problem units")
    p.add_argument("--json", action="store_true", help="print one JSON object (final values, units, scales, overloads)")
    p.add_argument("--traces", action="store_true", help="with --json: every sample, in problem and machine units")
    p.add_argument("--fail-on-overload", action="store_true",
                   help=f"exit with status {OVERLOAD_STATUS} when an overload lamp lit (for scripts and CI)")
    p.add_argument("--sweep", metavar="NAME=START:STOP:N", help="run once per value of a param, the members side by side in blocks")
    p.add_argument("--ensemble", type=int, metavar="MEMBERS", help="a Monte Carlo ensemble: every noise generator a record per member, the members side by side in blocks")
    add_study_options(p)  # --keep-members, --workers, --scheduler, --block, --chunk
    p.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    p.add_argument("--memory", metavar="AMOUNT", help=f"memory budget of a sweep or an ensemble, e.g. 2G or 512M (default "
                   f"{MEMORY_FRACTION:g} of the machine's memory; 0: none); a study beyond it is refused up front with its estimate")
    # the run guards (docs/reliability.md)
    p.add_argument("--max-steps", type=int, metavar="N", help="solver steps a run may take (default: the profile's, below; 0: no limit)")
    p.add_argument("--diverge", type=float, metavar="LEVEL", help="machine units at which an integrator has diverged (default 1e6; 0: never)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    # the real machine (docs/machine-profiles.md)
    add_nonideal(p)
    p.add_argument("--rep", metavar="PERIOD[:CYCLES[:RESET]]", help="repetitive operation: CYCLES (default 10) of IC for RESET s (default 0), then OP to PERIOD s")
    add_allow_outside(p)
    p.set_defaults(func=run)
