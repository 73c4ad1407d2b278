"""Elements with memory (analogsim.runtime.memory): a relay with hysteresis,
defined here only, drives an integrator into a relaxation oscillation whose
triangle wave and switching instants are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
import analogsim.elements as elements
from analogsim.compile import compile_board
from analogsim.elements.base import ElementRule, ParamSpec
from analogsim.elements.modes import Memory, Surface
from analogsim.runtime.run import Machine

from tests.support import board_text

H = 0.5  # the relay's thresholds: +H and -H


def _relay_code(lock):
    def relay(x, a, b, k):
        s = lock.state(k)
        if s is None:  # no state yet (before the end of IC): the contact follows the sign of x
            s = x
        if isinstance(s, float):
            return a if s > 0 else b
        return np.where(np.asarray(s) > 0, a, b)

    return relay


def _emit(el, ctx):
    lock = ctx.modes()
    k = lock.remember(el.designator)
    ctx.constants.setdefault("_relay", _relay_code(lock))
    x, a, b = (ctx.net(i.net) for i in el.inputs)
    return f"_relay({x}, {a}, {b}, {k})"


def _memory(el, resolver):
    h = float(resolver.number(el, "h"))
    x = el.inputs[0].net
    to_b = (Surface(((x, -1.0),), -h, f"{el.designator} drops to b (x < -{h:g})"),)
    to_a = (Surface(((x, 1.0),), -h, f"{el.designator} picks up a (x > {h:g})"),)
    return Memory(
        initial=lambda nets: 1.0 if nets[x] > 0 else -1.0,
        surfaces=lambda state: to_b if state > 0 else to_a,
        after=lambda state, j: -state,
    )


RELAY = ElementRule(
    kind="hyst", aliases=("hysteresis",), prefix="C", family="comparator", min_inputs=3, max_inputs=3, gains=False,
    ports=("x", "a", "b"), params=(ParamSpec("h", "expr", default="0.5"),),
    equation="out = a after x rose above +h, b after x fell below -h", watched=False, emit=_emit, memory=_memory,
)


@pytest.fixture(autouse=True)
def relay_kind(monkeypatch):
    monkeypatch.setitem(elements.ELEMENTS, "hyst", RELAY)
    for alias in ("hyst", "hysteresis"):
        monkeypatch.setitem(elements.ALIASES, alias, RELAY)


OSCILLATOR = board_text(
    "operate 20",  # ten periods
    "param z0 = 0",
    "R1 ref p value=1",
    "R2 ref n value=-1",
    f"C1 hyst s z p n h={H}",  # s = +1 after z rose above +H, -1 after it fell below -H
    "A1 int z s ic=z0",  # z' = -s
    "channel z z",
    "channel s s",
)


def _triangle(z0: float, t: np.ndarray, until: float = 20.0):
    """The closed form: z and the switching instants from z(0) = z0."""
    s = 1.0 if z0 > 0 else -1.0  # the state at the end of IC
    instants, t0, z = [], 0.0, z0
    while True:
        target = -H if s > 0 else H
        t1 = t0 + abs(target - z)  # |z'| = 1
        if t1 > until:
            break
        instants.append(t1)
        t0, z, s = t1, target, -s
    s0 = 1.0 if z0 > 0 else -1.0
    out = np.empty_like(t)
    for i, ti in enumerate(t):
        k = np.searchsorted(instants, ti, side="left")  # switchings before ti
        start, zs, si = (0.0, z0, s0) if k == 0 else (instants[k - 1], H if (s0 > 0) == (k % 2 == 0) else -H, s0 * (-1) ** k)
        out[i] = zs - si * (ti - start)
    return out, np.array(instants)


def test_a_single_run_switches_at_the_exact_instants():
    compiled = compile_board(analogsim.loads(OSCILLATOR, "relax.board"))
    machine = Machine(compiled, samples=2001)
    machine.op(20.0)
    result = machine.result()
    exact, instants = _triangle(0.0, result.t)
    assert len(instants) == 20
    np.testing.assert_allclose(machine.switches.memories.times, instants, rtol=0, atol=1e-12)
    assert np.max(np.abs(result.traces["z"] - exact)) < 1e-6
    # the contact as the record shows it: +1 while z falls, -1 while it rises
    inside = np.min(np.abs(result.t[:, None] - instants[None, :]), axis=1) > 1e-9
    slope = np.sign(np.gradient(exact, result.t))
    assert np.all(result.traces["s"][inside & (slope != 0)] == -slope[inside & (slope != 0)])


def test_a_sweep_keeps_a_state_per_member():
    z0 = np.array([0.0, 0.2, -0.3, 0.45])
    r = analogsim.loads(OSCILLATOR, "relax.board").sweep("z0", z0, samples=2001)
    for j, v in enumerate(z0):
        exact, _ = _triangle(v, r.t)
        assert np.max(np.abs(r.traces["z"][j] - exact)) < 1e-6, v


def test_an_ensemble_keeps_a_state_per_member():
    ens = analogsim.loads(OSCILLATOR, "relax.board").ensemble(3, samples=2001)
    exact, _ = _triangle(0.0, ens.t)
    assert np.max(np.abs(ens.traces["z"] - exact[None, :])) < 1e-6


def test_the_real_machine_switches_near_the_ideal_instants():
    result = analogsim.loads(OSCILLATOR, "relax.board").run(profile="reac", samples=2001)
    exact, _ = _triangle(0.0, result.t)
    assert np.max(np.abs(result.traces["z"] - exact)) < 5e-3  # leakage, drift, finite gain: 1e-3 here
