"""The record's labels read again: the boards' equation numbers, the 6 km and
10 km rows of Table 1, the notes of table1 and launch-vehicle, and Appendix
III's psi table with its check of the printed a0."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from analogsim.io.resources import data_path
from analogsim.record import reproduce
from analogsim.record.appendix3 import PSI_FILE, a0_check, load_psi
from analogsim.record.recovery import (
    coefficients_from_frozen,
    condition_number,
    misprint_readings,
    smallest_stabilizing_change,
)
from analogsim.record.sysfun_boards import load_sysfun_board
from analogsim.record.wind_model import misprint_row, recover_coefficients

OMEGAS = (0.1, 0.01)


def _row(h):
    return next(r for r in recover_coefficients() if r.altitude_km == h)


@pytest.mark.parametrize("omega, other", [(0.1, 0.01), (0.01, 0.1)])
def test_each_board_names_both_equations_at_its_frequency(omega, other):
    board = load_sysfun_board(omega)
    assert f"equations (36)-(37) at omega = {omega:g} rad/km" in board.title
    assert f"at omega = {other:g}" not in board.title
    text = open(board.path, encoding="utf-8").read()
    assert "# (36), the Hr equation" in text and "# (37), the Hi equation" in text
    assert "(36a)" not in text and "(37b)" not in text


def test_6km_is_a_failed_recovery_not_an_unstable_filter():
    row = _row(6.0)
    assert not row.usable and row.a1 < 0
    assert "unstable frozen filter" not in row.reason
    assert "not an unstable filter" in row.reason and "REAC settled" in row.reason
    assert "0.029+0.0063j against 0.0285+0.00635j" in row.reason
    assert "condition number 7.6e+03" in row.reason
    values = [0.0285 + 0.00635j, 0.019 - 0.0008j]
    assert condition_number(OMEGAS, values) == pytest.approx(7583.4, rel=1e-4)
    index, delta = smallest_stabilizing_change(OMEGAS, values)
    assert index == 3 and delta == pytest.approx(0.001223, abs=2e-6)  # Hi at omega = 0.01
    changed = coefficients_from_frozen(OMEGAS, [values[0], values[1] + 1j * (delta + 1e-6)])
    assert changed[0] > 0 and changed[1] > 0


def test_10km_reading_is_chosen_by_stability_and_smoothness():
    found = misprint_row(10.0)
    assert (found["omega"], found["part"], found["printed"], found["neighbour_km"]) == (0.1, "real", -0.185, 9.0)
    by_value = {r.value: r for r in found["readings"]}
    assert set(by_value) == {-0.185, 0.185, -0.0185, 0.0185}
    assert not by_value[-0.185].stable and not by_value[-0.0185].stable
    assert by_value[0.185].stable and by_value[0.185].step_pct > found["threshold_pct"]
    assert by_value[0.0185].continues and by_value[0.0185].step_pct < found["threshold_pct"]
    assert [r.value for r in found["chosen"]] == [0.0185]
    assert found["threshold_pct"] == pytest.approx(28.05, abs=0.01)
    # each reading solves the row with that one number changed
    c = coefficients_from_frozen(OMEGAS, [0.0185 + 0.0147j, 0.0125 + 0.001j])
    np.testing.assert_allclose(by_value[0.0185].coefficients, c, rtol=1e-12)
    row = _row(10.0)
    assert not row.usable and "only +0.0185 (a lost digit, sign changed) continues the table" in row.reason


def test_misprint_readings_keep_the_other_numbers():
    values = [0.02 + 0.01j, 0.01 + 0.001j]
    readings = misprint_readings(OMEGAS, values, 1, np.array([0.03, 0.01, 0.0003, 0.003]), 1.0)
    assert [r.value for r in readings] == pytest.approx([0.01, -0.01, 0.001, -0.001])


def test_wind_coefficients_shows_the_readings_and_their_fig30_curves(tmp_path):
    rep = reproduce("wind-coefficients", plot_dir=tmp_path)
    extra = rep.to_dict()["misprint_10km"]
    assert extra["chosen"] == [0.0185] and len(extra["readings"]) == 4
    model = extra["model_fig30_above_9km"]
    chosen = next(r for r in extra["readings"] if r["chosen"])
    for column, curve in chosen["fig30_above_9km"].items():
        assert len(curve["Hr"]) == len(extra["curve_km"])
        assert curve["Hr"][0] == pytest.approx(model[column]["Hr"][0], abs=1e-6)  # 9 km: no change yet
        assert max(abs(a - b) for a, b in zip(curve["Hr"], model[column]["Hr"])) < 0.03
    assert (tmp_path / "wind_coefficients_10km_readings.png").is_file()
    assert any("chosen: +0.0185" in n for n in rep.notes)


def test_psi_table_is_shipped_with_its_source():
    text = data_path(PSI_FILE).read_text(encoding="utf-8")
    assert "Appendix III" in text and "BEST FIT TO R(h, tau)" in text
    tau, psi1, psi2 = load_psi()
    assert tau.tolist() == [1000.0 * k for k in range(1, 21)]
    assert (psi1[8], psi2[0], psi1[18], psi2[-1]) == (0.802, 0.95, 0.0, -0.60)
    with data_path(PSI_FILE).open(encoding="utf-8") as stream:
        assert len(list(csv.DictReader(line for line in stream if not line.startswith("#")))) == 20


def test_printed_a0_is_half_the_frequency_of_its_own_phi_functions():
    check = a0_check()
    assert check["a1_from_phi"] == pytest.approx(0.4 / 19, rel=1e-12)
    assert check["a1_from_phi"] == pytest.approx(check["a1_printed"], abs=1e-4)
    assert check["a0_from_phi"] == pytest.approx(0.02745, abs=1e-5)
    assert check["a0_from_phi"] / check["a0_printed"] == pytest.approx(4.0, rel=0.02)
    assert check["psi_fit"]["psi1"]["over_phi_frequency"] == pytest.approx(1.0, abs=1e-3)
    assert check["psi_fit"]["psi2"]["over_phi_frequency"] == pytest.approx(1.0, abs=0.02)
    assert check["printed_a0_frequency_over_phi"] == pytest.approx(0.5, abs=0.01)
    assert (math.pi / 38) ** 2 == pytest.approx(check["a0_printed"], rel=1e-3)


def test_launch_vehicle_names_the_interim_model_a_stand_in():
    rep = reproduce("launch-vehicle", flight_times=(60.0,))
    note = next(n for n in rep.notes if n.startswith("wind model:"))
    assert "final wind model" in note and "Chapter III" in note and "stands in" in note
