"""The README: every command it shows runs as written (from a checkout's root: its
patchboards/ and examples/) and prints what it shows; its Python lines run too."""

from __future__ import annotations

import csv
import os
import re
import shutil

from analogsim.cli.tutorial import replay, steps

from tests.support import ROOT

README = ROOT / "README.md"


def _checkout(tmp_path):
    work = tmp_path / "clone"
    work.mkdir()
    for folder in ("patchboards", "examples"):
        shutil.copytree(ROOT / folder, work / folder)
    return work


def test_every_readme_command_runs_and_prints_what_it_shows(tmp_path):
    work = _checkout(tmp_path)
    done = replay(README, work)
    commands = [step.text for step, _ in done]
    shown = re.findall(r"(?:^\$ |^|&& )analogsim ", README.read_text(), re.M)  # every command line, in any block
    assert len(commands) == len(shown) == len([s for s in steps(README.read_text()) if s.kind == "command"]) >= 24
    assert "analogsim reproduce table1" in commands  # the quick start's
    # the files the lines write, where they say
    for name in ("msd.board", "sf/sf.board", "sf/sf.problem", "adj/adj.board", "adj/adj.problem", "damped.png",
                 "lorenz.csv", "lorenz.board", "ball.svg"):
        assert (work / name).is_file(), name
    assert any((work / "pictures").iterdir())
    header = next(csv.reader(open(work / "damped.csv")))
    assert header == ["t [s]", "problem_t [s]", "x [m]", "xdot [m/s]"]


def test_the_readmes_python_lines_run(tmp_path, monkeypatch):
    text = README.read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    work = _checkout(tmp_path)
    monkeypatch.chdir(work)
    scope: dict = {}
    exec(compile(code, str(README), "exec"), scope)  # the README's own lines, as a reader types them
    result, record = scope["result"], scope["record"]
    assert abs(result.final_problem["x"] - 0.5) < 1e-6 and result.overloads == []  # x = 0.5 cos t after one period
    assert os.path.getsize(work / "x.png") > 1000 and (work / "x.csv").read_text().startswith("t [s],problem_t [s],x [m]")
    assert abs(record.t[-1] - 4.0) < 1e-12  # OP 1 s, HOLD 2 s, OP 1 s
