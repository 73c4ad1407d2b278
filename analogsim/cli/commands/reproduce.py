"""`analogsim reproduce`."""

from __future__ import annotations

from ._common import add_timeout


def run(args) -> int:
    import json

    from ... import record
    from ...runtime.result import json_default

    if args.name == "list":
        import textwrap

        from ...record.text import WIDTH

        for name, (_, description) in record.REGISTRY.items():  # within the text's width, as the results are
            print(textwrap.fill(description, WIDTH, initial_indent=f"{name:<20} ", subsequent_indent=" " * 21))
        return 0
    if args.plot:  # made (or refused) before the work
        from ...io.files import output_folder

        output_folder(args.plot, "plots", "--plot")
    options = {key: value for key, value in (("seed", args.seed), ("members", args.members), ("sigma", args.sigma))
               if value is not None}
    if args.no_tolerances:
        options["tolerances"] = False
    rep = record.reproduce(args.name, plot_dir=args.plot, profile=args.profile or "ideal", **options)
    print(json.dumps(rep.to_dict(), indent=2, default=json_default) if args.json else rep.to_text())
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("reproduce", help="reproduce a historical result beside the record (`reproduce list`)")
    p.add_argument("name", help="a result name, or `list`")
    p.add_argument("--json", action="store_true", help="print one JSON object (its `rows` a list of objects)")
    p.add_argument("--plot", metavar="DIR", help="write the result's plots into DIR")
    p.add_argument("--profile", help="machine profile for the emulated runs (default ideal)")
    add_timeout(p)  # the command's wall-clock budget (analogsim.deadline)
    # the hand-set machines of `reproduce reac-column`
    p.add_argument("--seed", type=int, help="reac-column: the seed of the hand-set machines' draws (default 1)")
    p.add_argument("--members", type=int, help="reac-column: hand-set machines per set-up (default 200)")
    p.add_argument("--sigma", type=float,
                   help="reac-column: the rows' setting error in dial units, instead of the fitted one")
    p.add_argument("--no-tolerances", action="store_true",
                   help="reac-column: the ideal machine with exact dials; only the setting error")
    p.set_defaults(func=run)
