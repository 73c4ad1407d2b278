"""`analogsim tables`."""

from __future__ import annotations


def run(args) -> int:
    from pathlib import Path

    from ...errors import AnalogsimError
    from ...netlist import load_board
    from ...io.resources import patchboards_dir, repo_root
    from ...scaling import stale_tables, write_tables

    boards = [Path(b) for b in args.boards] or sorted(patchboards_dir().glob("*.board"))
    root = repo_root()
    folder = Path(args.out) if args.out else (root / "scaling_tables" if root else Path("scaling_tables"))
    if root is None and not args.out and not args.check:  # not a checkout: the current folder is the user's
        raise AnalogsimError("tables: no patchboards/ here (this is not a checkout of analogsim); give --out DIR "
                             "for the folder the tables go in")
    if args.check:
        stale = stale_tables(boards, folder, load_board)
        for p in stale:
            if p.is_file():
                print(f"{p}: stale: differs from its board (run `analogsim tables`)")
            else:
                print(f"{p}: missing (run `analogsim tables`)")
        if not stale:
            print(f"{len(boards)} scaling tables up to date in {folder}")
        return 1 if stale else 0
    from ...io.files import output_folder

    output_folder(folder, "scaling tables", "--out" if args.out else None)  # made (or refused) before the work
    for p in write_tables(boards, folder, load_board):
        print(f"wrote {p}")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("tables", help="regenerate the scaling tables (or --check them)")
    p.add_argument("boards", nargs="*", help="boards (default: every board in patchboards/)")
    p.add_argument("--check", action="store_true", help="exit 1 naming every stale table")
    p.add_argument("--out", help="folder of the tables (default: scaling_tables/)")
    p.set_defaults(func=run)
