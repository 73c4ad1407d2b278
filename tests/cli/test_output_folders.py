"""Output files and folders, one rule: missing folders made, refusals before any work, `wrote PATH`."""

from __future__ import annotations

import json
import os

import pytest

from tests.support import BOARDS


def test_missing_folders_are_made_and_every_file_is_said(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = cli("sysfun", BOARDS / "wind_shaping_filter.problem", "--omega", "0.1", "-o", "sf/sf.board")
    assert status == 0, err
    assert (tmp_path / "sf" / "sf.board").is_file() and (tmp_path / "sf" / "sf.problem").is_file()
    assert out.startswith("wrote sf/sf.problem") and "\nwrote sf/sf.board" in out
    status, out, err = cli("run", BOARDS / "harmonic_oscillator.board", "--until", "1", "--samples", "11",
                           "--csv", "a/b/x.csv", "--plot", "a/x.png")
    assert status == 0, err
    assert "wrote a/b/x.csv\n" in out and "wrote a/x.png\n" in out
    status, out, err = cli("run", BOARDS / "harmonic_oscillator.board", "--until", "1", "--samples", "11", "--csv", "j/x.csv", "--json")
    assert status == 0 and json.loads(out)["t_end"] == 1.0 and "wrote j/x.csv" in err  # stdout is the JSON's alone


@pytest.mark.parametrize(
    "args",
    [
        ("scale", BOARDS / "mass_spring_damper.problem", "-o", "afile/msd.board"),
        ("sysfun", BOARDS / "wind_shaping_filter.problem", "--omega", "0.1", "-o", "afile/sf.board"),
        ("adjoint", BOARDS / "wind_filter_forward.problem", "--input", "x", "--output", "y", "-o", "afile/adj.board"),
        ("draw", BOARDS / "bouncing_ball.board", "-o", "afile/ball.svg"),
        ("export", BOARDS / "harmonic_oscillator.board", "--to", "dda", "-o", "afile/h.dda"),
        ("run", BOARDS / "harmonic_oscillator.board", "--csv", "afile/x.csv"),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_any_work(cli, tmp_path, monkeypatch, args):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("a file, not a folder\n")
    status, out, err = cli(*args)
    assert status == 2 and out == "" and "afile' is not a folder" in err and len(err.splitlines()) == 1, err
    assert sorted(os.listdir(tmp_path)) == ["afile"]  # nothing computed, nothing written


@pytest.mark.parametrize("command", [("demo", "harmonic-oscillator"), ("reproduce", "euler")])
def test_a_plot_folder_with_a_file_in_the_way_is_one_line(cli, tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "pics").write_text("a file\n")
    status, out, err = cli(*command, "--plot", "pics")
    assert (status, out) == (2, "") and err == "pics: error: cannot make the folder for the " + (
        "pictures" if command[0] == "demo" else "plots") + " (--plot): a file is in the way\n"
