"""The lamps' search between the points they look at (analogsim.runtime.peaks): a
peak placed between every two points a lamp looks at (samples and step ends) is
found, its instant and its value to 1e-6, for integrators, summers, multipliers
and function generators, in single runs, sweeps and ensembles, against closed
forms; and the two reproducers of a missed overload."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

import analogsim
import analogsim.runtime.lamps as lamps_module
from analogsim.elements import ELEMENTS
from analogsim.elements.noise import NoiseSource

from tests.support import board_text

#: The parabola q(t) = C - K (t - t*)^2 of machine time, over a run of T seconds.
C, K, T = 1.01, 0.125, 4.0
HALF = math.sqrt((C - 1.0) / K)  # q passes the level this long before its peak
#: The spike of the function generator: 0 up to XB - EPS, 1.5 at XB, 0 from XB + EPS on.
SPIKE = 1.5
SOLVER = {"first_step": 0.02}  # (the first step does not depend on where the peak is)


def _parabola(tstar: str, extra: str = "") -> list[str]:
    """An oscillator that sets the solver's steps, a time base, and q, its sum, its product:
    q = -∫(20K·0.1t - 2K·t*) dt + C - K t*² (each polynomial: no error of the steps)."""
    return [
        f"operate {T}",
        "A1 int u w ic=0",
        "A2 int mw u ic=-0.5",
        "A3 inv w mw",
        "R1 ref r value=-1",
        "A4 int tb r*0.1 ic=0",
        f"P1 pot g r k={2 * K / 4}*{tstar}",
        f"A5 int q tb*{20 * K} g*4 {extra} ic={C}-{K}*{tstar}*{tstar}",
        "A6 sum s q*0.5 q*0.5",  # s = -q
        "M1 mul m q r",  # m = -q
    ]


def _spike(xb: float, rate: str, extra: str = "") -> list[str]:
    """A function generator of x = 0.05·rate·t² with a spike at ``xb``."""
    xb = float(xb)
    eps = min(1e-4, xb / 2)
    return [
        "table spike",
        f"0 0\n{xb - eps!r} 0\n{xb!r} {SPIKE}\n{xb + eps!r} 0\n1 0",
        "end",
        f"P2 pot c r k={rate}",
        "A7 int v c*0.1 ic=0",
        f"A8 int mx v {extra} ic=0",
        "A9 inv x mx",
        "F1 fgen f x table=spike",
    ]


class _Points:
    """The points every lamp looks at, recorded."""

    def __init__(self, monkeypatch):
        self.seen: list[np.ndarray] = []
        look = lamps_module.Lamps.look

        def recording(lamps, t, values, refine=None, steps=None):
            self.seen.append(np.array(t, dtype=float))
            return look(lamps, t, values, refine, steps)

        monkeypatch.setattr(lamps_module.Lamps, "look", recording)

    def take(self) -> np.ndarray:
        points, self.seen = np.unique(np.concatenate(self.seen)), []
        return points


def _between(points: np.ndarray) -> np.ndarray:
    """A peak instant strictly inside every interval of the points (off its middle)."""
    return points[:-1] + 0.43 * np.diff(points)


def _check(overloads, element: str, when: float, peak: float, peak_time: float) -> None:
    (o,) = [o for o in overloads if o.element == element]
    assert o.time == pytest.approx(when, abs=1e-6)
    assert o.peak == pytest.approx(peak, abs=1e-6)
    assert o.peak_time == pytest.approx(peak_time, abs=1e-6)


def _single(tstar: float, xb: float) -> analogsim.Board:
    return analogsim.loads(board_text("title peaks", f"param tstar = {tstar!r}", *_parabola("tstar"), *_spike(xb, "0.5")))


# -- the two reproducers of the issue ------------------------------------------------------------
def test_an_oscillator_peaking_between_two_samples_lights_its_lamp():
    # xdot = -1.01 sin t peaks at 1.01 at t = pi/2, between the two samples and between step ends
    board = analogsim.loads(board_text(
        "title sine", "operate 3.1385", "A1 int xdot x ic=0", "A2 int mx xdot ic=-1.01", "A3 inv x mx",
    ))
    result = board.run(samples=2)
    _check(result.overloads, "A1", math.asin(1 / 1.01), -1.01, math.pi / 2)


def test_a_function_generator_spiking_inside_a_step_lights_its_lamp():
    # x = 0.4 t^2 sweeps across the spike at 0.5 within one step; the spike's sides pass
    # the level at x = 0.5 -+ 1e-4/2 (1 of 2 on a straight line from 0 to 2 over 1e-4)
    board = analogsim.loads(board_text(
        "title spike", "operate 1.2",
        "table spike", "0 0", "0.4999 0", "0.5 2", "0.5001 0", "1 0", "end",
        "R1 ref r value=-1", "A1 int v r*0.8 ic=0", "A2 int mx v ic=0", "A3 inv x mx", "F1 fgen s x table=spike",
    ))
    result = board.run(samples=2)
    assert [o.element for o in result.overloads] == ["F1"]
    _check(result.overloads, "F1", math.sqrt(0.49995 / 0.4), 2.0, math.sqrt(0.5 / 0.4))


# -- single runs -------------------------------------------------------------------------------
def test_a_peak_between_every_two_points_of_a_run_is_found(monkeypatch):
    points = _Points(monkeypatch)
    _single(2.0, 0.2).run(samples=2, **SOLVER)
    reference = points.take()
    assert reference.size > 8
    for tstar in _between(reference).tolist():
        xb = 0.05 * 0.5 * tstar**2  # the spike where x = 0.025 t^2 passes it, at tstar
        eps = min(1e-4, xb / 2)
        result = _single(float(tstar), xb).run(samples=2, **SOLVER)
        seen = points.take()
        assert seen.size == reference.size and np.abs(seen - reference).max() < 1e-6  # the same points
        crossing = max(tstar - HALF, 0.0)
        _check(result.overloads, "A5", crossing, C, tstar)
        _check(result.overloads, "A6", crossing, -C, tstar)
        _check(result.overloads, "M1", crossing, -C, tstar)
        _check(result.overloads, "F1", math.sqrt((xb - eps / 3) / 0.025), SPIKE, tstar)


def test_a_step_is_searched_only_when_its_bound_comes_near_the_level(monkeypatch):
    from analogsim.runtime.peaks import PeakSearch

    searched = []
    peaks = PeakSearch.peaks
    monkeypatch.setattr(PeakSearch, "peaks", lambda self, at, ta, tb, w, m: searched.append(w) or peaks(self, at, ta, tb, w, m))
    board = analogsim.load("patchboards/harmonic_oscillator.board")  # every output within 0.5
    assert board.run().overloads == [] and searched == []


def test_the_function_generator_hook_bounds_its_table_over_the_range_swept():
    rule = ELEMENTS["fgen"]
    board = analogsim.loads(board_text("table t", "0 0", "0.5 2", "1 -1", "end", "F1 fgen f x table=t", "R1 ref x value=0.1"))
    el = board.elements[0]
    low, high = rule.extremes(el, board, [(np.array([0.1, 0.6, 0.0]), np.array([0.4, 0.9, 1.0]))])
    assert np.allclose(low, [0.4, -0.4, -1.0]) and np.allclose(high, [1.6, 1.4, 2.0])


# -- sweeps ------------------------------------------------------------------------------------
SWEPT_XB = 2e-6  # (a pot sets each member's rate: at most 1, for the earliest peak too)


def _swept() -> analogsim.Board:
    # member j: the parabola peaks at tstar_j, and x = 0.05·rate_j·t² reaches the spike then
    return analogsim.loads(board_text(
        "title swept peaks", "param tstar = 2", f"param rate = {SWEPT_XB!r}/(0.05*tstar*tstar)",
        *_parabola("tstar"), *_spike(SWEPT_XB, "rate"),
    ))


def test_a_peak_between_every_two_points_of_a_sweep_is_found_in_every_member(monkeypatch):
    points = _Points(monkeypatch)
    board = _swept()
    members = 16
    for _ in range(3):  # as many members as intervals (the solver's error norm is over all of them)
        board.sweep("tstar", np.full(members, 2.0), samples=2, **SOLVER)
        reference = points.take()
        if reference.size - 1 == members:
            break
        members = reference.size - 1
    tstars = _between(reference).tolist()
    result = board.sweep("tstar", tstars, samples=2, **SOLVER)
    seen = points.take()
    assert seen.size == reference.size and np.abs(seen - reference).max() < 1e-6
    eps = min(1e-4, SWEPT_XB / 2)
    for j, tstar in enumerate(tstars):
        mine = result.overloads_of(j)
        crossing = max(tstar - HALF, 0.0)
        _check(mine, "A5", crossing, C, tstar)
        _check(mine, "A6", crossing, -C, tstar)
        _check(mine, "M1", crossing, -C, tstar)
        _check(mine, "F1", tstar * math.sqrt((SWEPT_XB - eps / 3) / SWEPT_XB), SPIKE, tstar)


# -- ensembles -------------------------------------------------------------------------------
NOISE_Q, NOISE_DT, SEED, EPS_Q, EPS_X = 1e-3, 0.5, 4, 0.02, 0.002


def _noise_integral(z: np.ndarray, t: float) -> float:
    """∫₀ᵗ of the straight lines through the samples ``z`` every NOISE_DT."""
    k = min(int(t // NOISE_DT), z.size - 2)
    whole = NOISE_DT * float(np.sum(z[:k] + z[1 : k + 1])) / 2
    s = t - k * NOISE_DT
    return whole + s * z[k] + s * s * (z[k + 1] - z[k]) / (2 * NOISE_DT)


def test_a_peak_between_points_is_found_in_every_member_of_an_ensemble():
    # q and x move with each member's own noise record: q = parabola - EPS_Q ∫z, x = 0.025 t² + EPS_X ∫z
    tstar, xb = 2.3, 0.025 * 2.3**2
    board = analogsim.loads(board_text(
        "title ensemble peaks", f"param tstar = {tstar}",
        f"N1 noise nz q={NOISE_Q} dt={NOISE_DT} seed={SEED}",
        *_parabola("tstar", extra=f"nz*{EPS_Q}"), *_spike(xb, "0.5", extra=f"nz*{EPS_X}"),
    ))
    members = 6
    result = board.ensemble(members, t_eval=np.linspace(0, T, 2), **SOLVER)
    z = NoiseSource(NOISE_Q, NOISE_DT, SEED).for_members(members).samples(np.arange(int(T / NOISE_DT) + 2))
    eps = min(1e-4, xb / 2)
    for m in range(members):
        def q(t, zm=z[m]):
            return C - K * (t - tstar) ** 2 - EPS_Q * _noise_integral(zm, t)

        def x(t, zm=z[m]):
            return 0.025 * t * t + EPS_X * _noise_integral(zm, t)

        best = minimize_scalar(lambda t: -q(t), bounds=(tstar - 1, tstar + 1), method="bounded", options={"xatol": 1e-10})
        crossing = brentq(lambda t: q(t) - 1.0, 0.0, best.x, xtol=1e-13)
        mine = result.overloads_of(m)
        _check(mine, "A5", crossing, q(best.x), best.x)
        _check(mine, "A6", crossing, -q(best.x), best.x)
        _check(mine, "M1", crossing, -q(best.x), best.x)
        spike = brentq(lambda t: x(t) - xb, 0.5, T, xtol=1e-13)
        _check(mine, "F1", brentq(lambda t: x(t) - (xb - eps / 3), 0.5, T, xtol=1e-13), SPIKE, spike)


# -- the clipping of the reac profile -------------------------------------------------------------
def _clipping():
    from analogsim.machine.effects import parse_nonideal
    from analogsim.machine.profiles import get_profile

    reac = get_profile("reac")
    return reac.with_(nonideal=parse_nonideal(["off", "clipping=on"], reac.nonideal))


CLIPPED_C, CLIPPED_K = 0.5525, 0.0625  # q = C - K (t - t*)^2; s = -2q passes the clip level 1.1 at its peak


def _clipped_board() -> analogsim.Board:
    # the gains of the REAC (1 and 10) and pots for the rest
    return analogsim.loads(board_text(
        "title clipped peak", "param tstar = 2", f"operate {T}",
        "A1 int u w ic=0", "A2 int mw u ic=-0.5", "A3 inv w mw",
        "R1 ref r value=-1", "P0 pot r1 r k=0.1", "A4 int tb r1 ic=0", "P3 pot a tb k=0.125",
        "P1 pot g r k=0.125*tstar", f"A5 int q a*10 g ic={CLIPPED_C}-{CLIPPED_K}*tstar*tstar",
        "A6 sum s q q",
    ))


def _clipped_instants(tstar: float) -> tuple[float, float]:
    """When s = -2q first passes the level, and when it first reaches the clip level."""
    return (tstar - math.sqrt((2 * CLIPPED_C - 1.0) / (2 * CLIPPED_K)),
            tstar - math.sqrt((2 * CLIPPED_C - 1.1) / (2 * CLIPPED_K)))


def test_a_clipped_peak_between_every_two_points_is_found_on_the_reac_profile(monkeypatch):
    points = _Points(monkeypatch)
    board, profile = _clipped_board(), _clipping()
    board.run(samples=2, profile=profile, **SOLVER)
    reference = points.take()
    inside = [t for t in _between(reference).tolist() if _clipped_instants(t)[0] > 0]
    assert len(inside) > 6
    for tstar in inside:
        result = board.run(samples=2, profile=profile, params={"tstar": tstar}, **SOLVER)
        points.take()
        crossing, clipped = _clipped_instants(tstar)
        _check(result.overloads, "A6", crossing, -1.1, clipped)
        assert result.overloads[0].clipped
    sweep = board.sweep("tstar", inside, samples=2, profile=profile, **SOLVER)
    for j, tstar in enumerate(inside):
        crossing, clipped = _clipped_instants(tstar)
        _check(sweep.overloads_of(j), "A6", crossing, -1.1, clipped)
