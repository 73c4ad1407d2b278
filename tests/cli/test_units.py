"""Results in the problem's own units: run's final values, --csv, --json --traces, the API."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import analogsim

from tests.support import BOARDS

FIG25 = BOARDS / "fig25_system_function_w0p1.board"


def _table(path):
    rows = list(csv.reader(open(path)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_csv_has_units_and_the_problems_time(cli, tmp_path):
    status, out, err = cli("run", FIG25, "--csv", tmp_path / "x.csv", "--samples", "101")
    assert status == 0, err
    header, rows = _table(tmp_path / "x.csv")
    assert header == ["t [s]", "problem_t [km]", "Hr [1]", "Hi [1]", "dHr [1/km]", "dHi [1/km]", "h [km]"]
    # the board's time line: 1 km of altitude per machine second from 2 km; its time base
    # integrator h (20 km a machine unit) computes the same altitude on the machine
    np.testing.assert_allclose(rows[:, 1], 2.0 + rows[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rows[:, 6], rows[:, 1], rtol=0, atol=1e-8)
    status, _, err = cli("run", FIG25, "--csv", tmp_path / "mu.csv", "--samples", "101", "--machine-units")
    assert status == 0, err
    mu_header, mu = _table(tmp_path / "mu.csv")
    assert mu_header == ["t", "Hr", "Hi", "dHr", "dHi", "h"]
    scales = [0.2, 0.2, 0.05, 0.05, 20.0]  # the channel lines' scale=
    np.testing.assert_allclose(rows[:, 2:], mu[:, 1:] * scales, rtol=1e-15, atol=0)


def test_final_values_in_problem_units_with_machine_units_beside(cli):
    status, out, err = cli("run", FIG25)
    assert status == 0, err
    assert "final values at t = 18 s (problem time 20 km):" in out
    line = next(row for row in out.splitlines() if row.strip().startswith("h ="))
    assert line.split() == ["h", "=", "+20", "km", "(+1", "MU)"]
    dhr = next(row for row in out.splitlines() if row.strip().startswith("dHr ="))
    problem, machine = float(dhr.split()[2]), float(dhr.split("(")[1].split()[0])
    assert "1/km" in dhr and problem == pytest.approx(0.05 * machine, rel=1e-5)


def test_a_negative_scale_prints_its_problem_value(cli, tmp_path):
    board = tmp_path / "neg.board"
    board.write_text("operate 1\nR1 ref r value=-1\nP1 pot p r k=0.5\nchannel v p scale=-2 unit=m^2\n")
    status, out, err = cli("run", board)
    assert status == 0, err
    assert "v = +1 m^2" in " ".join(out.split()) and "(-0.5 MU)" in out


def test_json_traces_hold_every_sample(cli):
    status, out, err = cli("run", FIG25, "--json", "--traces", "--samples", "51")
    assert status == 0, err
    data = json.loads(out)
    samples = len(analogsim.load(FIG25).run(samples=51).t)  # 51, and the instants the tables' corners add
    assert samples >= 51 and len(data["t"]) == len(data["problem_t"]) == samples
    assert all(len(v) == samples for v in [*data["traces"].values(), *data["machine_traces"].values()])
    assert set(data["traces"]) == set(data["machine_traces"]) == {"Hr", "Hi", "dHr", "dHi", "h"}
    assert data["units"]["dHr"] == "1/km" and data["scales"]["h"] == 20
    assert data["time"] == {"unit": "km", "per_second": 1.0, "start": 2.0}
    assert data["traces"]["h"][-1] == pytest.approx(20.0, abs=1e-8)
    assert data["machine_traces"]["h"][-1] == pytest.approx(1.0, abs=1e-9)
    status, out, _ = cli("run", FIG25, "--json")
    assert "traces" not in json.loads(out)
    status, _, err = cli("run", FIG25, "--traces")
    assert status == 2 and "--traces" in err


def test_the_record_in_problem_units_from_python():
    result = analogsim.load(BOARDS / "harmonic_oscillator.board").run(until=math.pi, samples=101)
    np.testing.assert_array_equal(result["x"], result.problem_traces["x"])
    assert result.final_problem["x"] == pytest.approx(-0.5 * result.scales["x"], abs=1e-8)  # x = 0.5 cos t
    d = result.to_dict(traces=True)
    assert d["units"] == {"x": "m", "xdot": "m/s"} and len(d["traces"]["x"]) == 101
    assert json.loads(result.to_json())["final_problem_units"]["x"] == pytest.approx(-0.5, abs=1e-8)
    with pytest.raises(analogsim.AnalogsimError, match="no channel 'y'"):
        result["y"]


@pytest.mark.parametrize("board, status", [("overload_demo.board", 3), ("harmonic_oscillator.board", 0)])
def test_fail_on_overload_exits_3_when_a_lamp_lit(cli, board, status):
    assert cli("run", BOARDS / board, "--fail-on-overload")[0] == status
    assert cli("run", BOARDS / board)[0] == 0


def test_a_sweeps_table_is_in_problem_units(cli):
    args = ("run", BOARDS / "sysfun_sweep.board", "--sweep", "omega=0.001:1:3", "--quiet", "--samples", "101")
    status, out, err = cli(*args)
    assert status == 0, err
    status, js, _ = cli(*args, "--json")
    data = json.loads(js)
    lines = out.splitlines()
    assert lines[0].startswith(f"final values at t = {data['t_end']:g} s, problem units: Hr [1]")
    for line, hr, mu in zip(lines[1:], data["final_problem_units"]["Hr"], data["final"]["Hr"]):
        shown = float(line.split("Hr=")[1].split()[0])
        assert shown == pytest.approx(hr, rel=1e-5) and hr == pytest.approx(mu * data["scales"]["Hr"], rel=1e-12)
