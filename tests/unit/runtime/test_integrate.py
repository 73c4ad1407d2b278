"""The solver loop (analogsim.runtime.integrate): corners move the solver's bound, the
samples come from the dense output, a recomputed step is the step it was."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import analogsim.runtime.integrate as integ
from analogsim.runtime.integrate import Stepper


def _kinked(t, y):
    # y' = |t - 1| - |t - 2.5|: continuous, with corners at 1 and 2.5 (a table driven by a time base)
    return np.array([abs(t - 1.0) - abs(t - 2.5)])


def _kinked_exact(t):
    # closed form of ∫0^t (|s - 1| - |s - 2.5|) ds
    def area(c):  # ∫0^t |s - c| ds
        return (c * c - (c - t) * abs(c - t)) / 2 if t >= 0 else 0.0

    return area(1.0) - area(2.5)


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23", "Radau", "BDF", "LSODA"])
def test_corners_are_step_ends_and_the_solution_is_exact(method):
    steps = []
    t_eval = np.linspace(0.0, 4.0, 41)
    run = Stepper(method, rtol=1e-10, atol=1e-12).integrate(
        _kinked, 0.0, 4.0, np.array([0.0]), t_eval, corners=[1.0, 2.5], on_step=lambda t, y: steps.append(t)
    )
    assert run.status == 0 and run.t.tolist() == t_eval.tolist()
    assert steps[0] == 0.0 and 1.0 in steps and 2.5 in steps and steps[-1] == 4.0  # no step straddles a corner
    exact = np.array([_kinked_exact(t) for t in t_eval])
    assert np.max(np.abs(run.y[0] - exact)) < 1e-8


def test_carrying_on_at_a_corner_costs_fewer_evaluations_than_restarting():
    corners = np.linspace(0.05, 9.95, 199)  # a noise generator's sample instants
    t_eval = np.linspace(0.0, 10.0, 11)
    fun = lambda t, y: np.array([y[1], -y[0]])  # noqa: E731
    run = Stepper("RK45", rtol=1e-9, atol=1e-12).integrate(fun, 0.0, 10.0, np.array([1.0, 0.0]), t_eval, corners)
    assert np.max(np.abs(run.y[0] - np.cos(t_eval))) < 1e-8
    bounds = [0.0, *corners, 10.0]
    restarts = sum(solve_ivp(fun, (a, b), [1.0, 0.0], method="RK45", rtol=1e-9, atol=1e-12).nfev for a, b in zip(bounds, bounds[1:]))
    assert run.nfev < 0.8 * restarts  # (each restart pays an initial-step estimate and a first evaluation)


def test_a_recomputed_step_is_the_step_it_was():
    fun = lambda t, y: np.array([y[1], -math.sin(y[0])])  # noqa: E731
    ends = []
    stepper = Stepper("DOP853", rtol=1e-10, atol=1e-12)
    stepper.integrate(fun, 0.0, 5.0, np.array([2.0, 0.0]), np.array([5.0]), on_steps=lambda t, y, *_: ends.append((t, y)))
    t, y = ends[0]
    for i in (1, len(t) // 2, len(t) - 1):
        dense = stepper.dense_between(fun, t[i - 1], y[:, i - 1], t[i])
        assert np.max(np.abs(dense(t[i]) - y[:, i])) <= 1e-14 * max(1.0, float(np.max(np.abs(y[:, i]))))


def test_step_ends_come_in_chunks_that_join_and_each_sample_comes_once(monkeypatch):
    monkeypatch.setattr(integ, "CHUNK_VALUES", 40)  # 20 step ends of 2 states a chunk
    fun = lambda t, y: np.array([y[1], -y[0]])  # noqa: E731
    chunks = []
    t_eval = np.linspace(0.0, 20.0, 57)
    run = Stepper("RK45", rtol=1e-8, atol=1e-10).integrate(
        fun, 0.0, 20.0, np.array([1.0, 0.0]), t_eval, on_steps=lambda st, sy, t, y: chunks.append((st, sy, t, y))
    )
    assert len(chunks) > 2
    for (a, ya, _, _), (b, yb, _, _) in zip(chunks, chunks[1:]):
        assert a[-1] == b[0] and np.array_equal(ya[:, -1], yb[:, 0])  # each chunk starts where the last ended
    assert chunks[0][0][0] == 0.0 and chunks[-1][0][-1] == 20.0
    handed = np.concatenate([c[2] for c in chunks])
    assert handed.tolist() == t_eval.tolist()
    assert np.array_equal(np.concatenate([c[3] for c in chunks], axis=1), run.y)


def test_unknown_methods_and_failures_are_reported():
    with pytest.raises(ValueError, match="method"):
        Stepper("Euler")
    blow_up = lambda t, y: y * y  # noqa: E731  (y = 1/(1 - t): finite-time blow-up at t = 1)
    run = Stepper("RK45", rtol=1e-8, atol=1e-10).integrate(blow_up, 0.0, 2.0, np.array([1.0]), np.array([0.5, 2.0]))
    assert run.status == -1 and run.message and 0.99 < run.t_failed < 1.01
    assert run.t.tolist() == [0.5] and run.y[0, 0] == pytest.approx(2.0, rel=1e-7)


@pytest.mark.parametrize("method", ["RK45", "RK23", "DOP853", "Radau"])
@pytest.mark.parametrize("held", [200_000, 7])  # all samples at the end, or a few at a time
def test_the_samples_are_scipy_s_dense_output_wherever_they_are_interpolated(method, held, monkeypatch):
    monkeypatch.setattr(integ, "SAMPLE_VALUES", held)
    fun = lambda t, y: np.array([y[1], -math.sin(y[0]) - 0.1 * y[1], 0.3 * y[0]])  # noqa: E731
    t_eval = np.linspace(0.0, 12.0, 301)
    y0 = np.array([2.0, 0.0, 0.0])
    run = Stepper(method, rtol=1e-9, atol=1e-12).integrate(fun, 0.0, 12.0, y0, t_eval)
    ref = solve_ivp(fun, (0.0, 12.0), y0, method=method, t_eval=t_eval, rtol=1e-9, atol=1e-12)
    assert run.nfev == ref.nfev  # the same steps ...
    assert np.max(np.abs(run.y - ref.y)) <= 1e-13 * np.max(np.abs(ref.y))  # ... and the same polynomials


def test_without_scipy_s_rk_dense_output_class_every_sample_is_interpolated_as_it_comes(monkeypatch):
    monkeypatch.setattr(integ, "RkDenseOutput", None)
    fun = lambda t, y: np.array([y[1], -y[0]])  # noqa: E731
    t_eval = np.linspace(0.0, 10.0, 101)
    run = Stepper("RK45", rtol=1e-10, atol=1e-12).integrate(fun, 0.0, 10.0, np.array([1.0, 0.0]), t_eval)
    assert np.max(np.abs(run.y[0] - np.cos(t_eval))) < 1e-8
