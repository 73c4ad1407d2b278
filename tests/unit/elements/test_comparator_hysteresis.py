"""The comparator's hysteresis (``cmp ... hyst=H``): a relay with memory.

Reference values are closed forms: a relaxation oscillator (an integrator
charged at unit rate by the relay, the relay reading the integrator) draws a
triangle wave between -H and +H whose corners are H or 2H seconds apart, and
a relay read by a sine of amplitude A picks up and drops out where
A sin t = ±H."""

from __future__ import annotations

import math

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.errors import DiagnosticsError
from analogsim.runtime.run import Machine

from tests.support import board_text

H = 0.5
PERIODS = 10
UNTIL = PERIODS * 4 * H  # |z'| = 1: a period is 4H seconds


def relaxation(hyst: float = H, until: float = UNTIL) -> str:
    return board_text(
        f"operate {until}",
        "param z0 = 0",
        "R1 ref p value=1",
        "R2 ref n value=-1",
        f"C1 cmp s z p n hyst={hyst}",  # s = +1 after z rose above +H, -1 after it fell below -H
        "A1 int z s ic=z0",  # z' = -s
        "channel z z",
        "channel s s",
    )


def triangle(z0: float, t: np.ndarray, h: float = H, until: float = UNTIL):
    """z(t) and the switching instants, from z(0) = z0 with |z0| < h."""
    s = 1.0 if z0 > 0 else -1.0  # the end of IC: a (s = +1) when z > 0, else b
    corners = [(0.0, z0, s)]  # (instant, z there, contact from there on)
    while True:
        t0, z, s = corners[-1]
        target = -h if s > 0 else h  # z' = -s runs towards the threshold that flips s
        t1 = t0 + abs(target - z)
        if t1 > until:
            break
        corners.append((t1, target, -s))
    starts = np.array([c[0] for c in corners])
    k = np.searchsorted(starts, t, side="right") - 1
    z = np.array([corners[i][1] for i in k]) - np.array([corners[i][2] for i in k]) * (t - starts[k])
    return z, starts[1:]


def test_the_relaxation_oscillator_draws_its_triangle_with_exact_instants():
    machine = Machine(compile_board(analogsim.loads(relaxation(), "relax.board")), samples=4001)
    machine.op(UNTIL)
    result = machine.result()
    exact, instants = triangle(0.0, result.t)
    assert len(instants) == 2 * PERIODS  # two change-overs a period
    np.testing.assert_allclose(machine.switches.memories.times, instants, rtol=0, atol=1e-10)
    assert np.max(np.abs(result.traces["z"] - exact)) < 1e-6
    assert np.max(np.abs(result.traces["z"])) <= H + 1e-9  # it turns exactly at the thresholds


@pytest.mark.parametrize("z0, contact", [(0.2, 1.0), (-0.2, -1.0), (0.0, -1.0)])
def test_at_the_end_of_ic_the_contact_takes_a_when_x_is_positive(z0, contact):
    result = analogsim.loads(relaxation(), "relax.board").run(until=0.1, params={"z0": z0}, samples=11)
    assert result.traces["s"][0] == contact
    np.testing.assert_allclose(result.traces["z"], z0 - contact * result.t, rtol=0, atol=1e-12)


def sine_relay(hyst, amplitude: float = 0.8, until: float = 4 * math.pi) -> str:
    """A relay read by x = -A sin t, from an oscillator on the board."""
    return board_text(
        f"operate {until}",
        "R1 ref p value=1",
        "R2 ref n value=-1",
        "A1 int x c ic=0",  # x' = -c
        f"A2 int mc x ic=-{amplitude}",  # mc' = -x
        "A3 inv c mc",  # c = -mc: x'' = -x, x(0) = 0, x'(0) = -A
        f"C1 cmp s x p n{'' if hyst is None else f' hyst={hyst}'}",
        "channel x x",
        "channel s s",
    )


def test_the_contact_stays_where_it_is_between_the_thresholds():
    a_amp = 0.8
    result = analogsim.loads(sine_relay(H, a_amp), "sine.board").run(samples=8001)
    t = result.t
    np.testing.assert_allclose(result.traces["x"], -a_amp * np.sin(t), rtol=0, atol=1e-6)
    # x = 0 at the end of IC: b; x = -A sin t rises through +H at t = π + asin(H/A) (a),
    # falls through -H at 2π + asin(H/A) (b), and rises through +H again at 3π + asin(H/A)
    up = math.asin(H / a_amp)
    picks, drop = (math.pi + up, 3 * math.pi + up), 2 * math.pi + up
    expected = np.where(((t > picks[0]) & (t < drop)) | (t > picks[1]), 1.0, -1.0)
    away = np.min(np.abs(t[:, None] - np.array([*picks, drop])[None, :]), axis=1) > 1e-6
    assert np.array_equal(result.traces["s"][away], expected[away])


def test_a_sweep_and_an_ensemble_keep_a_contact_per_member():
    board = analogsim.loads(relaxation(), "relax.board")
    z0 = np.array([0.0, 0.2, -0.3, 0.45])
    swept = board.sweep("z0", z0, samples=2001)
    for j, v in enumerate(z0):
        exact, _ = triangle(v, swept.t)
        assert np.max(np.abs(swept.traces["z"][j] - exact)) < 1e-6, v
    ensemble = board.ensemble(3, samples=2001)
    exact, _ = triangle(0.0, ensemble.t)
    assert np.max(np.abs(ensemble.traces["z"] - exact[None, :])) < 1e-6


def test_the_real_machine_runs_it_near_the_ideal_triangle():
    result = analogsim.loads(relaxation(), "relax.board").run(profile="reac", samples=2001)
    exact, _ = triangle(0.0, result.t)
    # leakage, drift and finite gain move the corners by about 1e-3 over ten periods
    assert np.max(np.abs(result.traces["z"] - exact)) < 5e-3


def test_no_hysteresis_is_the_plain_relay():
    a = analogsim.loads(sine_relay(0), "a.board").run(samples=801)
    b = analogsim.loads(sine_relay(None), "b.board").run(samples=801)
    assert np.array_equal(a.traces["s"], b.traces["s"]) and np.array_equal(a.traces["x"], b.traces["x"])
    # it changes over where x crosses zero: at π and 2π and 3π
    t = a.t
    away = np.min(np.abs(t[:, None] - np.pi * np.arange(1, 4)[None, :]), axis=1) > 1e-6
    assert np.array_equal(a.traces["s"][away], np.where(-np.sin(t) > 0, 1.0, -1.0)[away])


@pytest.mark.parametrize("hyst", ["-0.1", "1.5"])
def test_a_hysteresis_outside_one_machine_unit_is_refused(hyst):
    with pytest.raises(DiagnosticsError, match=rf"comparator C1: hyst={float(hyst):g} is outside 0 ≤ hyst ≤ 1"):
        compile_board(analogsim.loads(relaxation(hyst=hyst), "relax.board"))
