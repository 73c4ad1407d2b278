"""`analogsim panel`: drawn into a file headless, its bad input one line and exit 2."""

from __future__ import annotations

import pytest

from tests.support import BOARDS

DAMPED = BOARDS / "damped_oscillator.board"


def test_the_panel_is_drawn_into_a_file_with_its_knobs_turned(cli, tmp_path):
    import matplotlib.pyplot as plt

    out = tmp_path / "panel.png"
    open_before = plt.get_fignums()
    status, stdout, err = cli("panel", DAMPED, "--knob", "P2=1", "--xy", "x", "xdot", "--save", out)
    assert status == 0, err
    assert plt.get_fignums() == open_before  # (the figure closed once written)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "OVERLOAD A1 peak -1.437" in stdout


@pytest.mark.parametrize("args, message", [
    (["--knob", "P9=1"], "no knob 'P9'"),
    (["--knob", "P1"], "expected NAME=VALUE"),
    (["--knob", "P1=2"], "above 1"),
    (["--xy", "x", "zz"], "no channel 'zz'"),
    (["--rep", "0"], "--rep '0'"),
    (["--samples", "1"], "--samples"),
    (["--set", "nope=1"], "no param 'nope'"),
])
def test_bad_input_is_one_line_and_status_2(cli, tmp_path, args, message):
    status, _, err = cli("panel", DAMPED, *args, "--save", tmp_path / "p.png")
    assert status == 2
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_without_a_display_the_panel_says_how_to_draw_it(cli):
    status, _, err = cli("panel", DAMPED)  # (the tests run on Agg)
    assert status == 2 and "--save FILE" in err and len(err.strip().splitlines()) == 1
