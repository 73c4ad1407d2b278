"""What the tests share: the repository's folders, board text, the command line's JSON."""

from __future__ import annotations

import functools
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BOARDS = ROOT / "patchboards"


def board_text(*lines: str) -> str:
    return "\n".join(lines) + "\n"


def run_json(cli, folder, text: str, *args: str):
    """``analogsim run`` on a board written from ``text``, with ``--json --quiet``; its JSON and stderr."""
    path = folder / "cli.board"
    path.write_text(text)
    status, out, err = cli("run", path, *args, "--json", "--quiet")
    assert status == 0, err
    return json.loads(out), err


@functools.cache
def laid_out(name: str):
    """The layout of the shipped board ``name``, made once for all the tests that only read it
    (a big board takes seconds to lay out)."""
    from analogsim.diagram import layout_board
    from analogsim.netlist import load_board

    return layout_board(load_board(BOARDS / f"{name}.board"))
