"""A sweep or an ensemble in chunks of members, on one process, local processes or a cluster.

A study's members are solved in **blocks** (:func:`block_members`): the
members of one block are stacked side by side and share the solver's steps
(:func:`analogsim.runtime.batch.run_members`), as one batch always did.  The
solver's error control is taken over its whole batch, so a member's numbers
depend, at the tolerance's level, on which members share its steps: the
blocks are therefore fixed by the study alone (its members, the board's state
count, ``block=``), never by the number of workers, the chunks or the order
they finish in.  A **chunk** is the whole blocks one worker is handed at a
time (``chunk=`` members, one block by default).  Member ``i`` has the same
noise record (:mod:`analogsim.elements.noise`) and the same swept value in
every block, and the blocks' results are joined in the order of their members
(:mod:`analogsim.runtime.stats`), so a study is the same bytes on one process,
on ``workers=N`` local processes or on a ``dask.distributed`` cluster, for
any chunk size.  Memory is bounded by a block: a worker solves one at a time.

What travels to a worker is a :class:`Study` -- the board as read (its
statements, its tables' numbers, where each was read: plain data) and the
study's settings -- and a list of member ranges; the worker compiles the board
itself (generated code does not travel, and a worker on another machine needs
none of the board's files).  What comes back is a :class:`Part` a chunk:
its statistics, its members' last values and overloads, and its members'
traces only where they are kept.
"""

from __future__ import annotations

import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace

import numpy as np

from ..deadline import current as current_deadline
from ..errors import AnalogsimError, RunError

__all__ = ["Study", "Part", "BLOCK_STATES", "KEEP_BYTES", "block_members", "chunk_blocks", "kept_by_default", "run_study",
           "solve_chunks", "joined", "StudyMeter", "executor_for"]

#: States a block of members holds side by side: members × the board's states (a larger
#: block shares the solver's work per step among more members; this one's memory stays
#: near sixty megabytes for the wind filter, ``docs/batches.md``).
BLOCK_STATES = 6144
#: A study keeps its members' traces by default (``keep_members=None``) when they take at most this.
KEEP_BYTES = 64e6


def block_members(members: int, n_states: int, block: int | None = None) -> int:
    """Members a block holds: ``block`` if given, else :data:`BLOCK_STATES` over the state count."""
    if block is None:
        return max(1, min(members, BLOCK_STATES // max(n_states, 1)))
    _whole("block", block)
    return int(min(block, members))


def chunk_blocks(chunk, block: int) -> int:
    """Blocks a chunk holds: ``chunk`` members (a whole number of blocks; default one block)."""
    if chunk is None:
        return 1
    _whole("chunk", chunk)
    if chunk % block:
        raise RunError(f"chunk={chunk}: expected a whole number of blocks of {block} members (--block), e.g. {block * max(1, round(chunk / block))}")
    return int(chunk) // block


def _whole(what: str, n) -> None:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise RunError(f"{what}={n!r}: expected a whole number of members, at least 1 (--{what})")


def kept_by_default(compiled, members: int, samples: int) -> bool:
    """Whether a study keeps its members' traces when not told (:data:`KEEP_BYTES`)."""
    channels = len(compiled.board.channels) or len(compiled.net_names)
    return 8.0 * members * samples * channels <= KEEP_BYTES


@dataclass(frozen=True)
class Study:
    """What a worker needs to solve chunks of a study: the board as read (its statements,
    its tables' numbers and where each was read: data that pickles, no generated code)
    and the study's settings."""

    board: object  # analogsim.netlist.ir.Board
    kind: str  # "ensemble" or "sweep"
    members: int
    until: float
    t_eval: np.ndarray  # the sample times after 0
    corners: np.ndarray  # every member's
    sample_start: bool  # 0 is a sample too
    profile: object = None
    params: dict = field(default_factory=dict)
    solver: dict = field(default_factory=dict)  # the solver's options as given (analogsim.runtime.options)
    param: str | None = None  # a sweep's param or net
    keep: bool = False  # the members' traces come back


@dataclass
class Part:
    """What one block of members ``start`` to ``stop - 1`` gives."""

    start: int
    stop: int
    fields: dict  # the record's fields every block shares (t, modes, profile, solver, scales, ...)
    moments: object  # analogsim.runtime.stats.Moments of the block's members (an ensemble's)
    finals: dict  # channel -> each member's last value
    overloads: list  # each naming its member of the whole study
    traces: dict | None = None  # channel -> (members, samples), where kept


# -- a worker --------------------------------------------------------------------------------------

def solve_chunks(study: Study, spans, values=None, meter=None) -> list:
    """Solve the blocks ``spans`` ((start, stop) member ranges: one chunk) of ``study``, one
    after the other; ``values``: a sweep's values of those members, in order.  Gives a
    :class:`Part` a block, or a :class:`Failure`."""
    try:
        with _one_thread():
            return _solve_chunks(study, spans, values, meter)
    except AnalogsimError as err:  # (carried back as data: an exception's own pickling loses its location)
        return [Failure(type(err), err.message, err.location)]


def _solve_chunks(study, spans, values, meter) -> list:
    out, used = [], 0
    for a, b in spans:
        mine = None
        if study.kind != "ensemble":
            mine = np.asarray(values[used : used + b - a], dtype=float)
            used += b - a
        out.append(_solve_block(study, a, b, mine, meter))
        # only now is all of the block unreferenced (its compiled board, guard and solver, in
        # cycles): collected here, it is not held while the next block is solved
        _trim()
    return out


def _solve_block(study, a: int, b: int, mine, meter) -> Part:
    """Members ``a`` to ``b - 1`` of ``study`` (``mine``: a sweep's values of them)."""
    from ..compile import compile_board
    from .batch import run_members
    from .options import solver_settings
    from .stats import Moments
    from .sweep import member_initial_state

    board = study.board
    if study.kind == "ensemble":
        single = compile_board(board, profile=study.profile, params=study.params)
        compiled = compile_board(board, profile=study.profile, params=study.params, ensemble=range(a, b))
        options, guard = solver_settings(single, study.solver, hints=(), members=b - a)
        x0 = np.repeat(single.initial_state()[:, None], b - a, axis=1)
    else:
        compiled = compile_board(board, profile=study.profile, params=study.params, sweep={study.param: mine})
        options, guard = solver_settings(compiled, study.solver, hints=("method",), members=b - a)
        x0 = member_initial_state(compiled, board, study.params, study.param, mine)
    guard.first_member = a  # (a fault names the study's member, not the block's)
    # without the members' traces kept, none is held: the block's moments and last values
    # are summed up as the samples come
    fields = run_members(compiled, board, x0, study.until, study.t_eval, study.corners, options, guard,
                         meter.chunk(a, b) if meter is not None else _Silent(), sample_start=study.sample_start,
                         traces=study.keep)
    traces, streamed = fields.pop("traces"), fields.pop("streamed")
    overloads = [o if o.member is None else replace(o, member=o.member + a) for o in fields.pop("overloads")]
    fields.pop("members")
    if traces is not None:
        moments, finals = Moments.of(traces), {name: v[:, -1].copy() for name, v in traces.items()}
    else:
        moments, finals = streamed
    return Part(a, b, fields, moments if study.kind == "ensemble" else None, finals, overloads, traces)


def _trim() -> None:
    """Let go of what a block held, now: its compiled code, solver and noise records refer to
    one another, so only the cycle collector frees them (tens of megabytes a block, and the
    collector may wait several blocks); then give the memory back to the system (the C
    library keeps it otherwise).  The peak of a long study stays a block's."""
    import gc

    gc.collect()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # (not the GNU C library)
        pass


@dataclass
class Failure:
    """A chunk's error, as its class, message and location (a member is named by its number
    in the study: the guard of each block counts from the block's first member)."""

    kind: type
    message: str
    location: object

    def error(self) -> AnalogsimError:
        try:
            return self.kind(self.message, self.location)
        except TypeError:  # (an error of another signature: its text still says it all)
            return RunError(self.message, self.location)


class _one_thread:
    """The numerical libraries on one thread while chunks are solved: every chunk then
    sums in the same order on one process or many (and two processes do not share a core
    among four threads).  Without threadpoolctl, the libraries' own setting holds."""

    def __enter__(self):
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            self.limits = None
            return self
        self.limits = threadpool_limits(1)
        return self

    def __exit__(self, *exc):
        if self.limits is not None:
            self.limits.restore_original_limits()
        return False


class _Silent:
    def update(self, t: float) -> None:
        pass

    def done(self) -> None:
        pass


def _worker_start() -> None:
    # Ctrl-C is the parent's to handle: it stops the workers itself (a worker's traceback says nothing)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import gc

    # what the parent had is left to it: the cycle collector, run after every block, then
    # visits only the worker's own objects (a visit writes to an object, and the page it lies
    # on, shared with the parent until then, would be copied)
    gc.freeze()



# -- the parent ------------------------------------------------------------------------------------


class StudyMeter:
    """One progress line for a whole study, fed by finished chunks (and, on one process,
    by the machine time of the chunk being solved), at most twice a second."""

    def __init__(self, label: str, members: int, until: float, enabled: bool = True, stream=None):
        self.label, self.members, self.until, self.enabled = label, members, until, enabled
        self.stream = stream or sys.stderr
        self.start = self.last = time.monotonic()
        self.finished = 0
        self.shown = False

    def show(self, members: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 0.5 or now - self.start < 1.0:
            return
        self.last, self.shown = now, True
        pct = 100.0 * min(max(members / self.members, 0.0), 1.0)
        self.stream.write(f"\r{self.label}: {pct:5.1f}% ({self.finished} of {self.members} members done)")
        self.stream.flush()

    def finish(self, count: int) -> None:
        self.finished += count
        self.show(self.finished)

    def chunk(self, a: int, b: int):
        """A meter of machine time for the chunk of members ``a`` to ``b - 1`` (one process)."""
        meter = self

        class _Chunk:
            def update(self, t: float) -> None:
                share = t / meter.until if meter.until > 0 else 1.0
                meter.show(meter.finished + (b - a) * min(max(share, 0.0), 1.0))

            def done(self) -> None:
                pass

        return _Chunk()

    def done(self) -> None:
        if self.shown:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self.start:.1f} s{' ' * 30}\n")
            self.stream.flush()

    def stopped(self) -> None:
        """The study stopped midway: the line ends where it is (the error says why)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def executor_for(workers=None, scheduler: str | None = None):
    """(executor, owned): a pool of ``workers`` local processes, a ``dask.distributed``
    client's executor for the scheduler at ``scheduler``, or (None, False): this process."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise RunError("--scheduler needs dask.distributed: pip install 'analogsim[distributed]'") from None
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError) as err:
            raise RunError(f"--scheduler {scheduler}: no dask scheduler answered there ({err})") from None
        return _DaskExecutor(client), True
    if workers is None or workers == 1:
        return None, False
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise RunError(f"workers={workers!r}: expected a whole number of processes, at least 1")
    import multiprocessing

    # forked where the system can (a worker starts with the package imported, and a script
    # needs no ``if __name__ == "__main__"`` guard); else started afresh
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    return ProcessPoolExecutor(int(workers), mp_context=context, initializer=_worker_start), True


class _DaskExecutor:
    """A ``dask.distributed`` client's executor, closing its client when done."""

    def __init__(self, client):
        self.client = client
        self.executor = client.get_executor()

    def submit(self, fn, *args):
        return self.executor.submit(fn, *args)

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        self.executor.shutdown(wait=wait)
        self.client.close()


def run_study(study: Study, block: int, blocks: int = 1, values=None, executor=None, workers=None,
              meter: StudyMeter | None = None) -> list:
    """Every block of ``block`` members of ``study``, ``blocks`` of them a chunk, on
    ``executor`` (any :class:`concurrent.futures.Executor`), else on ``workers`` local
    processes, else here; gives the parts in the order of their members.  Ctrl-C stops
    every worker."""
    cuts = [(a, min(a + block, study.members)) for a in range(0, study.members, block)]
    spans = [cuts[k : k + blocks] for k in range(0, len(cuts), blocks)]  # the chunks
    owned = False
    if executor is None:
        executor, owned = executor_for(workers)
    elif not (isinstance(executor, Executor) or hasattr(executor, "submit")):
        raise RunError(f"executor={executor!r}: expected a concurrent.futures.Executor")
    if executor is None or len(cuts) == 1 and owned:
        if owned:
            executor.shutdown()
        parts = []
        for a, b in cuts:
            parts += _checked(solve_chunks(study, [(a, b)], _values(values, a, b), meter))
            if meter is not None:
                meter.finish(b - a)
        return parts
    try:
        return _on(executor, owned, study, spans, values, meter)
    except BaseException:
        if meter is not None:
            meter.stopped()
        raise


def joined(parts: list, keep: bool) -> dict:
    """The record's fields of a study from its parts (in the order of their members)."""
    from .stats import Moments

    first = parts[0].fields
    for p in parts[1:]:
        if not np.array_equal(p.fields["t"], first["t"]):  # (every chunk samples the same instants)
            raise RunError(f"members {p.start} to {p.stop - 1} were sampled at other instants than members 0 to {parts[0].stop - 1}")
    moments = Moments()
    for p in parts:
        if p.moments is not None:
            moments = moments.join(p.moments)
    names = list(parts[0].finals)
    overloads = sorted((o for p in parts for o in p.overloads), key=lambda o: o.time)  # (stable: members in order)
    traces = {name: np.concatenate([p.traces[name] for p in parts]) for name in names} if keep else {}
    return dict(first, members=parts[-1].stop, overloads=overloads, traces=traces, moments=moments if moments.count else None,
                finals={name: np.concatenate([p.finals[name] for p in parts]) for name in names}, channels=names)


def _values(values, a, b):
    return None if values is None else values[a:b]


def _span(chunk) -> tuple[int, int]:
    return chunk[0][0], chunk[-1][1]


def _checked(parts: list) -> list:
    for p in parts:
        if isinstance(p, Failure):
            raise p.error() from None
    return parts


def _on(executor, owned: bool, study: Study, spans, values, meter) -> list:
    """The chunks on an executor: one task a chunk, gathered in the order of their members."""
    pending = {executor.submit(solve_chunks, study, chunk, _values(values, *_span(chunk))): k for k, chunk in enumerate(spans)}
    parts: list = [None] * len(spans)
    try:
        while pending:
            # the command's wall-time budget holds for the whole study: the workers do not see
            # the parent's deadline, so the parent waits no longer than it leaves
            limit = current_deadline()
            left = None if limit is None else max(0.0, limit.ends - time.monotonic())
            finished, _ = wait(list(pending), timeout=left, return_when=FIRST_COMPLETED)
            if not finished:
                raise limit.error(f"the study's chunks on its workers ({len(pending)} of {len(spans)} not done)")
            for future in finished:
                k = pending.pop(future)
                parts[k] = _checked(future.result())
                if meter is not None:
                    a, b = _span(spans[k])
                    meter.finish(b - a)
    except BaseException:  # Ctrl-C or a failed chunk: every other chunk stops
        if owned:
            _stop(executor)
        else:
            for future in pending:
                future.cancel()
        raise
    finally:
        if owned:
            executor.shutdown(wait=True, cancel_futures=True)
    return [part for chunk in parts for part in chunk]


def _stop(executor) -> None:
    """End a pool's worker processes now (a running chunk would otherwise run on): the chunks
    not started are dropped first, by the pool itself, then the workers are ended."""
    processes = dict(getattr(executor, "_processes", None) or {})  # (concurrent.futures keeps them there)
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes.values():
        try:
            process.terminate()
        except (OSError, AttributeError):
            pass
    for process in processes.values():
        process.join(timeout=5)
