"""The options of a sweep or an ensemble beyond one batch: blocks, chunks, workers, a cluster.

See docs/batches.md and :mod:`analogsim.runtime.study`."""

from __future__ import annotations

from contextlib import contextmanager

from ...errors import AnalogsimError
from ._common import count_option

#: Local worker processes at most.
MAX_WORKERS = 256
#: Members of a block or a chunk at most (an ensemble's or a sweep's size).
MAX_MEMBERS = 100_000


def add_study_options(p) -> None:
    p.add_argument("--keep-members", action="store_true", help="a sweep or an ensemble keeps every member's trace (memory: "
                   "members × samples × channels); without it, its statistics and every member's last values")
    p.add_argument("--workers", type=int, metavar="N", help="solve a sweep's or an ensemble's blocks on N local processes "
                   "(the numbers are the same on any number)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="solve them on the dask.distributed cluster of the scheduler at "
                   "ADDRESS (e.g. tcp://host:8786; pip install 'analogsim[distributed]')")
    p.add_argument("--block", type=int, metavar="MEMBERS", help="members solved side by side, sharing the solver's steps "
                   "(default: from the board's state count); the numbers depend on it at the tolerance's level")
    p.add_argument("--chunk", type=int, metavar="MEMBERS", help="members a worker is handed at a time: whole blocks "
                   "(default one block); the numbers do not depend on it")


@contextmanager
def study_options(args):
    """The keyword arguments of a sweep or an ensemble from the options (a cluster's client
    closed after the study)."""
    from ...runtime.study import executor_for

    workers = count_option(args.workers, "--workers", "a whole number of processes", 1, MAX_WORKERS)
    if args.scheduler and workers is not None:
        raise AnalogsimError("--workers and --scheduler do not go together: the cluster's workers solve the blocks")
    options = dict(
        keep_members=args.keep_members,
        block=count_option(args.block, "--block", "a whole number of members", 1, MAX_MEMBERS),
        chunk=count_option(args.chunk, "--chunk", "a whole number of members", 1, MAX_MEMBERS),
        workers=workers,
    )
    executor, _ = executor_for(scheduler=args.scheduler) if args.scheduler else (None, False)
    try:
        yield dict(options, executor=executor)
    finally:
        if executor is not None:
            executor.shutdown()
