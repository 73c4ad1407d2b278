"""The function generator's scalar code agrees with the batch code (np.interp) on every input."""

from __future__ import annotations

import numpy as np

from analogsim.elements.functions import scalar_table

EXTREMES = [0.0, -0.0, 1.0, -1.0, 1e308, -1e308, 1.7976931348623157e308, -1.7976931348623157e308, 5e-324, -5e-324,
            1e-300, 0.5, 1e154, np.inf, -np.inf, np.nan]


def _same(a: float, b: float) -> bool:
    return (a != a and b != b) or a == b


def _agree(xs, ys, points) -> list:
    f = scalar_table(tuple(map(float, xs)), tuple(map(float, ys)))
    wrong = []
    for v in points:
        want = float(np.interp(v, np.array(xs), np.array(ys)))
        if not _same(f(float(v)), want):
            wrong.append((xs, ys, v, f(float(v)), want))
    return wrong


def test_the_issues_table_read_at_its_middle_breakpoint():
    """0 1e308 / 0.5 -1e308 / 1 0 at 0.5: the scalar code computed -1e308 + inf*0 = NaN."""
    f = scalar_table((0.0, 0.5, 1.0), (1e308, -1e308, 0.0))
    assert f(0.5) == -1e308 == np.interp(0.5, [0, 0.5, 1], [1e308, -1e308, 0])


@np.errstate(all="ignore")
def test_scalar_and_batch_code_agree_on_random_tables_with_extremes():
    rng = np.random.default_rng(7)
    wrong = []
    for _ in range(400):
        n = int(rng.integers(2, 6))
        xs = np.sort(rng.choice([*rng.normal(size=6) * 10.0 ** rng.integers(-300, 300, 6), -1e308, 1e308, 0.0], n, replace=False))
        if np.any(np.diff(xs) <= 0):
            continue
        ys = rng.choice([*rng.normal(size=4), *EXTREMES[:10]], n)
        inside = xs[0] + (xs[-1] - xs[0]) * rng.random(20)
        wrong += _agree(xs, ys, [*EXTREMES, *xs, *inside, *np.nextafter(xs, np.inf), *np.nextafter(xs, -np.inf)])
    assert wrong == []
