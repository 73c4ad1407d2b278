"""Replaying ``docs/tutorial.md`` and the README: every file they write, every command they run.

A document is written so that it can be replayed, line by line:

* a fenced block after ``<!-- file: NAME -->`` is a file the reader writes
  (written into the work folder, replacing any earlier version);
* a fenced block after ``<!-- output: NAME -->`` is what a command wrote into
  the file NAME (compared with it, exactly);
* a ``console`` block holds commands (``$ analogsim ...``), each followed by
  the lines it prints (stdout or stderr).  A command must exit with status 0
  and print every line shown, in any order among the lines it prints; numbers
  are compared to 6 significant digits, the rest of the line exactly, and
  ``...`` stands for anything (figures that depend on the solver's last digits);
* a command's comment (``# ...``) is not passed to it; a comment that says
  ``exits N`` expects exit status N instead of 0; arguments with ``*`` are
  expanded as a shell would (``patchboards/*``);
* a ``sh`` block holds commands without their output (the README's quick
  start): its ``analogsim`` commands are run (joined by ``&&`` or one a line),
  the others (``pip install``, ``python -m pytest``) are the reader's set-up.

The commands run in-process (:func:`analogsim.cli.main`), in the work folder.
"""

from __future__ import annotations

import io
import math
import os
import re
import shlex
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AnalogsimError, Location
from ..io.output import write_text

__all__ = ["Step", "steps", "replay", "TutorialError"]

_BLOCK = re.compile(r"(?:<!-- (?P<what>file|output): (?P<name>[^ ]+) -->\s*\n)?```(?P<info>[^\n]*)\n(?P<body>.*?)^```", re.S | re.M)
_EXITS = re.compile(r"#.*?\bexits (\d+)\b")
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


class TutorialError(AnalogsimError):
    """A step of the tutorial that does not do what the tutorial says."""


@dataclass
class Step:
    kind: str  # "file", "output" or "command"
    line: int  # where it is in the tutorial
    name: str = ""  # the file written or compared
    text: str = ""  # the file's text, or the command
    expected: list[str] = field(default_factory=list)  # lines a command prints


def steps(markdown: str) -> list[Step]:
    """The steps of a tutorial, in order."""
    out: list[Step] = []
    for m in _BLOCK.finditer(markdown):
        line = markdown.count("\n", 0, m.start("body"))
        body = m.group("body")
        if m.group("what"):
            out.append(Step(m.group("what"), line, m.group("name"), body))
        elif m.group("info").strip() == "console":
            for offset, row in enumerate(body.splitlines()):
                if row.startswith("$ "):
                    out.append(Step("command", line + offset + 1, text=row[2:].strip()))
                elif row.strip() and out and out[-1].kind == "command":
                    out[-1].expected.append(row)
        elif m.group("info").strip() == "sh":
            for offset, row in enumerate(body.splitlines()):
                out += [Step("command", line + offset + 1, text=part.strip())
                        for part in row.split("&&") if part.strip().startswith("analogsim ")]
    return out


def _argv(command: str, folder: Path) -> list[str]:
    """A command's words, its comment dropped and ``*`` patterns expanded in ``folder``."""
    argv = []
    for word in shlex.split(command, comments=True):
        matches = sorted(str(p.relative_to(folder)) for p in folder.glob(word)) if "*" in word else []
        argv += matches or [word]
    return argv


@contextmanager
def _inside(folder: Path):
    here = Path.cwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(here)


def _same(expected: str, actual: str) -> bool:
    """Whether two printed lines agree: the same words, numbers to 6 significant
    digits; ``...`` in the tutorial's line stands for anything."""
    if "..." in expected:
        pattern = ".*".join(re.escape(" ".join(part.split())) for part in expected.split("..."))
        return re.fullmatch(pattern, " ".join(actual.split())) is not None
    if _NUMBER.sub("#", expected).split() != _NUMBER.sub("#", actual).split():
        return False
    for a, b in zip(_NUMBER.findall(expected), _NUMBER.findall(actual)):
        x, y = float(a), float(b)
        if not math.isclose(x, y, rel_tol=1e-6, abs_tol=1e-12):
            return False
    return True


def replay(tutorial: Path, folder: Path) -> list[tuple[Step, str]]:
    """Replay ``tutorial`` in ``folder``; returns each command step with what it printed.

    Raises :class:`TutorialError` (naming the tutorial's line) at the first step
    that does not do what the tutorial says."""
    from . import main

    text = Path(tutorial).read_text(encoding="utf-8")
    done: list[tuple[Step, str]] = []
    folder.mkdir(parents=True, exist_ok=True)
    for step in steps(text):
        where = Location(str(tutorial), step.line)
        target = folder / step.name
        if step.kind == "file":
            write_text(target, step.text)
            continue
        if step.kind == "output":
            got = target.read_text(encoding="utf-8") if target.is_file() else None
            if got != step.text:
                raise TutorialError(f"{step.name} is not what the tutorial shows; it reads:\n{got}", where)
            continue
        argv = _argv(step.text, folder)
        if argv[:1] != ["analogsim"]:
            raise TutorialError(f"command {step.text!r}: the tutorial runs only `analogsim` commands", where)
        out, err = io.StringIO(), io.StringIO()
        with _inside(folder), redirect_stdout(out), redirect_stderr(err):
            try:
                status = main(argv[1:])
            except SystemExit as exc:  # argparse
                status = exc.code
        printed = out.getvalue() + err.getvalue()
        exits = _EXITS.search(step.text)
        if status != (int(exits.group(1)) if exits else 0):
            raise TutorialError(f"`{step.text}` exited with status {status}:\n{printed}", where)
        lines = printed.splitlines()
        for want in step.expected:
            match = next((i for i, have in enumerate(lines) if _same(want, have)), None)
            if match is None:
                raise TutorialError(f"`{step.text}` did not print {want.strip()!r}; it printed:\n{printed}", where)
            lines.pop(match)
        done.append((step, printed))
    return done
