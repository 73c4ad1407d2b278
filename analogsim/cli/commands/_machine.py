"""Command-line pieces of the real machine: ``--nonideal``, ``--rep``."""

from __future__ import annotations

import csv
import json
import math
import sys

from ...errors import AnalogsimError

__all__ = ["add_nonideal", "parse_rep", "profile_of", "run_repetitive", "MAX_CYCLES", "MAX_PERIOD"]

#: Cycles of repetitive operation at most (each is a run of its own).
MAX_CYCLES = 10_000
#: The longest period of repetitive operation, machine seconds.
MAX_PERIOD = 1e9


def add_nonideal(p) -> None:
    p.add_argument(
        "--nonideal",
        action="append",
        metavar="NAME=VALUE",
        help="switch an imperfection of the real machine: NAME=off, NAME=on (the REAC's value), NAME=NUMBER, "
        "or off / on for all (names: docs/machine-profiles.md)",
    )


def profile_of(args, board):
    """The profile the command runs on: ``--profile`` (or the board's), changed by ``--nonideal``."""
    if not getattr(args, "nonideal", None):
        return args.profile
    from dataclasses import replace

    from ...verify.budget import resolve_profile
    from ...machine.effects import parse_nonideal

    prof = resolve_profile(board, args.profile)
    ni = parse_nonideal(args.nonideal, prof.nonideal)
    for name, needs in (("clipping", "clip"), ("dial", "pot_resolution"), ("fgen_segments", "fgen_max_segments")):
        if getattr(ni, name) and getattr(prof, needs) is None:
            raise AnalogsimError(f"--nonideal {name}=on: profile {prof.name} has no {needs.replace('_', ' ')} to use")
    return replace(prof, nonideal=ni)


def parse_rep(text: str) -> tuple[float, int, float]:
    """``PERIOD[:CYCLES[:RESET]]`` -> (period, cycles, reset); cycles default 10, reset 0."""
    parts = text.split(":")
    if not 1 <= len(parts) <= 3:
        raise AnalogsimError(f"--rep {text!r}: expected PERIOD[:CYCLES[:RESET]] (seconds, a count, seconds)")
    try:
        period = float(parts[0])
        cycles = int(parts[1]) if len(parts) > 1 else 10
        reset = float(parts[2]) if len(parts) > 2 else 0.0
    except ValueError:
        raise AnalogsimError(f"--rep {text!r}: expected PERIOD[:CYCLES[:RESET]] (seconds, a whole count, seconds)") from None
    if not (math.isfinite(period) and 0 < period <= MAX_PERIOD) or not 1 <= cycles <= MAX_CYCLES \
            or not (math.isfinite(reset) and 0 <= reset < period):
        raise AnalogsimError(
            f"--rep {text!r}: expected a positive period up to {MAX_PERIOD:g} s, 1 to {MAX_CYCLES} cycles and 0 <= RESET < PERIOD"
        )
    return period, cycles, reset


def run_repetitive(args, board, profile, params, freeze):
    """``run --rep``: repetitive operation, one sweep per cycle; returns the machine's record."""
    from ...io.files import write_output

    if args.until is not None or args.hold:
        raise AnalogsimError("--rep sets the operate time itself (PERIOD - RESET per cycle): drop --until and --hold")
    if getattr(args, "sweep", None):
        raise AnalogsimError("--rep and --sweep cannot be combined: sweep the param, or repeat one set-up")
    period, cycles, reset = parse_rep(args.rep)
    solver = {"method": args.method, "rtol": args.rtol, "atol": args.atol}
    for key in ("max_steps", "diverge"):  # (--timeout is the command's: analogsim.deadline)
        if getattr(args, key, None) is not None:
            solver[key] = getattr(args, key)
    machine = board.machine(profile=profile, params=params, freeze=freeze, samples=args.samples, **solver)
    sweeps = machine.repetitive(period, cycles, reset)
    record = machine.result()
    said = sys.stderr if args.json else sys.stdout  # stdout is the JSON's alone
    if args.csv:
        write_output(args.csv, "CSV file", lambda: _sweeps_csv(sweeps, args.csv, getattr(args, "machine_units", False)), reading=[args.board], option="--csv")
        print(f"wrote {args.csv}", file=said)
    if args.plot:
        from ...draw.scope import scope_display

        write_output(args.plot, "plot", lambda: scope_display(sweeps, args.plot), reading=[args.board], option="--plot")
        print(f"wrote {args.plot}", file=said)
    if args.json:
        print(json.dumps({
            "board": record.board_path,
            "profile": record.profile,
            "period": period,
            "reset": reset,
            "cycles": [s.to_dict() for s in sweeps],
            "overloads": [o.to_dict() for o in record.overloads],
            "notes": record.notes,
        }, indent=2))
        return record
    print(f"repetitive operation: {cycles} cycles of {period:g} s (IC {reset:g} s, OP {period - reset:g} s), "
          "each cycle's final values in problem units")
    for c, s in enumerate(sweeps, 1):
        finals = "  ".join(f"{name}={value:+.9g}" + (f" {s.units[name]}" if s.units.get(name) else "")
                           for name, value in s.final_problem.items())
        lamps = ", ".join(f"{o.element}@{o.time:.6g}s" for o in s.overloads) or "no overloads"
        print(f"  cycle {c:>3}: {finals}  {lamps}")
    for note in record.notes:
        print(f"note: {note}")
    return record


def _sweeps_csv(sweeps, path, machine_units: bool = False) -> None:
    """One row a sample of every cycle: the cycle, its machine time, the channels (problem
    units, ``x [m]``; with ``machine_units``, as the machine holds them)."""
    names = list(sweeps[0].traces) if sweeps else []
    from ...io.output import open_replacing

    with open_replacing(path, "w", "CSV file", newline="") as fh:
        writer = csv.writer(fh)
        heads = names if machine_units or not sweeps else [sweeps[0].column(n) for n in names]
        writer.writerow(["cycle", "t" if machine_units else "t [s]", *heads])
        for c, s in enumerate(sweeps, 1):
            values = s.traces if machine_units else s.problem_traces
            for i, t in enumerate(s.t):
                writer.writerow([c, repr(float(t)), *(repr(float(values[n][i])) for n in names)])
