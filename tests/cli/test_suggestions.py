"""Errors name what caused them: the option, not a board line; a near miss gets "did you mean"."""

from __future__ import annotations

import pytest

import analogsim
from analogsim.errors import did_you_mean

from tests.support import BOARDS

HARMONIC = BOARDS / "harmonic_oscillator.board"


def test_a_bad_until_is_blamed_on_the_option_not_the_board(cli):
    status, _, err = cli("run", HARMONIC, "--until", "-1")
    assert status == 2
    assert err.startswith("error: --until -1.0: expected a positive number of machine seconds")
    assert "harmonic_oscillator.board:" not in err
    with pytest.raises(analogsim.AnalogsimError) as caught:
        analogsim.load(HARMONIC).run(until=-1)
    assert str(caught.value) == "error: until=-1.0: expected a positive number of machine seconds (the operate time)"
    assert caught.value.line is None


def test_a_bad_profile_is_blamed_on_the_option(cli):
    status, _, err = cli("check", HARMONIC, "--profile", "reak")
    assert (status, err) == (2, "error: --profile reak: unknown machine profile (did you mean 'reac'?), expected one of: ideal, reac\n")


@pytest.mark.parametrize(
    "board, args, hint",
    [
        ("operate 1\nA1 itn x x ic=1\n", (), "unknown kind 'itn' (did you mean 'int'?), expected one of int (integrator),"),
        ("operate 1\nA1 int x xx ic=1\n", (), "reads net 'xx', which no element drives (did you mean 'x'?)"),
        ("operate 1\nparam gain = 0.5\nR1 ref r value=-1\nP1 pot p r k=gian\nA1 int x p ic=0\n", (),
         "unknown name 'gian' in expression 'gian' (did you mean 'gain'?)"),
        ("operate 1\nparam gain = 0.5\nR1 ref r value=-1\nP1 pot p r k=gain\nA1 int x p ic=0\n", ("--set", "gian=1"),
         "no param 'gian' (did you mean 'gain'?)"),
        ("operate 1\nparam gain = 0.5\nR1 ref r value=-1\nP1 pot p r k=gain\nA1 int x p ic=0\n", ("--freeze", "pp=1"),
         "--freeze pp: no such net (did you mean 'p'?)"),
    ],
)
def test_near_misses_on_a_board_get_a_suggestion(cli, tmp_path, board, args, hint):
    path = tmp_path / "b.board"
    path.write_text(board)
    status, _, err = cli("run", path, *args)
    assert status == 2 and hint in err, err


def test_near_misses_of_names_get_a_suggestion(cli, tmp_path):
    assert "no reproducible result 'tabel1' (did you mean 'table1'?)" in cli("reproduce", "tabel1")[2]
    assert "no demo 'lorentz' (did you mean 'lorenz'?)" in cli("demo", "lorentz")[2]
    assert "(did you mean 'finite_gain'?)" in cli("run", HARMONIC, "--nonideal", "finite_gian=on")[2]
    assert "--to dad: no such format (did you mean 'dda'?)" in cli("export", HARMONIC, "--to", "dad")[2]
    forward = BOARDS / "wind_filter_forward.problem"
    out = tmp_path / "a.board"
    assert "not a state of the problem (did you mean 'y'?)" in cli("adjoint", forward, "--input", "x", "--output", "yy", "-o", out)[2]
    (tmp_path / "st.board").write_text("operat 1\nR1 ref r\n")
    assert "unknown statement 'operat' (did you mean 'operate'?)" in cli("lint", tmp_path / "st.board")[1]


def test_the_closest_choice_wins_and_letters_break_ties():
    assert did_you_mean("itn", ["inv", "int"]) == " (did you mean 'int'?)"  # both 2/3 alike: int has its letters
    assert did_you_mean("zzz", ["int", "sum"]) == ""
