"""`analogsim demo`."""

from __future__ import annotations

from ._common import add_timeout


def run(args) -> int:
    from ... import demos

    if args.name == "list":
        for demo in demos.DEMOS.values():
            print(f"{demo.name:<20} {demo.description}")
        return 0
    if args.plot:  # made (or refused) before the work
        from ...io.files import output_folder

        output_folder(args.plot, "pictures", "--plot")
    outcome = demos.run_demo(args.name, plot_dir=args.plot, profile=args.profile)
    print(outcome.to_text())
    return 0 if outcome.passed else 1


def add_parser(sub) -> None:
    p = sub.add_parser("demo", help="the gallery: run a demo board, check it, draw it (`demo list`)")
    p.add_argument("name", help="a demo's name, or `list`")
    p.add_argument("--plot", metavar="DIR", help="write the demo's computer diagram (SVG) and its picture (PNG) into DIR")
    p.add_argument("--profile", help="machine profile (default: the board's)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    p.set_defaults(func=run)
