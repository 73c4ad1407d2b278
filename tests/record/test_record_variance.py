"""`reproduce wind-variance` and `reproduce zadeh-check`: the adjoint runs against
Lyapunov, Monte Carlo and the zero-state system function."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analogsim.analysis.sysfun import solve_system_function
from analogsim.analysis.variance import lyapunov_covariance, lyapunov_variance
from analogsim.record.wind_model import WindModel
from analogsim.record import REGISTRY, reproduce
from analogsim.record.wind_variance import GRID


def test_the_grid_covers_2p5_to_9_km_every_half_kilometre():
    assert GRID[0] == 2.5 and GRID[-1] == 9.0 and np.allclose(np.diff(GRID), 0.5)
    assert {5.0, 7.0, 9.0} <= set(GRID)
    assert {"wind-variance", "zadeh-check"} <= set(REGISTRY)


def test_wind_variance_on_a_few_altitudes():
    rep = reproduce("wind-variance", h1=(3.0, 5.0, 7.0), members=600)
    model = WindModel.interim()
    reference = lyapunov_variance(model, 2.0, [3.0, 5.0, 7.0]).variance
    assert [r["h1_km"] for r in rep.rows] == [3.0, 5.0, 7.0]
    for row, ref in zip(rep.rows, reference):
        assert row["sigma2_lyapunov"] == pytest.approx(ref, rel=1e-12)
        assert row["sigma2_adjoint"] == pytest.approx(ref, rel=5e-3 / 100)  # far inside the 0.5% mark
        assert row["montecarlo_lower"] <= ref <= row["montecarlo_upper"]
        assert row["montecarlo_upper"] / row["montecarlo_lower"] < 1.4
    cov = {(c["h1_km"], c["h2_km"]): c["R_adjoint"] for c in rep.extra["covariance"]}
    for (a, b), value in cov.items():
        assert value == pytest.approx(lyapunov_covariance(model, a, b, 2.0), rel=1e-2 / 100)
    assert (9.0, 5.0) in cov and (7.0, 5.0) in cov
    assert rep.extra["summary"]["members"] == 600
    assert any("600 members of wind_filter_forward.board" in n for n in rep.notes)


def test_zadeh_check_on_a_few_altitudes():
    rep = reproduce("zadeh-check", h1=(4.0, 8.5))
    model = WindModel.interim()
    assert len(rep.rows) == 4
    for omega in (0.1, 0.01):
        rows = [r for r in rep.rows if r["omega"] == omega]
        exact = solve_system_function(model, omega, 2.0, 8.5, init="zero", h_eval=[4.0, 8.5]).H
        largest = np.max(np.abs(exact))
        for row, z in zip(rows, exact):
            assert complex(row["Hr_adjoint"], row["Hi_adjoint"]) == pytest.approx(z, abs=1e-3 * largest)
            assert complex(row["Hr_board"], row["Hi_board"]) == pytest.approx(z, abs=1e-3 * largest)
            assert row["passed"]
    assert rep.extra["summary"]["passed"]


@pytest.mark.slow
def test_wind_variance_full_record_meets_the_issue(cli, tmp_path):
    status, out, err = cli("reproduce", "wind-variance", "--json", "--plot", tmp_path)
    assert status == 0, err
    data = json.loads(out)
    rows = data["rows"]
    assert [r["h1_km"] for r in rows] == list(GRID)
    for key in ("h1_km", "sigma2_adjoint", "sigma2_lyapunov", "sigma2_montecarlo"):
        assert all(isinstance(r[key], float) for r in rows)
    reference = lyapunov_variance(WindModel.interim(), 2.0, GRID).variance
    assert all(abs(r["sigma2_adjoint"] - ref) <= 0.005 * ref for r, ref in zip(rows, reference))
    inside = [r["montecarlo_lower"] <= ref <= r["montecarlo_upper"] for r, ref in zip(rows, reference)]
    assert sum(inside) >= 0.95 * len(rows)
    assert data["summary"]["members"] >= 2000 and data["summary"]["passed"]
    assert all(abs(c["error_pct"]) <= 1.0 for c in data["covariance"])
    assert {p.split("/")[-1] for p in data["plots"]} == {"wind_variance.png", "wind_weighting.png", "wind_covariance.png"}


@pytest.mark.slow
def test_zadeh_check_full_record_meets_the_issue(cli):
    status, out, err = cli("reproduce", "zadeh-check", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert len(data["rows"]) == 2 * len(GRID)
    assert max(r["difference_pct_of_max"] for r in data["rows"]) <= 0.1
    assert data["summary"]["passed"]
