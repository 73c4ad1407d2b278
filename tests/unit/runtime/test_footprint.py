"""The memory of a sweep or an ensemble is estimated before it starts, and a study
beyond the budget is refused with its estimate (docs/reliability.md)."""

from __future__ import annotations

import numpy as np
import pytest

import analogsim
from analogsim.runtime.guard import MAX_SAMPLES
from analogsim.elements import noise
from analogsim.errors import RunError
from analogsim.runtime import footprint
from analogsim.runtime.footprint import check_study, memory_budget, parse_memory, study_footprint

from tests.support import BOARDS


def test_the_100000_member_sweep_is_refused_up_front_with_its_estimate(cli):
    """It peaked at 9.7 GB and took 162 s; keeping every member's trace under a 1 GB budget, it is
    refused before the solve (without --keep-members it runs in blocks: test_study.py)."""
    status, out, err = cli("run", BOARDS / "sysfun_sweep.board", "--sweep", "omega=0.001:1:100000", "--memory", "1G", "--quiet",
                           "--keep-members")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "the sweep of omega (100000 members) would need about 3." in err and "GB of memory" in err
    assert "more than its budget of 1 GB (--memory)" in err
    assert "the members' traces (100000 members × 1002 samples × 4 channels) 3.21 GB" in err
    assert "the members' traces not kept" in err and "fewer samples (--samples)" in err and "raise --memory" in err


def test_the_default_budget_is_a_share_of_the_machines_memory(cli, monkeypatch):
    monkeypatch.setattr(footprint, "machine_memory", lambda: 2e9)
    assert memory_budget() == footprint.MEMORY_FRACTION * 2e9
    status, _, err = cli("run", BOARDS / "sysfun_sweep.board", "--sweep", "omega=0.001:1:100000", "--quiet", "--keep-members")
    assert status == 2 and "more than its budget of 1 GB (0.5 of the machine's memory; --memory)" in err
    assert memory_budget(0) is None and memory_budget("0") is None  # no limit


def test_the_machines_memory_is_read():
    total = footprint.machine_memory()
    assert total is None or total > 1e8


@pytest.mark.parametrize("text, value", [("2G", 2e9), ("512M", 512e6), ("1.5GB", 1.5e9), ("8GiB", 8 * 2**30), ("3e9", 3e9), ("0", 0), ("100k", 1e5)])
def test_memory_amounts(text, value):
    assert parse_memory(text) == value


@pytest.mark.parametrize("text", ["", "G", "-1G", "1Q", "nan", "1 G B"])
def test_bad_memory_amounts_are_one_error(text):
    with pytest.raises(RunError, match="--memory"):
        parse_memory(text)


def test_the_estimate_follows_members_samples_and_the_method():
    compiled = analogsim.load(BOARDS / "harmonic_oscillator.board").compile()
    small = study_footprint(compiled, 10, 101, 1.0, "DOP853")
    record = dict(small.parts)["the record (10 members × 101 samples × 2 channels)"]
    assert record == 8 * 10 * 101 * 2
    big = study_footprint(compiled, 1000, 1001, 1.0, "DOP853")
    assert dict(big.parts)["the record (1000 members × 1001 samples × 2 channels)"] == 8 * 1000 * 1001 * 2
    implicit = study_footprint(compiled, 1000, 1001, 1.0, "Radau")
    assert implicit.largest().startswith("the solver's Jacobian") and implicit.total > 4 * 8 * 2000**2
    with pytest.raises(RunError, match=r"an explicit method \(--method DOP853\)"):
        check_study(compiled, "the sweep", 1000, 1001, 0, 1.0, "Radau", memory=1e8)


def test_an_ensembles_estimate_holds_its_noise_records():
    board = analogsim.load(BOARDS / "wind_filter_0_20km.board")
    batch = board.compile()
    fp = study_footprint(batch, 100_000, 201, 20.0, "DOP853", noise_rows=100_000)
    parts = dict(fp.parts)
    noise_part = parts["the noise records (100000 realizations each)"]
    block = noise.BLOCK * 100_000 * 8
    assert 2 * block <= noise_part <= 3 * block  # two blocks kept at a time, one part being drawn
    # solved in blocks, an ensemble's memory is a block's; every member's trace kept is the record's
    with pytest.raises(RunError, match=r"the ensemble of 100000 members would need about .* the members' traces "
                                       r"\(100000 members × 201 samples × 4 channels\) 643 MB.*the members' traces not kept"):
        board.ensemble(100_000, memory="600M", keep_members=True)


def test_a_sweep_and_an_ensemble_within_the_budget_run_as_before():
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    free = board.sweep("x", [0.1, 0.2], until=1.0, samples=11, memory=0)
    budgeted = board.sweep("x", [0.1, 0.2], until=1.0, samples=11, memory="1G")
    assert np.array_equal(free.traces["x"], budgeted.traces["x"])
    assert budgeted.traces["x"].flags.c_contiguous and budgeted.traces["x"].shape == (2, 11)


# -- the noise record, bounded -------------------------------------------------------------------------


def test_a_block_let_go_is_drawn_again_the_same():
    first = [noise.NoiseSource(1e-4, 0.01, 3, members=50)._block(b).copy() for b in range(4)]
    source = noise.NoiseSource(1e-4, 0.01, 3, members=50)
    source._keep = 2  # two blocks at most
    for b in (0, 1, 2, 3, 0, 2, 1):
        assert np.array_equal(source._block(b), first[b])
    assert len(source._blocks) == 2


def test_a_block_drawn_in_parts_is_the_block_drawn_at_once(monkeypatch):
    whole = noise.NoiseSource(1e-4, 0.01, 5, members=300)._block(1).copy()
    monkeypatch.setattr(noise, "_DRAW_VALUES", 7 * noise.BLOCK)  # parts of 7 members
    parts = noise.NoiseSource(1e-4, 0.01, 5, members=300)._block(1)
    assert np.array_equal(parts, whole)
    rng = np.random.default_rng([5, 1])
    assert np.array_equal(whole, (0.1 * rng.standard_normal((300, noise.BLOCK))).T)


def test_samples_must_be_two_or_more(cli):
    for value in ("0", "-5", "1"):
        status, _, err = cli("run", BOARDS / "harmonic_oscillator.board", "--samples", value)
        assert status == 2 and err == f"error: --samples {value}: expected a whole number of samples, 2 to {MAX_SAMPLES}\n"
    board = analogsim.load(BOARDS / "harmonic_oscillator.board")
    for call in (lambda: board.run(samples=0), lambda: board.sweep("x", [0.1], samples=0), lambda: board.run(samples=2.5)):
        with pytest.raises(RunError, match="expected a whole number of samples"):
            call()
