"""Ensembles: one vectorized solve of many noise records, statistics with a band,
overloads per member."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.elements.noise import NoiseSource
from analogsim.runtime.ensemble import run_ensemble
from analogsim.errors import RunError

from tests.support import board_text, run_json

# y = -∫ x dt of a straight-line noise record: Var y(T) = q (T - dt/2) when T is a sample instant
# (the trapezoid weights of the samples: dt²·σ²·(n - 1/2) with σ² = q/dt, n = T/dt)
RANDOM_WALK = board_text(
    "title random walk",
    "operate 2",
    "param seed = 2",
    "N1 noise x q=1e-4 dt=0.02 seed=seed",
    "A1 int y x ic=0",
    "channel y y scale=10 unit=m",
)


def test_ensemble_variance_of_a_random_walk_is_inside_its_band():
    board = analogsim.loads(RANDOM_WALK)
    times = np.array([0.5, 1.0, 2.0])
    ens = board.ensemble(3000, t_eval=times)
    var, lower, upper = ens.variance_band("y", confidence=0.999)
    expected = 1e-4 * (times - 0.01) * 100.0  # machine units² → problem units² (scale 10)
    assert np.all((lower <= expected) & (expected <= upper)), (lower, expected, upper)
    assert np.all(upper / lower < 1.25)  # the band is a real constraint
    assert ens.traces["y"].shape == (3000, 3)
    assert ens.mean("y") == pytest.approx(np.zeros(3), abs=4 * np.sqrt(expected.max() / 3000))
    assert not ens.overloads


def test_member_zero_is_the_single_run_and_members_differ():
    board = analogsim.loads(RANDOM_WALK)
    single = board.run()
    ens = run_ensemble(board, 5, t_eval=[2.0])
    assert ens.traces["y"][0, -1] == pytest.approx(single.final["y"], abs=1e-10)
    assert len(set(np.round(ens.traces["y"][:, -1], 9))) == 5
    other = run_ensemble(board, 5, t_eval=[2.0], params={"seed": 3})
    assert not np.allclose(other.traces["y"], ens.traces["y"])


def test_every_overloading_member_is_reported_with_its_index():
    # y = 10 ∫ x dt reaches 0.7 machine units rms at 2 s: many members pass full scale, the generator never does
    board = analogsim.loads(RANDOM_WALK.replace("q=1e-4 dt=0.02", "q=2.5e-3 dt=0.1").replace("int y x ic=0", "int y x*10 ic=0"))
    ens = board.ensemble(200, t_eval=np.linspace(0, 2, 201))
    beyond = set(np.nonzero(np.any(np.abs(ens.traces["y"]) > 1, axis=1))[0])
    reported = {o.member for o in ens.overloads}
    assert len(beyond) > 20 and beyond <= reported
    assert {o.element for o in ens.overloads} == {"A1"}
    for o in ens.overloads:
        assert abs(o.peak) > 1 and 0 < o.time <= o.peak_time <= 2
        assert str(o).startswith(f"OVERLOAD member {o.member}: A1 (net 'y') at t=")
    # the first overload is the event's root: full scale is reached between two samples, not at one
    first = min(ens.overloads, key=lambda o: o.time)
    tr = np.abs(ens.traces["y"][first.member])
    k = int(np.searchsorted(ens.t, first.time))
    assert tr[k - 1] <= 1 < tr[k] and ens.t[k - 1] < first.time < ens.t[k]


def test_a_board_without_noise_runs_one_record_and_says_so():
    board = analogsim.loads(board_text("title t", "operate 1", "R1 ref r", "A1 int y r ic=0", "channel y y"))
    ens = board.ensemble(3)
    assert np.allclose(ens.traces["y"][:, -1], -1.0)
    assert any("no noise generator" in n for n in ens.notes)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"members": 1}, "an ensemble needs 2 to 100000 members, got 1"),
        ({"members": 2.5}, "an ensemble needs 2 to 100000 members"),
        ({"members": 4, "t_eval": [0.5, 3.0]}, r"t_eval runs from 0.5 to 3 s, outside the run \(0 to 2 s\)"),
        ({"members": 4, "t_eval": [1.0, 0.5]}, "t_eval: expected increasing, finite machine times"),
        ({"members": 4, "until": -1}, "until=-1.0: expected a positive number"),
    ],
)
def test_bad_ensembles_are_refused(kwargs, message):
    with pytest.raises(RunError, match=message):
        run_ensemble(analogsim.loads(RANDOM_WALK), **kwargs)


def test_variance_band_needs_a_level_and_a_channel():
    ens = analogsim.loads(RANDOM_WALK).ensemble(4, t_eval=[1.0])
    with pytest.raises(RunError, match=r"confidence must lie in \(0, 1\), got 1.5"):
        ens.variance_band("y", 1.5)
    with pytest.raises(RunError, match="the ensemble has no channel 'z' \\(channels: y\\)"):
        ens.variance("z")


def test_ensemble_records_match_the_noise_source():
    ens = analogsim.loads(RANDOM_WALK).ensemble(6, t_eval=[2.0])
    z = NoiseSource(1e-4, 0.02, 2, members=6).samples(np.arange(101))
    expected = -0.02 * (z.sum(axis=1) - 0.5 * (z[:, 0] + z[:, -1])) * 10.0
    assert ens.problem_traces()["y"][:, -1] == pytest.approx(expected, abs=1e-9)


def test_a_stiff_real_machine_set_up_is_refused_not_left_to_run_for_hours():
    with pytest.raises(RunError, match="the reac profile's fast amplifier lags make this set-up stiff"):
        run_ensemble(analogsim.loads(RANDOM_WALK + "A2 inv -y y\nchannel my -y\n"), 100, profile="reac")


def test_cli_ensemble_reports_mean_and_spread(cli, tmp_path):
    data, err = run_json(cli, tmp_path, RANDOM_WALK, "--ensemble", "400")
    path = tmp_path / "cli.board"
    assert data["members"] == 400 and data["t_end"] == 2.0 and err == ""
    # Var y(2) = q (T - dt/2) machine units², scale 10 (the random walk above): 10·sqrt(1e-4·1.99)
    assert data["final"]["y"]["std"] == pytest.approx(10 * np.sqrt(1e-4 * 1.99), rel=0.15)
    assert data["final"]["y"]["unit"] == "m"
    status, out, err = cli("run", path, "--ensemble", "1")
    assert status == 2 and "2 to" in err and "Traceback" not in err


def test_cli_batches_refuse_single_run_options(cli, tmp_path):
    path = tmp_path / "walk.board"
    path.write_text(RANDOM_WALK)
    status, _, err = cli("run", path, "--ensemble", "4", "--csv", tmp_path / "e.csv")
    assert status == 2 and "--ensemble and --csv do not go together" in err and not (tmp_path / "e.csv").exists()
    status, _, err = cli("run", path, "--ensemble", "4", "--sweep", "seed=1:2:2")
    assert status == 2 and "a sweep or an ensemble" in err
