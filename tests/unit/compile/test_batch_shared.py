"""The per-instant batch code of sweeps and ensembles: what is the same for every
member is computed once, as floats, and the result is still every member's own."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.compile import compile_board
from analogsim.elements.noise import BLOCK, NoiseSource
from analogsim.errors import BoardError
from analogsim.machine.profiles import get_profile
from analogsim.runtime.sweep import member_initial_state

from tests.support import BOARDS, board_text


def _shared_states(compiled) -> list[int]:
    return [i for i, el in enumerate(compiled.state_elements) if compiled.net_index(el.output) in compiled.batch.shared]


def _members_states(compiled, x0: np.ndarray, members: int, seed: int = 0) -> np.ndarray:
    """States (n, members) around ``x0``, equal in every member where the state is shared."""
    rng = np.random.default_rng(seed)
    x = np.asarray(x0, dtype=float).reshape(compiled.n_states, -1) + 0.2 * rng.standard_normal((compiled.n_states, members))
    shared = _shared_states(compiled)
    x[shared] = x[shared, :1]
    return x


def _member_rhs(compiled, member: int):
    """The one-state right-hand side of an ensemble member: the single-state code
    with every noise generator's record replaced by that member's row (array path)."""
    ns = dict(compiled.rhs.__globals__)
    for name, value in compiled.rhs_batch.__globals__.items():
        if isinstance(value, NoiseSource) and value.members:
            ns[name] = lambda t, src=value: float(src(np.asarray(t))[member])  # a 0-d array: the array path
    exec(compile(compiled.source, "<member>", "exec"), ns)
    return ns["_rhs"], ns["_nets"]


WIND_SHARED = {"-ref", "hrate", "h", "a0bar", "a1bar", "-b0bar", "b1bar", "db1bar", "a1b1", "p2", "p3", "p4", "B2"}


def test_wind_ensemble_shares_the_time_base_and_its_functions():
    board = analogsim.load(BOARDS / "wind_filter_forward.board")
    members = 8
    compiled = compile_board(board, ensemble=members)
    assert {compiled.net_names[k] for k in compiled.batch.shared} == WIND_SHARED
    assert "_float(x[0, 0])" in compiled.batch.source and "_nets_batch" in compiled.batch.source
    x0 = compile_board(board).initial_state()
    x = _members_states(compiled, x0[:, None], members)
    values = compiled.batch.nets(1.37, x)
    for k, v in enumerate(values):
        if k in compiled.batch.shared:
            assert type(v) is float, compiled.net_names[k]
        else:
            assert np.shape(v) == (members,), compiled.net_names[k]
    assert compiled.batch.noise and compiled.batch.ensemble == members
    # every member's own right-hand side, at sample instants and between them
    rhs = [_member_rhs(compiled, j) for j in range(members)]
    for t in (0.0, 0.01, 1.37, 2.005, 10.24, 6.999):
        d = compiled.rhs_batch(t, x.reshape(-1)).reshape(compiled.n_states, members)
        got = compiled.batch.nets(t, x)
        for j, (rhs_j, nets_j) in enumerate(rhs):
            np.testing.assert_allclose(d[:, j], rhs_j(t, x[:, j]), rtol=1e-13, atol=1e-15)
            want = nets_j(t, x[:, j])
            np.testing.assert_allclose([np.broadcast_to(v, (members,))[j] for v in got], want, rtol=1e-13, atol=1e-15)


def test_the_trajectory_nets_of_an_ensemble_are_not_scalarized():
    board = analogsim.load(BOARDS / "wind_filter_forward.board")
    compiled = compile_board(board, ensemble=3)
    single = compile_board(board)
    rng = np.random.default_rng(1)
    X = rng.standard_normal((compiled.n_states, 40))  # a trajectory: 40 samples, member 0's record
    t = np.linspace(0.0, 7.0, 40)
    for got, want in zip(compiled.nets(t, X), single.nets(t, X)):
        np.testing.assert_allclose(np.broadcast_to(got, (40,)), np.broadcast_to(want, (40,)), rtol=1e-13, atol=1e-15)


def test_sysfun_sweep_matches_one_compile_per_member():
    board = analogsim.load(BOARDS / "sysfun_sweep.board")
    values = np.linspace(0.001, 1.0, 5)
    compiled = compile_board(board, sweep={"omega": values})
    shared = {compiled.net_names[k] for k in compiled.batch.shared}
    assert {"h", "a0", "a1", "b0", "b1", "c6"} <= shared
    assert not shared & {"Hr", "dHr", "Hi", "dHi", "c2", "d6"}
    x0 = member_initial_state(compiled, board, {}, "omega", values)
    x = _members_states(compiled, x0, len(values), seed=2)
    for t in (0.0, 3.3, 19.9):
        d = compiled.rhs_batch(t, x.reshape(-1)).reshape(compiled.n_states, -1)
        got = compiled.batch.nets(t, x)
        for j, v in enumerate(values):
            one = compile_board(board, params={"omega": float(v)})
            np.testing.assert_allclose(d[:, j], one.rhs(t, x[:, j]), rtol=1e-13, atol=1e-15)
            want = one.nets_point(t, x[:, j])
            np.testing.assert_allclose([np.broadcast_to(g, (len(values),))[j] for g in got], want, rtol=1e-13, atol=1e-15)


def test_sysfun_sweep_on_the_real_machine_matches_one_compile_per_member():
    board = analogsim.load(BOARDS / "sysfun_sweep.board")
    profile = get_profile("reac").with_nonideal(pot_loading=None)  # a loaded pot cannot be swept in one batch
    values = np.linspace(0.1, 0.9, 3)
    compiled = compile_board(board, profile=profile, sweep={"omega": values})
    assert compiled.batch.shared and compiled.batch.source
    x0 = member_initial_state(compiled, board, {}, "omega", values)
    x = _members_states(compiled, x0, len(values), seed=3)
    d = compiled.rhs_batch(4.0, x.reshape(-1)).reshape(compiled.n_states, -1)
    for j, v in enumerate(values):
        one = compile_board(board, profile=profile, params={"omega": float(v)})
        np.testing.assert_allclose(d[:, j], one.rhs(4.0, x[:, j]), rtol=1e-13, atol=1e-15)


SWEPT_IC = board_text(
    "param a = 0.5",
    "param b = a/2",
    "R1 ref r value=-1",
    "P1 pot p r k=0.1",
    "A1 int y p ic=a",  # IC names the swept param
    "A2 int z p ic=0.2",  # shared
    "A3 int v p ic=b",  # IC from a param computed from the swept one
    "P2 pot q r k=0.3*a",
    "A4 int u p ic=q",  # IC from a net that depends on the swept param
    "P3 pot k2 r k=b",  # a pot set from a param computed from the swept one
    "A5 sum l k2",
    "A6 sum w z",
    "A7 sum s y z",
    "channel y y",
)


def test_an_integrator_whose_ic_depends_on_the_swept_param_keeps_varying():
    board = analogsim.loads(SWEPT_IC, "ic.board")
    values = np.array([0.1, 0.4, 0.8])
    compiled = compile_board(board, sweep={"a": values})
    shared = {compiled.net_names[k] for k in compiled.batch.shared}
    assert shared == {"r", "p", "z", "w"}
    x0 = member_initial_state(compiled, board, {}, "a", values)
    for i in _shared_states(compiled):
        assert np.all(x0[i] == x0[i, 0])
    d = compiled.rhs_batch(0.5, x0.reshape(-1)).reshape(compiled.n_states, -1)
    got = compiled.batch.nets(0.5, x0)
    for j, v in enumerate(values):
        one = compile_board(board, params={"a": float(v)})
        np.testing.assert_array_equal(x0[:, j], one.initial_state())
        np.testing.assert_allclose(d[:, j], one.rhs(0.5, x0[:, j]), rtol=1e-14)
        want = list(one.nets_point(0.5, x0[:, j]))
        np.testing.assert_allclose([np.broadcast_to(g, (3,))[j] for g in got], want, rtol=1e-14)
    # the pot set from b = a/2 takes each member's b
    assert np.broadcast_to(got[compiled.net_index("k2")], (3,)) == pytest.approx(-values / 2)


def test_a_setting_a_sweep_cannot_vary_is_refused_not_ignored():
    board = analogsim.loads(SWEPT_IC + "A8 lim l2 z lo=-a hi=1\n", "ic.board")
    with pytest.raises(BoardError, match=r"A8: its setting lo=-a depends on the swept param \(a\).*one at a time"):
        compile_board(board, sweep={"a": np.array([0.1, 0.4])})
    compile_board(board)  # (the board itself is fine)


def test_clipping_takes_floats_and_rows_in_the_batch_code():
    board = analogsim.loads(board_text(
        "param a = 0.5",
        "R1 ref r value=-1",
        "P1 pot p r k=0.5",
        "A1 int h p ic=0.9",  # shared, and soon saturated
        "P2 pot q r k=a",
        "A2 int y q ic=0",
        "A3 sum s h*2 y",
    ), "clip.board")
    profile = get_profile("ideal").with_(clip=1.1)
    values = np.array([0.2, 0.6])
    compiled = compile_board(board, profile=profile, sweep={"a": values})
    x = np.array([[1.1, 1.1], [1.05, -1.2]])
    d = compiled.rhs_batch(0.0, x.reshape(-1)).reshape(2, 2)
    got = compiled.batch.nets(0.0, x)
    assert type(got[compiled.net_index("h")]) is float
    for j, v in enumerate(values):
        one = compile_board(board, profile=profile, params={"a": float(v)})
        np.testing.assert_array_equal(d[:, j], one.rhs(0.0, x[:, j]))
        np.testing.assert_array_equal([np.broadcast_to(g, (2,))[j] for g in got], one.nets_point(0.0, x[:, j]))


def test_a_plain_compile_shares_nothing():
    board = analogsim.load(BOARDS / "wind_filter_forward.board")
    compiled = compile_board(board)
    assert compiled.batch is None
    rng = np.random.default_rng(4)
    x = rng.standard_normal((compiled.n_states, 6))  # unrelated states
    d = compiled.rhs_batch(0.3, x.reshape(-1)).reshape(compiled.n_states, -1)
    for j in range(6):
        np.testing.assert_allclose(d[:, j], compiled.rhs(0.3, x[:, j]), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("members", [1, 5])
def test_the_noise_fast_path_gives_the_array_path_values(members):
    fast = NoiseSource(1e-4, 0.01, 7, members=members)
    slow = NoiseSource(1e-4, 0.01, 7, members=members)
    rng = np.random.default_rng(5)
    dt = fast.dt
    k = np.array([0, 1, 2, BLOCK - 1, BLOCK, BLOCK + 1, 3 * BLOCK - 1])
    times = np.concatenate([
        rng.uniform(0.0, 40.0, 200),
        k * dt,  # sample instants, also at the ends of the blocks
        k * dt + 1e-9,
        (k + 1) * dt - 1e-9,
        [-0.5, 0.0],
    ])
    for t in np.concatenate([times, times[::-1]]):  # and back: the cached interval changes
        got = fast(float(t))
        want = slow(np.asarray(t))  # a 0-d array: the array path
        assert got.shape == (members,)
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(fast(3), slow(np.asarray(3.0)))
    np.testing.assert_array_equal(fast(np.float64(0.25)), slow(np.asarray(0.25)))
    # member 0 is the single-state record
    single = NoiseSource(1e-4, 0.01, 7)
    for t in times:
        assert fast(float(t))[0] == pytest.approx(single.value(float(t)), rel=1e-15, abs=1e-18)
