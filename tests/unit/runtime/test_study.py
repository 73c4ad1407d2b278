"""Sweeps and ensembles in blocks of members, on processes and on a dask cluster (docs/batches.md)."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import analogsim
from analogsim.elements import noise
from analogsim.errors import RunError
from analogsim.runtime.guard import NonFiniteError
from analogsim.runtime.ensemble import run_ensemble
from analogsim.runtime.stats import Moments, Streamed
from analogsim.runtime.study import block_members, chunk_blocks
from analogsim.runtime.sweep import sweep_board
from tests.support import BOARDS

WIND = BOARDS / "wind_filter_0_20km.board"
RANDOM_WALK = """\
title random walk
operate 2
param seed = 7
R1 ref -ref value=-1
N1 noise w q=1e-4 dt=0.01 seed=seed
A1 int y w ic=0
channel y y scale=10 unit=m
"""


def _numbers(result) -> tuple:
    return tuple((name, result.mean(name).tobytes(), result.variance(name).tobytes()) for name in result.scales)


def test_the_ensemble_of_600_prints_the_same_bytes_on_any_workers_and_chunks(cli):
    """The acceptance: --workers 1, --workers 2 and two chunk sizes, byte for byte (and with
    the default blocks, whatever --workers)."""
    outputs = {}
    for options in (["--block", "200", "--workers", "1"], ["--block", "200", "--chunk", "200", "--workers", "2"],
                    ["--block", "200", "--chunk", "400", "--workers", "2"]):
        status, out, err = cli("run", WIND, "--ensemble", "600", "--json", "--quiet", *options)
        assert status == 0, err
        outputs[" ".join(options)] = out
    assert len(set(outputs.values())) == 1, outputs.keys()
    data = json.loads(next(iter(outputs.values())))
    assert data["members"] == 600 and set(data["final"]) == {"y", "s2", "x", "h"}
    assert data["final"]["h"]["mean"] == pytest.approx(20.0, rel=1e-12)  # the altitude, every member's
    default = {cli("run", WIND, "--ensemble", "600", "--json", "--quiet", *w)[1] for w in ([], ["--workers", "2"])}
    assert len(default) == 1


def test_a_member_is_the_same_member_in_every_block():
    """Member i's noise record is the same whatever block it is solved in: a block that starts
    at member 300 gives members 300.. the noise rows an ensemble from member 0 gives them."""
    whole = noise.NoiseSource(1e-4, 0.01, 1).for_members(5000)
    part = noise.NoiseSource(1e-4, 0.01, 1).for_members(range(1900, 4200))  # across the stream of rows 2048
    for b in (0, 1):
        assert np.array_equal(whole._block(b)[:, 1900:4200], part._block(b))
    rng = np.random.default_rng([1, 0])  # rows 0 to 2047: the generator a single run reads, as before
    assert np.array_equal(whole._block(0)[:, :2048], (0.1 * rng.standard_normal((2048, noise.BLOCK))).T)
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    ens = run_ensemble(board, 8, t_eval=[2.0], block=4, keep_members=True)
    alone = run_ensemble(board, 4, t_eval=[2.0], keep_members=True)
    assert np.array_equal(ens.traces["y"][:4], alone.traces["y"])  # the first block is the 4-member ensemble


def test_the_statistics_joined_block_by_block_are_the_members_statistics():
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    ens = run_ensemble(board, 400, t_eval=np.linspace(0, 2, 5), block=64, keep_members=True)
    y = ens.traces["y"] * 10.0  # problem units
    assert np.allclose(ens.mean("y"), y.mean(axis=0), rtol=1e-12, atol=1e-15)
    assert np.allclose(ens.variance("y"), y.var(axis=0, ddof=1), rtol=1e-12, atol=1e-18)
    # the walk's variance at t: q·t, in problem units 100·1e-4·t (within the 400 members' spread)
    assert ens.variance("y")[-1] == pytest.approx(100 * 1e-4 * 2.0, rel=0.25)
    assert np.allclose(ens.quantile("y", 0.5), np.quantile(y, 0.5, axis=0))


def test_the_update_is_stable_far_from_zero():
    """Chan's update on values offset by 1e8: the naive sum of squares loses every digit here."""
    rng = np.random.default_rng(3)
    x = 1e8 + rng.standard_normal((1000, 3))
    joined = Moments()
    for a in range(0, 1000, 137):
        joined = joined.join(Moments.of({"x": x[a : a + 137]}))
    assert joined.count == 1000
    assert np.allclose(joined.variance("x"), x.var(axis=0, ddof=1), rtol=1e-9)
    assert np.allclose(joined.mean["x"], x.mean(axis=0), rtol=1e-15)


def test_moments_summed_as_the_samples_come_are_the_moments_of_the_traces():
    """A block that keeps no trace sums each sample's moments as the samples come, in pieces
    of any size (a lone sample among them): the numbers of the whole traces, bit for bit."""
    rng = np.random.default_rng(5)
    x = 3.0 + rng.standard_normal((300, 17))
    streamed = Streamed(1, 300)
    for a, b in ((0, 1), (1, 3), (3, 4), (4, 11), (11, 17)):
        streamed.add(x[:, a:b].T[None])  # (nets, samples, members)
    moments, last = streamed.by_name(["x"])
    whole = Moments.of({"x": x})
    assert np.array_equal(moments.mean["x"], whole.mean["x"]) and np.array_equal(moments.m2["x"], whole.m2["x"])
    assert np.array_equal(last["x"], x[:, -1])
    board = analogsim.load(WIND)
    kept = run_ensemble(board, 300, samples=51, block=128, keep_members=True)
    summed = run_ensemble(board, 300, samples=51, block=128, keep_members=False)
    assert summed.traces == {}
    assert _numbers(summed) == _numbers(kept)
    assert all(np.array_equal(summed.final[name], kept.final[name]) for name in kept.final)


def test_nothing_of_a_block_outlives_it():
    """A block's compiled board, noise record and solver refer to one another: the study
    collects them before it goes on (else each block's record, tens of megabytes on a large
    ensemble, stays while the next is solved)."""
    import gc

    board = analogsim.load(WIND)
    gc.collect()
    gc.disable()
    try:
        run_ensemble(board, 96, samples=11, block=32, keep_members=False)
        records = [o for o in gc.get_objects() if isinstance(o, noise.NoiseSource) and o.members and o._blocks]
    finally:
        gc.enable()
    assert records == []


def test_traces_only_on_request_and_quantiles_need_them():
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    ens = run_ensemble(board, 50, t_eval=[1.0, 2.0], keep_members=False)
    assert ens.traces == {} and ens.final["y"].shape == (50,)
    with pytest.raises(RunError, match=r"quantiles of channel 'y' need every member's trace: run the ensemble with keep_members=True"):
        ens.quantile("y", 0.5)
    assert ens.variance("y").shape == (2,)


def test_blocks_and_chunks_are_whole_numbers():
    assert block_members(20_000, 3) == 2048 and block_members(100, 3) == 100 and block_members(10, 0) == 10
    assert chunk_blocks(None, 100) == 1 and chunk_blocks(300, 100) == 3
    with pytest.raises(RunError, match=r"chunk=250: expected a whole number of blocks of 100 members \(--block\), e.g. 200"):
        chunk_blocks(250, 100)
    with pytest.raises(RunError, match=r"block=0: expected a whole number of members, at least 1 \(--block\)"):
        block_members(10, 3, 0)
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    with pytest.raises(RunError, match=r"workers=0: expected a whole number of processes"):
        run_ensemble(board, 10, workers=0, block=5)
    with pytest.raises(RunError, match=r"executor=3: expected a concurrent.futures.Executor"):
        run_ensemble(board, 10, executor=3, block=5)


def test_any_executor_gives_the_same_numbers():
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    here = run_ensemble(board, 40, t_eval=[1.0, 2.0], block=8)
    with ThreadPoolExecutor(3) as pool:
        there = run_ensemble(board, 40, t_eval=[1.0, 2.0], block=8, chunk=16, executor=pool)
    assert _numbers(here) == _numbers(there)
    assert [o.to_dict() for o in here.overloads] == [o.to_dict() for o in there.overloads]


def test_a_sweep_in_blocks_is_the_sweep_of_its_members_on_processes():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    values = np.linspace(0.1, 0.9, 9)
    blocks = sweep_board(board, "x", values, until=1.0, samples=11, block=3, keep_members=True)
    on_two = sweep_board(board, "x", values, until=1.0, samples=11, block=3, chunk=6, workers=2, keep_members=False)
    for name in blocks.traces:
        assert np.array_equal(blocks.final[name], on_two.final[name])
    assert on_two.traces == {} and blocks.traces["x"].shape == (9, 11)
    first = sweep_board(board, "x", values[:3], until=1.0, samples=11, keep_members=True)
    assert np.array_equal(first.traces["x"], blocks.traces["x"][:3])  # block 0 is the 3-member sweep


@np.errstate(all="ignore")
def test_a_failure_in_a_later_block_names_the_studys_member():
    from tests.cli.test_budgets import SUM_BOARD  # (a sum of +1e308 and -1e308 gains: NaN at t=0 for k=1)

    text = SUM_BOARD.replace("F1 fgen p h", "F1 fgen pp h").replace("F2 fgen m h", "F2 fgen mm h")
    board = analogsim.loads("param k = 1\n" + text + "P2 pot p pp k=k\nP3 pot m mm k=k\n", "m.board")
    with pytest.raises(NonFiniteError, match=r"^m.board:16:1: error: A1's input sum of member 5 \(rate nan\) at t=0 s"):
        sweep_board(board, "k", [0.0, 0.0, 0.0, 0.0, 0.0, 1.0], until=1.0, block=2)


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_an_ensemble_and_a_sweep_on_a_dask_cluster_are_the_same_numbers(dask_client):
    board = analogsim.loads(RANDOM_WALK, "walk.board")
    here = run_ensemble(board, 60, t_eval=[1.0, 2.0], block=10)
    there = run_ensemble(board, 60, t_eval=[1.0, 2.0], block=10, chunk=20, executor=dask_client.get_executor())
    assert _numbers(here) == _numbers(there)
    osc = analogsim.load(BOARDS / "harmonic_oscillator.board")
    values = np.linspace(0.1, 0.9, 6)
    local = sweep_board(osc, "x", values, until=1.0, samples=11, block=2)
    cluster = sweep_board(osc, "x", values, until=1.0, samples=11, block=2, executor=dask_client.get_executor())
    for name in local.traces:
        assert np.array_equal(local.traces[name], cluster.traces[name])


def test_ctrl_c_stops_every_worker_and_says_one_line(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from tests.support import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run = subprocess.Popen([sys.executable, "-m", "analogsim", "run", str(WIND), "--ensemble", "4000", "--block", "500",
                            "--workers", "2", "--json", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           cwd=tmp_path, env=env)
    workers: list[str] = []
    deadline = time.monotonic() + 60
    while len(workers) < 2 and time.monotonic() < deadline and run.poll() is None:
        time.sleep(0.1)
        with open(f"/proc/{run.pid}/task/{run.pid}/children") as fh:
            workers = fh.read().split()
    assert len(workers) == 2
    time.sleep(0.5)  # (the workers at their first blocks)
    run.send_signal(signal.SIGINT)
    out, err = run.communicate(timeout=60)
    assert run.returncode == 130 and out == "" and err == "interrupted\n"
    time.sleep(0.2)
    for pid in workers:  # ended and reaped: no process left behind
        assert not os.path.exists(f"/proc/{pid}")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_command_line_runs_on_a_scheduler(cli, dask_client):
    address = dask_client.scheduler.address
    here = cli("run", WIND, "--ensemble", "40", "--block", "10", "--json", "--quiet", "--until", "2")
    there = cli("run", WIND, "--ensemble", "40", "--block", "10", "--json", "--quiet", "--until", "2", "--scheduler", address)
    assert here[0] == there[0] == 0 and here[1] == there[1]
    status, out, err = cli("run", WIND, "--ensemble", "40", "--workers", "2", "--scheduler", address, "--quiet")
    assert status == 2 and out == "" and err == "error: --workers and --scheduler do not go together: the cluster's workers solve the blocks\n"


def test_the_wall_time_budget_holds_for_a_study_on_workers():
    """The workers do not see the parent's deadline: the parent stops waiting for them when
    it passes, ends them and says so (the budget of the command, not of each block)."""
    from analogsim.deadline import WallTimeError, deadline

    board = analogsim.load(WIND)
    with pytest.raises(WallTimeError, match="wall-time limit"), deadline(0.2):
        run_ensemble(board, 20000, samples=201, workers=2, block=600)
