"""The command line's conventions: --version, python -m analogsim, every --help with
examples and its positional arguments described, check's times with their unit."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import analogsim
from analogsim.cli.commands import COMMANDS
from analogsim.cli.commands._help import EXAMPLES

from tests.support import BOARDS, ROOT

NAMES = [c.rstrip("_") for c in COMMANDS]


def test_version(cli, capsys):
    status, out, _ = cli("--version")
    assert status == 0 and out == f"analogsim {analogsim.__version__}\n"


def test_python_dash_m_analogsim_help():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "analogsim", "--help"], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0 and done.stdout.startswith("usage: analogsim")
    assert all(name in done.stdout for name in NAMES)


@pytest.mark.parametrize("command", NAMES)
def test_every_help_describes_its_positionals_and_ends_with_examples(cli, command):
    status, out, _ = cli(command, "--help")
    assert status == 0
    positional = out.split("positional arguments:\n", 1)[1].split("\n\n", 1)[0].splitlines()
    assert positional and all(len(line.split()) > 1 or line.startswith(" " * 10) for line in positional), positional
    tail = out.rsplit("examples:\n", 1)[1].splitlines()
    shown = [line.strip() for line in tail if line.startswith("  analogsim ")]
    assert 2 <= len(shown) <= 3 and shown == [line for line, _ in EXAMPLES[command]]


def test_check_says_where_with_the_problems_variable_and_unit(cli):
    status, out, _ = cli("check", BOARDS / "fig25_system_function_w0p1.board")
    assert status == 0
    hr = next(line for line in out.splitlines() if line.strip().startswith("Hr (Hr)"))
    assert " at h = " in hr and hr.endswith(" km") and "  " not in hr.strip()  # Hr has no unit: no double space


def test_every_example_runs_as_written_from_a_checkouts_root(tmp_path):
    import shutil

    from analogsim.cli.tutorial import replay

    for folder in ("patchboards", "examples"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    page = tmp_path / "examples.md"  # the examples, as a document the replay reads
    page.write_text("```sh\n" + "\n".join(f"{line}  # {what}" for lines in EXAMPLES.values() for line, what in lines) + "\n```\n")
    done = replay(page, tmp_path)
    assert len(done) == sum(map(len, EXAMPLES.values()))
