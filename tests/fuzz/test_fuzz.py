"""Fuzzing: no input, however broken or hostile, gets a traceback, a hang or
an error that does not say where.

The CI-sized run feeds more than 10,000 inputs to the loaders and to
``analogsim lint``/``run``, and more than 1,000 option inputs to the
commands (both counts are printed at the end of the session);
``ANALOGSIM_FUZZ=long`` (or ``-m slow``) runs a longer one.  See
``tests/fuzz/fuzzing.py`` for the corpus, the mutations and the rules, and
``tests/fuzz/options.py`` for the option values.
"""

from __future__ import annotations

import os
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.fuzz import fuzzing as fz
from tests.fuzz import options as fo
from tests.fuzz.fuzzing import LOADERS, loader_for

LONG = os.environ.get("ANALOGSIM_FUZZ", "") == "long"
#: Mutants of the shipped files in the CI-sized run (the hypothesis inputs come on top).
MUTANTS = int(os.environ.get("ANALOGSIM_FUZZ_INPUTS", 200_000 if LONG else 6_500))
EXAMPLES = 20_000 if LONG else 2_000  # per hypothesis test
RUN_EVERY = 1 if LONG else 8  # `analogsim run` on every n-th loadable board

HYPOTHESIS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,  # the same inputs on every machine
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large],
)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    return fz.Workspace(tmp_path_factory.mktemp("fuzz"))


@pytest.fixture(scope="module")
def checker(workspace):
    """One run for the hypothesis inputs (building its splice lines once)."""
    return fz.FuzzRun(workspace, run_every=4)


@pytest.fixture(scope="module")
def parser_once():
    with fz.parser_built_once():
        yield


def _run(workspace, seed: int, total: int, run_every: int = RUN_EVERY) -> fz.FuzzRun:
    run = fz.FuzzRun(workspace, seed=seed, run_every=run_every)
    corpus = fz.seeds()
    shares = fz.budget(corpus, total)
    for s in corpus:
        run.fuzz_seed(s, shares[s.path])
    return run


def test_the_corpus_covers_every_loader_and_table():
    corpus = fz.seeds()
    names = {s.loader.name for s in corpus if s.loader}
    assert {"board", "problem"} <= names
    shipped = {ld.name for ld in LOADERS if any((fz.ROOT / f).rglob(f"*{sfx}") for f in fz.SEED_FOLDERS for sfx in ld.suffixes)}
    assert shipped <= names  # a loader with shipped files is fuzzed through them
    assert any(s.loader is None for s in corpus), "the CSV tables the boards and problems read"


def test_fuzz_mutation_corpus(workspace, parser_once):
    run = _run(workspace, seed=20240512, total=MUTANTS)
    assert run.count >= MUTANTS
    assert run.outcomes["valid"] > 0.2 * run.count and run.outcomes["refused"] > 0.2 * run.count, run.outcomes
    assert not run.failures, run.report()


@pytest.mark.slow
def test_fuzz_mutation_corpus_long(workspace, parser_once):
    run = _run(workspace, seed=7, total=100_000, run_every=1)
    assert not run.failures, run.report()


# -- hypothesis: random bytes, and lines made of the grammar's own words ------------------------

_BOARD_WORDS = (
    ["title", "profile", "operate", "time", "problem", "param", "channel", "table", "include", "end",
     "A1", "A2", "P1", "M1", "F1", "R1", "X1", "int", "sum", "inv", "pot", "mul", "fgen", "ref",
     "x", "-x", "xd", "x*10", "x*0", "x*-1", "ic=x", "ic=0.5", "k=0.5", "k=2", "value=1", "value=-1", "table=t",
     "file=t.csv", "scale=0", "unit=m", "=", "ideal", "reac", "0", "1", "2"]
    + fz.NUMBERS[:20] + [f"k={e}" for e in fz.EXPRESSIONS[:10]] + [f"ic={n}" for n in fz.NUMBERS[:10]]
)
_PROBLEM_WORDS = (
    ["title", "independent", "param", "var", "max", "init", "table", "function", "eq", "end",
     "t", "x", "x'", "x''", "y", "u(t)", "f(x)", "from=0", "to=1", "to=0", "unit=s", "max=1", "max=0", "file=t.csv",
     "=", "-x", "x'", "sin(t)", "2*pi", "k", "k*x", "x**2", "1/0"]
    + fz.NUMBERS[:20] + fz.NAMES[:12] + [f"= {e}" for e in fz.EXPRESSIONS[:10]]
)


def _lines(words):
    line = st.lists(st.sampled_from(words), min_size=0, max_size=8).map(" ".join)
    return st.lists(line, min_size=0, max_size=12).map("\n".join)


def _check_text(run: fz.FuzzRun, data: bytes, suffix: str, kind: str) -> None:
    path = run.ws.root / "patchboards" / f"_hypo{random.getrandbits(32)}{suffix}"
    path.write_bytes(data)
    try:
        run.check(loader_for(path), path, kind, ["hypothesis"], data)
    finally:
        path.unlink()
    failures, run.failures = run.failures, []
    assert not failures, f"{kind}: {data!r}\n" + "\n".join(str(f) for f in failures)


@HYPOTHESIS
@given(data=st.binary(max_size=600), suffix=st.sampled_from(sorted({s for ld in LOADERS for s in ld.suffixes})))
def test_fuzz_random_bytes(checker, parser_once, data, suffix):
    _check_text(checker, data, suffix, "random bytes")


@HYPOTHESIS
@given(text=st.one_of(_lines(_BOARD_WORDS).map(lambda t: (t, ".board")), _lines(_PROBLEM_WORDS).map(lambda t: (t, ".problem"))))
def test_fuzz_lines_of_grammar_words(checker, parser_once, text):
    body, suffix = text
    _check_text(checker, body.encode(), suffix, "grammar words")


# -- the command line's options -----------------------------------------------------------------

#: Option inputs of the CI-sized run (``ANALOGSIM_FUZZ=long``: twenty times as many).
OPTION_INPUTS = int(os.environ.get("ANALOGSIM_FUZZ_OPTIONS", 24_000 if LONG else 1_200))


def test_fuzz_command_line_options(tmp_path_factory, parser_once):
    run = fo.OptionFuzz(fo.workspace(tmp_path_factory.mktemp("options")), seed=20250214)
    run.fuzz(OPTION_INPUTS)
    assert run.count == OPTION_INPUTS and set(fo.COUNTS) >= {"run", "check", "scale", "sysfun", "adjoint", "draw"}
    assert run.outcomes["done"] > 0.2 * run.count and run.outcomes["refused"] > 0.2 * run.count, run.outcomes
    assert not run.failures, run.report()
    if "ANALOGSIM_FUZZ_OPTIONS" not in os.environ:
        assert run.count >= 1_000


def test_fuzz_count_reaches_ten_thousand():
    """The CI-sized run (the tests above, in this order) fed at least 10,000 inputs."""
    total = sum(v for k, v in fz.COUNTS.items() if k != "runs")
    if "ANALOGSIM_FUZZ_INPUTS" in os.environ:
        pytest.skip("a run of the size asked for")
    if total < MUTANTS:
        pytest.skip("the fuzz tests did not all run in this session")
    assert total >= 10_000, fz.COUNTS
