"""docs/tutorial.md: every file it writes and every command it runs, replayed;
its figures against the closed form of the struck spring."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from analogsim.cli.tutorial import TutorialError, replay, steps

from tests.support import ROOT

TUTORIAL = ROOT / "docs" / "tutorial.md"


def test_the_tutorial_runs_as_written(tmp_path):
    done = replay(TUTORIAL, tmp_path)
    commands = [step.text for step, _ in done]
    assert commands[0] == "analogsim lint spring.problem"
    assert {"analogsim check spring.board", "analogsim draw spring.board -o spring.svg"} <= set(commands)
    assert len(commands) == len([s for s in steps(TUTORIAL.read_text()) if s.kind == "command"]) >= 7
    assert (tmp_path / "spring.svg").stat().st_size > 1000
    assert (tmp_path / "spring.png").stat().st_size > 1000


def test_the_tutorials_overload_is_where_the_closed_form_puts_it():
    # x = (v0 / wd) exp(-zeta w t) sin(wd t): it passes 0.1 m (one machine unit of the
    # first board) at t = 0.111329524 s, and swings out to 0.1725 m at 0.2956 s
    m, c, k, v0 = 2.0, 2.0, 50.0, 1.0
    w = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    wd = w * math.sqrt(1 - zeta**2)

    def x(t):
        return v0 / wd * math.exp(-zeta * w * t) * math.sin(wd * t)

    top = math.atan(wd / (zeta * w)) / wd
    text = TUTORIAL.read_text()
    assert f"at t={brentq(lambda t: x(t) - 0.1, 0, top, xtol=1e-14):.9f} s" in text
    assert f"|x| = {x(top):.4f}" in text
    # x at 6 s: problem units, and machine units of the first board (0.1 m) and the fixed one (0.25 m)
    assert f"x = {x(6.0):+.6g} m       ({x(6.0) / 0.1:+.6g} MU)" in text
    assert f"x = {x(6.0):+.6g} m       ({x(6.0) / 0.25:+.6g} MU)" in text


def test_a_tutorial_that_says_the_wrong_thing_fails_at_its_line(tmp_path):
    bad = tmp_path / "bad.md"
    bad.write_text(TUTORIAL.read_text().replace("(time scale 1 s per machine second)", "(time scale 2 s per machine second)", 1))
    with pytest.raises(TutorialError, match=r"bad.md:\d+: error: `analogsim scale spring.problem -o spring.board` did not print"):
        replay(bad, tmp_path / "work")


def test_the_tutorials_pictures_are_in_the_docs():
    from analogsim.cli.gallery import FIGURES, TUTORIAL_PICTURES

    text = TUTORIAL.read_text()
    for shown in TUTORIAL_PICTURES.values():
        assert f"]({FIGURES}/{shown})" in text
        assert (ROOT / "docs" / FIGURES / shown).is_file()
