"""Scaling tables: up to date on main, stale when a board changes."""

from __future__ import annotations

import shutil

from analogsim.netlist import load_board
from analogsim.scaling import scaling_table

from tests.support import BOARDS, ROOT


def test_tables_check_passes_on_main(cli):
    status, out, err = cli("tables", "--check")
    assert status == 0, out + err


def test_editing_a_pot_makes_its_table_stale(cli, tmp_path):
    boards, tables = tmp_path / "boards", tmp_path / "tables"
    shutil.copytree(BOARDS, boards)
    shutil.copytree(ROOT / "scaling_tables", tables)
    every = sorted(boards.glob("*.board"))
    status, out, _ = cli("tables", "--check", "--out", tables, *every)
    assert status == 0, out
    damped = boards / "damped_oscillator.board"
    damped.write_text(damped.read_text().replace("k=0.4 ", "k=0.41", 1))
    status, out, _ = cli("tables", "--check", "--out", tables, *every)
    assert status == 1
    assert "damped_oscillator.csv: stale" in out and "damped_oscillator.md: stale" in out
    assert "harmonic_oscillator" not in out
    cli("tables", "--out", tables, *every)
    assert cli("tables", "--check", "--out", tables, *every)[0] == 0


def test_table_rows_follow_the_board():
    table = scaling_table(load_board(BOARDS / "damped_oscillator.board"))
    pots = {r["name"]: r for r in table.rows if r["section"] == "pot"}
    # P2 stands for the coefficient 4 = 0.4 on a gain-10 input of A1
    assert (pots["P2"]["setting"], pots["P2"]["gain"], pots["P2"]["coefficient"], pots["P2"]["element"]) == ("0.4", "10", "4", "A1")
    variables = {r["name"]: r for r in table.rows if r["section"] == "variable"}
    assert variables["x"]["maximum"] == "1" and variables["x"]["element"] == "A3"


def test_a_missing_table_is_missing_not_stale(cli, tmp_path):
    tables = tmp_path / "tables"
    tables.mkdir()
    shutil.copy(ROOT / "scaling_tables" / "harmonic_oscillator.csv", tables)
    status, out, _ = cli("tables", "--check", "--out", tables, BOARDS / "harmonic_oscillator.board")
    assert status == 1 and out == f"{tables / 'harmonic_oscillator.md'}: missing (run `analogsim tables`)\n"


def test_outside_a_checkout_tables_need_out(cli, tmp_path, monkeypatch):
    from analogsim.io import resources

    installed = tmp_path / "site" / "analogsim"
    (installed / "patchboards").mkdir(parents=True)
    shutil.copy(BOARDS / "harmonic_oscillator.board", installed / "patchboards")
    shutil.copy(BOARDS / "harmonic_oscillator.problem", installed / "patchboards")
    monkeypatch.setattr(resources, "PACKAGE_DIR", installed)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    status, _, err = cli("tables")
    assert status == 2 and "give --out DIR" in err and list(work.iterdir()) == []
    status, out, _ = cli("tables", "--out", "t")
    assert status == 0 and out.splitlines() == ["wrote t/harmonic_oscillator.csv", "wrote t/harmonic_oscillator.md"]


def test_a_file_in_the_way_of_the_tables_folder_is_one_line(cli, tmp_path):
    (tmp_path / "tf").write_text("a file\n")
    status, out, err = cli("tables", BOARDS / "harmonic_oscillator.board", "--out", tmp_path / "tf")
    assert (status, out) == (2, "") and err.endswith("cannot make the folder for the scaling tables (--out): a file is in the way\n")
