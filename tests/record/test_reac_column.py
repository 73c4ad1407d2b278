"""``reproduce reac-column``: hand-set REACs against Table 1's computer column, and
the fit of the setting error."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from analogsim.record import reproduce
from analogsim.record.column_fit import fit_sigma, log_likelihood, mahalanobis, printed_variance
from analogsim.record.hand_set import TRIM_HEADROOM, HandSet, Tolerances, settle
from analogsim.record.reac_column import column_entries
from analogsim.record.sysfun_boards import HM, frozen_run, load_sysfun_board

ROW_FIELDS = {"altitude_km", "omega", "computer_re", "computer_im", "mean_re", "mean_im", "std_re", "std_im", "z"}


@pytest.fixture(scope="module")
def ideal():
    """Every tolerance off and no setting error: each member is the board itself."""
    return reproduce("reac-column", members=2, sigma=0.0, tolerances=False, grid=())


@pytest.fixture(scope="module")
def table1():
    return {(r["altitude_km"], r["omega"]): r for r in reproduce("table1").rows}


# -- the entries and the rows ------------------------------------------------------------------


def test_the_eleven_entries_with_a_computer_value():
    entries = column_entries()
    assert [e.altitude_km for e in entries[0.1]] == [2.0, 3.0, 5.0, 6.0, 7.0, 9.0]
    assert [e.altitude_km for e in entries[0.01]] == [2.0, 4.0, 5.0, 6.0, 8.0]
    assert [e.usable for e in entries[0.1]] == [True, True, True, False, True, True]
    six = entries[0.01][3]
    assert six.computer == 0.021 + 0.0j
    read = (1e-3 * HM) ** 2
    assert six.reading == pytest.approx((read + 1e-6 / 12, read + 1e-6 / 12))  # "0.021", "0.000": a unit of 0.001


def test_rows_have_the_fields(ideal):
    assert len(ideal.rows) == 11
    assert all(ROW_FIELDS <= set(r) for r in ideal.rows)
    assert set(ideal.to_dict()["sigma_fit"]) == {"0.1", "0.01"}
    assert all({"low", "high"} <= set(f) for f in ideal.to_dict()["sigma_fit"].values())


def test_without_tolerances_the_means_are_table1_and_the_spreads_zero(ideal, table1):
    for r in ideal.rows:
        ref = table1[(r["altitude_km"], r["omega"])]
        assert abs(r["mean_re"] - ref["emulator_re"]) <= 1e-6 * HM
        assert abs(r["mean_im"] - ref["emulator_im"]) <= 1e-6 * HM
        assert r["std_re"] == 0.0 and r["std_im"] == 0.0
        assert r["settled"] == r["members"] == 2
        assert (r["computer_re"], r["computer_im"]) == (ref["computer_re"], ref["computer_im"])


def test_the_same_seed_gives_the_same_bytes():
    def run(seed):
        rep = reproduce("reac-column", members=3, sigma=0.004, seed=seed, grid=())
        return json.dumps(rep.to_dict(), sort_keys=True)

    first = run(5)
    assert run(5) == first
    assert run(6) != first


# -- the hand-set machines ---------------------------------------------------------------------


def test_hand_set_members_carry_their_errors_where_a_batch_can_vary_them():
    board = load_sysfun_board(0.1)
    ideal = HandSet(board, 4, np.random.default_rng(0), None)
    assert not ideal.trims and not ideal.carried  # nothing to carry without tolerances
    settings = ideal.sweep([0.0], {"h": 0.1})
    assert settings["set_P4"].tolist() == [0.2] * 4
    real = HandSet(board, 4, np.random.default_rng(0), Tolerances())
    # the multiplier outputs and the inverters' inputs have no pot of their own: trims stand in front
    trimmed = {el.designator: el for el in real.board.elements if el.designator.startswith("A2T")}
    assert trimmed and all(abs(t.mean() * (1 + TRIM_HEADROOM) - 1) < 0.02 for t in real.trims.values())
    sweep = real.sweep([0.0, 0.001], {"h": 0.1})
    assert all(len(v) == 8 for v in sweep.values())
    # sigma = 0: each dial only at its step; a pot carrying an input's tolerance is off by it
    assert np.allclose(sweep["set_P4"][:4], 0.2, rtol=3e-3)
    assert not np.allclose(sweep["set_P4"][:4], sweep["set_P4"][4:])


def test_a_batch_member_without_errors_is_the_frozen_run():
    board = load_sysfun_board(0.01)
    machines = HandSet(board, 2, np.random.default_rng(0), None)
    freeze = {"h": 0.25}
    settled = settle(machines.board, machines.profile, freeze, machines.sweep([0.0], freeze))
    single = frozen_run(board, 5.0)
    assert settled.settled.all()
    assert settled.readings["Hr"][0] == pytest.approx(single.H.real, abs=1e-8)
    assert settled.readings["Hi"][1] == pytest.approx(single.H.imag, abs=1e-8)


def test_options_are_checked(cli):
    for args, match in (
        (("--members", "1"), "--members"),
        (("--sigma", "-0.1"), "--sigma"),
        (("--seed", "-3"), "--seed"),
        (("--profile", "reac", "--sigma", "0.001", "--members", "2", "--no-tolerances", "--seed", "x"), "invalid int"),
    ):
        status, _, err = cli("reproduce", "reac-column", *args)
        assert status != 0 and match in err, (args, err)
    status, _, err = cli("reproduce", "table1", "--members", "3")
    assert status != 0 and "takes no option members" in err and "Traceback" not in err


# -- the likelihood and the fit ---------------------------------------------------------------


def test_printed_variance_is_half_a_unit_of_the_last_digit():
    assert printed_variance("0.0015") == pytest.approx(1e-8 / 12)
    assert printed_variance("0.000") == pytest.approx(1e-6 / 12)
    with pytest.raises(ValueError):
        printed_variance("n/a")


def test_log_likelihood_and_distance_of_a_normal_sample():
    rng = np.random.default_rng(3)
    samples = rng.normal([1.0, 2.0], [0.1, 0.2], size=(4000, 2))
    x = np.array([1.1, 1.8])
    want = stats.multivariate_normal([1.0, 2.0], np.diag([0.01, 0.04])).logpdf(x)
    assert log_likelihood(samples, x, np.zeros(2)) == pytest.approx(want, abs=0.05)
    assert mahalanobis(samples, x, np.zeros(2)) == pytest.approx(np.sqrt(2.0), abs=0.03)
    assert mahalanobis(samples[:1], x, np.zeros(2)) is None


def test_fit_sigma_finds_the_maximum_and_the_likelihood_ratio_interval():
    grid = 5e-4 * 2.0 ** np.arange(7)
    x = np.log(grid)
    fit = fit_sigma(grid, 10.0 - 3.0 * (x - np.log(0.003)) ** 2)
    half = np.sqrt(stats.chi2.ppf(0.95, 1) / 2 / 3.0)
    assert fit["sigma"] == pytest.approx(0.003, rel=1e-4)
    assert fit["low"] == pytest.approx(0.003 * np.exp(-half), rel=1e-3)
    assert fit["high"] == pytest.approx(0.003 * np.exp(half), rel=1e-3)
    assert not fit["at_edge"]
    edge = fit_sigma(grid, -x)
    assert edge["at_edge"] and edge["low"] is None and edge["sigma"] == pytest.approx(grid[0])


def test_fit_recovers_a_known_setting_error():
    # readings that spread in proportion to sigma: the printed value drawn at sigma = 0.004
    rng = np.random.default_rng(7)
    grid = 5e-4 * 2.0 ** np.arange(7)
    z = rng.standard_normal((400, 6))
    truth = 0.004 * rng.standard_normal(6)
    loglik = [log_likelihood(s * z, truth, np.full(6, 1e-12)) for s in grid]
    fit = fit_sigma(grid, loglik)
    assert fit["low"] < 0.004 < fit["high"]


@pytest.mark.slow
def test_the_fit_of_the_reac_column(cli):
    status, out, err = cli("reproduce", "reac-column", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert len(data["rows"]) == 11 and all(ROW_FIELDS <= set(r) for r in data["rows"])
    for omega in ("0.1", "0.01"):
        fit = data["sigma_fit"][omega]
        assert fit["low"] < fit["sigma"] < fit["high"]
    assert data["sigma_fit"]["0.01"]["high"] < data["sigma_fit"]["0.1"]["low"]
    assert "more care" in data["verdict"]


def test_a_batch_too_large_for_one_chunk_reads_and_lights_as_a_small_one():
    # 1,500 members: their samples reach the settling loop in several chunks of steps, of
    # which the solve keeps none; the peaks and end states must still be every sample's
    board = load_sysfun_board(0.1)
    freeze = {"h": 0.2}
    small, large = (HandSet(board, m, np.random.default_rng(0), None) for m in (2, 1500))
    one = settle(small.board, small.profile, freeze, small.sweep([0.0], freeze), max_time=300.0)
    many = settle(large.board, large.profile, freeze, large.sweep([0.0], freeze), max_time=300.0)
    for name in ("Hr", "Hi"):
        assert np.allclose(many.readings[name], one.readings[name][0], rtol=0, atol=1e-9)
    assert many.overloaded.all() == one.overloaded[0] and many.overloaded.any() == one.overloaded[0]
