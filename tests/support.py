"""What the tests share: the repository's folders, board text, the command line's JSON."""

from __future__ import annotations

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
