"""Shared fixtures: the repository's folders, and a runner for the command line."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout

import pytest

from analogsim.cli import main

from tests.support import BOARDS, ROOT  # noqa: F401  (kept for plugins that read them here)


@pytest.fixture
def cli():
    """Run ``analogsim ARGS...`` in-process; returns (status, stdout, stderr)."""

    def run(*args: str):
        out, err = io.StringIO(), io.StringIO()
        with redirect_stdout(out), redirect_stderr(err):
            try:
                status = main([str(a) for a in args])
            except SystemExit as exc:  # argparse
                status = exc.code
        return status, out.getvalue(), err.getvalue()

    return run


def pytest_terminal_summary(terminalreporter):
    """The size of the fuzz run (tests/fuzz/test_fuzz.py), whatever the output capture."""
    import sys

    fuzzing = sys.modules.get("tests.fuzz.fuzzing")
    counts = getattr(fuzzing, "COUNTS", None)
    if counts:
        kinds = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()) if k != "runs")
        total = sum(v for k, v in counts.items() if k != "runs")
        terminalreporter.write_line(
            f"fuzzed {total} inputs ({kinds}); `analogsim run` on {counts.get('runs', 0)} of them"
        )
    module = sys.modules.get("tests.fuzz.options")
    options = getattr(module, "COUNTS", None)
    if options:
        commands = ", ".join(f"{k} {v}" for k, v in sorted(options.items()))
        broken = module.BROKEN
        rules = ", ".join(f"{v} {k}" for k, v in sorted(broken.items())) if broken else "0 tracebacks, 0 over the budget"
        terminalreporter.write_line(f"fuzzed {sum(options.values())} option inputs ({commands}); {rules}")


@pytest.fixture(autouse=True)
def _no_figure_left_open():
    """Each test starts with no pyplot figure open (a panel or a plot a test kept for
    inspection is closed after it, so later tests do not inherit them)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
