"""`analogsim panel`: the machine's front panel, its pots as knobs in repetitive operation."""

from __future__ import annotations

from ...errors import AnalogsimError
from ...io.files import add_allow_outside, check_output, write_output
from ._common import count_option, load_any as _load_any
from ._machine import add_nonideal, parse_rep, profile_of


#: matplotlib's backends that draw only into files (no window).
_FILE_BACKENDS = frozenset({"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"})


def _interactive() -> bool:
    """Whether matplotlib's backend opens windows (Agg, chosen where there is no display, does not)."""
    import matplotlib

    return matplotlib.get_backend().lower() not in _FILE_BACKENDS


def run(args) -> int:
    from ...compile import parse_assignments
    from ...io.output import save_figure
    from ...runtime.guard import MAX_SAMPLES
    from ...runtime.panel import Panel

    count_option(args.samples, "--samples", "a whole number of samples", 2, MAX_SAMPLES)
    board = _load_any(args.board)
    if args.save:
        check_output(args.save, "panel picture")
    elif not _interactive():
        raise AnalogsimError("the panel needs a window and matplotlib has no display (backend "
                             "agg): run it where there is one (MPLBACKEND=TkAgg), or draw it to a file with --save FILE")
    period, reset = (parse_rep(args.rep)[::2]) if args.rep else (None, 0.0)
    panel = Panel(board, profile_of(args, board), params=parse_assignments(args.set, "set"), xy=args.xy,
                  period=period, reset=reset, samples=args.samples or 401)
    for item in args.knob or ():  # settings turned before the panel is shown (or saved)
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or number is None:
            raise AnalogsimError(f"--knob {item!r}: expected NAME=VALUE (a pot's designator or a param, a number)")
        panel.set(name.strip(), number)
    if args.save:
        try:
            write_output(args.save, "panel picture", lambda: save_figure(panel.figure, args.save, "panel picture"),
                         reading=[args.board], option="--save")
        finally:
            panel.close()
        print(f"wrote {args.save}: {panel.status()}")
        return 0
    panel.show()
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("panel", help="the front panel: a scope over one repetitive cycle, a knob per pot and param, "
                       "IC/OP/HOLD/REP, the overload lamps")
    p.add_argument("board", help="the board whose front panel to open (.board, a DDA program or a LUCIDAC configuration)")
    p.add_argument("--profile", help="machine profile (default: the board's); also chosen on the panel")
    add_nonideal(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="change a board param before the panel opens")
    p.add_argument("--knob", action="append", metavar="NAME=VALUE", help="turn a knob (a pot or a param) before the panel opens")
    p.add_argument("--xy", nargs=2, metavar=("X", "Y"), help="X-Y mode: channel Y against channel X (a phase portrait)")
    p.add_argument("--rep", metavar="PERIOD[:CYCLES[:RESET]]",
                   help="the repetitive period (machine seconds; default: the board's operate time) and IC time; CYCLES is unused")
    p.add_argument("--samples", type=int, help="samples of the trace per cycle (default 401)")
    p.add_argument("--save", metavar="FILE", help="draw the panel into FILE (PNG, SVG, PDF) instead of opening a window")
    add_allow_outside(p)
    p.set_defaults(func=run)
