"""Wind-model coefficients recovered from Table 1, and their interpolation."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from analogsim.record.wind_model import (
    SCALING_MAXIMA,
    CoefficientRow,
    WindModel,
    coefficients_from_frozen,
    load_wind_coefficients,
    recover_coefficients,
    write_wind_coefficients,
)
from analogsim.analysis.coefficients import FunctionModel
from analogsim.errors import ProblemError
from analogsim.io.resources import data_path

USABLE = [2.0, 3.0, 4.0, 5.0, 7.0, 8.0, 9.0]


def table1_calculated() -> dict[tuple[float, float], complex]:
    """Table 1's calculated column, read here with the csv module (not the code under test)."""
    with data_path("table1_frozen_system_function.csv").open() as stream:
        lines = [line for line in stream if not line.startswith("#")]
    return {
        (float(r["altitude_km"]), float(r["omega"])): complex(
            float(r["calculated_re"]), float(r["calculated_im"])
        )
        for r in csv.DictReader(lines)
    }


def frozen(row: CoefficientRow, omega: float) -> complex:
    """Equation (30), written out independently of the package."""
    jw = 1j * omega
    return (row.b0 + jw * row.b1) / (row.a0 + jw * jw + jw * row.a1)


@pytest.fixture(scope="module")
def rows():
    return recover_coefficients()


def test_shipped_coefficients_are_what_table1_gives(rows):
    shipped = load_wind_coefficients()
    assert [r.altitude_km for r in shipped] == [r.altitude_km for r in rows]
    for got, want in zip(shipped, rows):
        np.testing.assert_allclose(got.values(), want.values(), rtol=1e-10, atol=0)
        assert (got.usable, got.reason) == (want.usable, want.reason)


def test_usable_rows_and_reasons(rows):
    assert [r.altitude_km for r in rows] == [0.0, *USABLE[:4], 6.0, *USABLE[4:], 10.0]
    assert [r.altitude_km for r in rows if r.usable] == USABLE
    by_h = {r.altitude_km: r for r in rows}
    assert all(by_h[h].reason == "" for h in USABLE)
    assert "a1 = 2.369" in by_h[0.0].reason and "near 0 km" in by_h[0.0].reason
    assert "a1 = -0.1891 < 0" in by_h[6.0].reason
    assert "a1 = -0.005153 < 0" in by_h[10.0].reason and "-0.185" in by_h[10.0].reason


def test_usable_coefficients_lie_inside_the_scaling_maxima(rows):
    for row in rows:
        if row.usable:
            for name, limit in SCALING_MAXIMA.items():
                assert abs(getattr(row, name)) <= limit, (row.altitude_km, name)
            assert row.a0 > 0 and row.a1 > 0


def test_recovered_coefficients_reproduce_table1(rows):
    # Four equations, four unknowns: the recovery is exact, so (30) gives the table back.
    table = table1_calculated()
    for row in rows:
        for omega in (0.1, 0.01):
            want = table[(row.altitude_km, omega)]
            assert abs(frozen(row, omega) - want) <= 1e-10 * abs(want)


def test_two_frequency_solve_inverts_equation_30():
    known = np.array([0.021, 0.055, 0.0012, 0.0031])
    row = CoefficientRow(0.0, *known, usable=True)
    values = [frozen(row, w) for w in (0.1, 0.01)]
    np.testing.assert_allclose(coefficients_from_frozen((0.1, 0.01), values), known, rtol=1e-12)


def test_two_equal_frequencies_are_refused():
    with pytest.raises(ProblemError, match="singular"):
        coefficients_from_frozen((0.1, 0.1), (0.1 + 0.1j, 0.1 + 0.1j))


def test_write_then_load_round_trips(tmp_path, rows):
    path = write_wind_coefficients(rows, tmp_path / "coeffs.csv")
    again = load_wind_coefficients(path)
    assert [(r.altitude_km, r.usable, r.reason) for r in again] == [
        (r.altitude_km, r.usable, r.reason) for r in rows
    ]


@pytest.mark.parametrize(
    "text, match",
    [
        (
            "altitude_km,omega,calculated_re,usable\n",
            r"bad\.csv:1: error: missing column\(s\) calculated_im",
        ),
        (
            "altitude_km,omega,calculated_re,calculated_im,usable\n2,0.1,x,0.1,yes\n",
            r"bad\.csv:2: error: column calculated_re: expected a finite number, got 'x'",
        ),
        (
            "altitude_km,omega,calculated_re,calculated_im,usable\n2,0.1,0.1,0.1,maybe\n",
            r"bad\.csv:2: error: column usable: expected yes or no",
        ),
        (
            "altitude_km,omega,calculated_re,calculated_im,usable\n2,0.1,0.1,-0.1,yes\n",
            r"bad\.csv:2: error: altitude 2 km: the two-frequency method needs exactly two",
        ),
        ("# only a comment\n", r"empty table"),
    ],
)
def test_malformed_tables_are_refused_with_their_line(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ProblemError, match=match):
        recover_coefficients(path)


def test_missing_table_is_refused(tmp_path):
    with pytest.raises(ProblemError, match="cannot read"):
        recover_coefficients(tmp_path / "nowhere.csv")


# --- WindModel -------------------------------------------------------------


@pytest.fixture(scope="module")
def model():
    return WindModel.interim()


def test_model_corners_are_the_usable_altitudes(model):
    np.testing.assert_array_equal(model.corners, USABLE)


def test_model_is_linear_between_corners_and_flat_beyond(model, rows):
    by_h = {r.altitude_km: r for r in rows}
    # 6 km is not a corner: it lies halfway along the 5-7 km segment.
    assert model.a1(6.0) == pytest.approx(0.5 * (by_h[5.0].a1 + by_h[7.0].a1), rel=1e-14)
    assert model.b0(2.25) == pytest.approx(0.75 * by_h[2.0].b0 + 0.25 * by_h[3.0].b0, rel=1e-14)
    for h, end in ((0.0, 2.0), (-5.0, 2.0), (12.0, 9.0), (20.0, 9.0)):
        assert model.coefficients(h) == pytest.approx(tuple(by_h[end].values()), rel=1e-14)


def test_model_is_vectorized(model):
    h = np.linspace(0, 12, 25)
    assert model.a0(h).shape == (25,) and isinstance(model.a0(3.3), float)
    np.testing.assert_array_equal(model.b1(h), [model.b1(x) for x in h])


def test_b1_slope_is_piecewise_constant_and_zero_beyond_the_ends(model, rows):
    by_h = {r.altitude_km: r for r in rows}
    assert model.b1_slope(2.5) == pytest.approx(by_h[3.0].b1 - by_h[2.0].b1, rel=1e-12)
    assert model.b1_slope(6.0) == pytest.approx((by_h[7.0].b1 - by_h[5.0].b1) / 2, rel=1e-12)
    assert model.b1_slope(3.0) == model.b1_slope(3.5)  # right-continuous at a corner
    np.testing.assert_array_equal(model.b1_slope(np.array([0.0, 1.99, 9.0, 11.0])), 0.0)


def test_pieces_split_at_corners_in_either_direction(model):
    up = model.pieces(2.5, 7.5)
    assert [(a, b) for a, b, _ in up] == [
        (2.5, 3.0), (3.0, 4.0), (4.0, 5.0), (5.0, 7.0), (7.0, 7.5)
    ]
    down = model.pieces(9.5, 8.5)
    assert [(a, b) for a, b, _ in down] == [(9.5, 9.0), (9.0, 8.5)]
    for a, b, piece in up + down:
        for h in (a, 0.5 * (a + b), b):
            want = model.coefficients(h)
            assert piece.coefficients(h) == pytest.approx(want, rel=1e-13, abs=1e-18)


def test_bad_models_are_refused():
    with pytest.raises(ProblemError, match="strictly increasing"):
        WindModel([1.0, 1.0], [1, 1], [1, 1], [1, 1], [1, 1])
    with pytest.raises(ProblemError, match="one value per corner"):
        WindModel([1.0, 2.0], [1], [1, 1], [1, 1], [1, 1])
    with pytest.raises(ProblemError, match="no usable"):
        WindModel.from_rows([CoefficientRow(0.0, 1, 1, 1, 1, usable=False, reason="x")])
    with pytest.raises(ProblemError, match="b1_slope"):
        FunctionModel(0.1, 0.1, 0.1, lambda h: h).b1_slope(1.0)
