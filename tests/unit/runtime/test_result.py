"""One record for a run, a sweep and an ensemble: the same fields, a members axis
where there are members, and the same outputs (CSV, JSON, strip chart)."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

import analogsim
from analogsim.errors import RunError
from analogsim.runtime.result import EnsembleResult, Result, SweepResult

from tests.support import board_text

GROWTH = board_text(
    "param k = 0.5",
    "operate 5",
    "P1 pot a x k=k",
    "A2 inv ma a",
    "A1 int x ma ic=0.1",  # x' = k x: beyond full scale at t = ln(10)/k
    "channel x x scale=2 unit=m",
)


def _records():
    board = analogsim.loads(GROWTH, "g.board")
    return board.run(samples=51), board.sweep("k", [0.3, 0.6], samples=51), board.ensemble(3, samples=51)


def test_the_three_records_have_the_same_fields():
    run, sweep, ens = _records()
    names = {f.name for f in dataclasses.fields(Result)}
    assert isinstance(sweep, Result) and isinstance(ens, Result)
    assert names <= {f.name for f in dataclasses.fields(SweepResult)}
    assert names <= {f.name for f in dataclasses.fields(EnsembleResult)}
    assert run.members is None and sweep.members == 2 and ens.members == 3
    assert run.traces["x"].shape == (51,)
    assert sweep.traces["x"].shape == (2, 51) and ens.traces["x"].shape == (3, 51)
    for record in (run, sweep, ens):
        assert record.channel_nets == {"x": "x"} and record.units == {"x": "m"} and record.scales == {"x": 2.0}
        assert record.modes[0] == "IC" and set(record.modes[1:]) == {"OP"}
        # problem units: a property, and callable as before
        np.testing.assert_array_equal(record.problem_traces["x"], 2.0 * record.traces["x"])
        np.testing.assert_array_equal(record.problem_traces()["x"], record.problem_traces["x"])


def test_overloads_name_their_member_where_there_are_members():
    run, sweep, ens = _records()
    assert [o.member for o in run.overloads] == [None]
    assert [(o.member, o.element) for o in sweep.overloads] == [(1, "A1"), (1, "A2")]  # 0.1 e^{1.5} < 1 < 0.1 e^{3}
    assert sweep.overloads_of(0) == [] and sweep.overloads_of(1)[0].time == pytest.approx(np.log(10) / 0.6, abs=1e-6)
    assert sorted(o.member for o in ens.overloads) == [0, 1, 2]
    assert str(ens.overloads[0]).startswith(f"OVERLOAD member {ens.overloads[0].member}: A1 (net 'x') at t=")
    assert "member" not in run.overloads[0].to_dict() and ens.overloads[0].to_dict()["member"] == ens.overloads[0].member


def test_csv_json_and_plot_of_every_record(tmp_path):
    for record in _records():
        path = tmp_path / f"{record.what}.csv"
        record.to_csv(path, machine_units=True)
        rows = list(csv.reader(open(path)))
        members = record.members or 1
        assert len(rows) == 52 and len(rows[0]) == 1 + members
        if record.members:
            assert rows[0][1:] == [f"x[{m}]" for m in range(members)]
            assert float(rows[-1][2]) == record.traces["x"][1, -1]
        record.to_csv(path)  # problem units: x is 2 m a machine unit
        rows = list(csv.reader(open(path)))
        assert rows[0][:2] == ["t [s]", f"problem_t [{record.time_unit}]"] and len(rows[0]) == 2 + members
        assert rows[0][2] == ("x [m]" if record.members is None else "x[0] [m]")
        assert float(rows[-1][2]) == 2.0 * (record.traces["x"][-1] if record.members is None else record.traces["x"][0, -1])
        json.loads(record.to_json())
        record.plot(tmp_path / f"{record.what}.png")
        assert (tmp_path / f"{record.what}.png").stat().st_size > 0


def test_statistics_need_members():
    run, sweep, _ = _records()
    np.testing.assert_allclose(sweep.mean("x"), sweep.problem_traces["x"].mean(axis=0))
    with pytest.raises(RunError, match="a single run has no members"):
        run.mean("x")
    with pytest.raises(RunError, match="the sweep has no channel 'y'"):
        sweep.variance("y")


def test_the_strip_chart_says_units_and_title_at_150_dpi(tmp_path):
    from PIL import Image

    import analogsim

    from tests.support import BOARDS

    result = analogsim.load(BOARDS / "fig25_system_function_w0p1.board").run(samples=101)
    fig = result.plot(None)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[2] == "dHr\n(machine units; 1 = 0.05 1/km)" and labels[0] == "Hr\n(machine units; 1 = 0.2)"
    assert fig.texts[0].get_text().startswith("Figure 25: system function")
    assert fig.axes[-1].get_xlabel() == "machine time (s); problem time = 2 + 1 km per s"
    result.plot(tmp_path / "f.png")
    assert Image.open(tmp_path / "f.png").info["dpi"][0] >= 149.9
