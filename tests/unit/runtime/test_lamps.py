"""Overload lamps (analogsim.runtime.lamps): the crossing instant on the dense output,
the peak, the tolerance, continuity between looks; and the lamps of every
member of an ensemble against the closed form of its own record."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim
from analogsim.elements.noise import NoiseSource
from analogsim.runtime.lamps import OVERLOAD_TOLERANCE, Lamps, crossing

from tests.support import board_text


def _exact_refine(f):
    def refine(w, m, ta, tb):
        return crossing(lambda t: abs(f(t)) - 1.0, ta, tb)

    return refine


def test_a_lamp_lights_at_the_root_not_at_a_point():
    f = lambda t: 1.5 * np.sin(t)  # noqa: E731
    t = np.linspace(0.0, 3.0, 7)  # coarse: the crossing lies between two points
    lamps = Lamps(1, 1.0)
    lamps.look(t, f(t)[None, :, None], _exact_refine(f))
    (lamp,) = lamps.lit()
    assert lamp.time == pytest.approx(math.asin(1 / 1.5), abs=1e-14)
    assert lamp.peak == pytest.approx(1.5 * math.sin(1.5)) and lamp.peak_time == 1.5


def test_touching_the_level_is_no_overload():
    lamps = Lamps(2, 1.0)
    t = np.linspace(0.0, 1.0, 5)
    values = np.stack([np.full(5, 1.0 + OVERLOAD_TOLERANCE / 2), np.array([0, 0.5, 1.0, 0.5, 0])])[:, :, None]
    lamps.look(t, values)
    assert lamps.lit() == []


def test_a_crossing_between_two_looks_is_found_from_the_last_point():
    f = lambda t: t  # noqa: E731
    lamps = Lamps(1, 1.0)
    lamps.look(np.array([0.0, 0.5, 0.9]), np.array([0.0, 0.5, 0.9])[None, :, None], _exact_refine(f))
    lamps.look(np.array([1.2, 1.5]), np.array([1.2, 1.5])[None, :, None], _exact_refine(f))
    assert lamps.lit()[0].time == pytest.approx(1.0, abs=1e-14)
    # a stretch passed without looking member by member keeps the continuity too
    lamps = Lamps(1, 1.0)
    lamps.passed(0.9, np.array([[0.9]]))
    lamps.look(np.array([1.2]), np.array([[[1.2]]]), _exact_refine(f))
    assert lamps.lit()[0].time == pytest.approx(1.0, abs=1e-14)


def test_beyond_the_level_from_the_start_lights_at_the_start():
    lamps = Lamps(1, 1.0)
    lamps.look(np.array([0.0, 1.0]), np.array([[[1.2], [1.1]]]))
    assert lamps.lit()[0].time == 0.0 and lamps.lit()[0].peak == 1.2


def test_a_non_finite_output_is_named():
    lamps = Lamps(3, 1.0)
    values = np.zeros((3, 2, 1))
    values[2, 1, 0] = np.nan
    with pytest.raises(FloatingPointError) as info:
        lamps.look(np.array([0.0, 1.0]), values)
    assert info.value.args == (2,)


# y' = -10 x, x the straight-line noise record: y is piecewise quadratic, its crossings of |y| = 1 solvable
WALK = board_text(
    "title random walk",
    "operate 2",
    "param seed = 2",
    "N1 noise x q=2.5e-3 dt=0.1 seed=seed",
    "A1 int y x*10 ic=0",
    "channel y y",
)


def _first_crossing(z: np.ndarray, dt: float) -> float | None:
    """The first t with |y(t)| = 1, y(0) = 0, y' = -10 x, x linear between the samples z_k at k·dt."""
    y = 0.0
    for k in range(len(z) - 1):
        a, b = z[k], z[k + 1]
        # y(k dt + s) = y - 10 (a s + (b - a) s² / (2 dt)), 0 <= s <= dt
        c2, c1 = -10 * (b - a) / (2 * dt), -10 * a
        roots = []
        for level in (1.0, -1.0):
            poly = np.roots([c2, c1, y - level]) if c2 != 0 else np.array([(level - y) / c1])
            roots += [r.real for r in np.atleast_1d(poly) if abs(r.imag) < 1e-12 and 0 <= r.real <= dt]
        if roots:
            return k * dt + min(roots)
        y += c1 * dt + c2 * dt * dt
    return None


def test_every_member_of_an_ensemble_lights_at_its_own_closed_form_crossing():
    board = analogsim.loads(WALK)
    members = 60
    ens = board.ensemble(members, t_eval=np.linspace(0, 2, 5))  # coarse samples: the lamps find the roots
    source = NoiseSource(2.5e-3, 0.1, 2).for_members(members)
    z = source.samples(np.arange(21))  # (members, samples 0..20)
    expected = {m: _first_crossing(z[m], 0.1) for m in range(members)}
    lit = {o.member: o.time for o in ens.overloads}
    assert {m for m, t in expected.items() if t is not None} == set(lit)
    assert len(lit) > 5
    for m, t in lit.items():
        assert t == pytest.approx(expected[m], abs=1e-9)


def test_a_batch_searches_a_crossing_only_once_the_overload_is_confirmed():
    calls = []

    def counted(f):
        exact = _exact_refine(f)

        def refine(w, m, ta, tb):
            calls.append((w, m))
            return exact(w, m, ta, tb)

        return refine

    # member 0 ends at full scale within the tolerance (no overload): no search;
    # member 1 first passes the level by less than the tolerance, then by more: the
    # search happens when it is confirmed, and finds the first crossing
    touch = lambda t: 1.0 + OVERLOAD_TOLERANCE * t / 4  # noqa: E731
    rise = lambda t: t  # noqa: E731
    lamps = Lamps(1, 1.0, members=2, defer=True)
    t1 = np.array([0.0, 0.5, 1.0 + OVERLOAD_TOLERANCE / 2])
    lamps.look(t1, np.stack([np.minimum(touch(t1), 1.0 + OVERLOAD_TOLERANCE / 8), rise(t1)], axis=-1)[None], counted(rise))
    assert calls == []
    t2 = np.array([1.1, 1.5])
    lamps.look(t2, np.stack([np.full(2, 1.0), rise(t2)], axis=-1)[None], counted(rise))
    assert calls == []  # (confirmed, but searched only when the lamps are read)
    (lamp,) = lamps.lit()
    assert calls == [(0, 1)] and lamp.member == 1 and lamp.time == pytest.approx(1.0, abs=1e-14) and lamp.peak == 1.5
    undeferred = Lamps(1, 1.0, members=2)
    undeferred.look(t1, np.stack([np.full(3, 1.0), rise(t1)], axis=-1)[None], _exact_refine(rise))
    undeferred.look(t2, np.stack([np.full(2, 1.0), rise(t2)], axis=-1)[None], _exact_refine(rise))
    assert undeferred.lit() == [lamp]


def test_a_sweep_whose_members_end_at_full_scale_lights_nothing():
    board = analogsim.loads(board_text(
        "param k = 0.5",
        "R1 ref r value=-1",
        "P1 pot p r k=0.05",
        "A1 int h p ic=0",  # reaches exactly full scale at t = 20
        "P2 pot q r k=k",
        "A2 int y q ic=0",
        "operate 20",
    ), "full.board")
    r = board.sweep("k", np.linspace(0.01, 0.04, 5))
    assert r.overloads == [] and r.members == 5
    assert np.allclose(r.final["h"], 1.0, atol=1e-12)
