"""The memory of a sweep or an ensemble, estimated before it starts.

A batched run holds its record -- members × samples × channels values --,
the noise generators' records (:meth:`analogsim.elements.noise.NoiseSource.footprint`),
the solver's working set (a few state vectors of the whole batch for an
explicit method; a Jacobian of the whole batch, states × members squared,
for an implicit one) and chunks of step ends and samples of bounded size.
:func:`study_footprint` adds them up; :func:`check_footprint` refuses a study
that would need more than the memory budget, with the estimate and what
brings it down, rather than let it fail (or swap) midway.

The budget is :data:`MEMORY_FRACTION` of the machine's memory (the least of
the physical memory, a control group's limit and the address-space limit),
``memory=`` (bytes; 0: none) in Python, ``--memory`` on the command line.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from ..check import SettingResolver
from ..deadline import limit_of
from ..elements import ELEMENTS
from ..errors import Location, RunError
from .batch import CHUNK_VALUES

__all__ = ["MEMORY_FRACTION", "Footprint", "machine_memory", "memory_budget", "parse_memory", "study_footprint",
           "check_footprint", "check_study", "check_chunked", "format_bytes"]

#: The share of the machine's memory a study may take by default.
MEMORY_FRACTION = 0.5
#: Values of the working set beyond the solver's: the step ends and samples handed over in
#: chunks, their copies while the lamps look at them, the nets evaluated on them.
_CHUNKS = 8 * CHUNK_VALUES
#: State vectors an explicit method keeps of the whole batch (stages, dense output, scale).
_EXPLICIT_VECTORS = {"RK23": 12, "RK45": 16, "DOP853": 30}
#: Matrices of states × members squared an implicit method keeps (Jacobian, factorizations).
_IMPLICIT_MATRICES = 4
_UNITS = {"": 1, "k": 10**3, "m": 10**6, "g": 10**9, "t": 10**12, "ki": 2**10, "mi": 2**20, "gi": 2**30, "ti": 2**40}


@dataclass
class Footprint:
    """An estimate: ``parts`` of (what, bytes), their sum ``total``."""

    parts: list[tuple[str, float]] = field(default_factory=list)

    @property
    def total(self) -> float:
        return sum(b for _, b in self.parts)

    def largest(self) -> str:
        return max(self.parts, key=lambda p: p[1])[0] if self.parts else ""

    def describe(self) -> str:
        return ", ".join(f"{what} {format_bytes(b)}" for what, b in sorted(self.parts, key=lambda p: -p[1]) if b >= 1e6)


def format_bytes(n: float) -> str:
    """``3.2 GB``, ``640 MB``, ``12 kB``."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _read_number(path: str) -> int | None:
    try:
        with open(path) as fh:
            text = fh.read().split()
        return int(text[0]) if text and text[0].isdigit() else None
    except (OSError, ValueError):
        return None


def machine_memory() -> int | None:
    """The memory this process may use: the least of the physical memory, a control
    group's limit and the address-space limit (None: none of them could be read)."""
    sizes = []
    try:
        sizes.append(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        try:
            with open("/proc/meminfo") as fh:
                kb = next(line.split()[1] for line in fh if line.startswith("MemTotal:"))
            sizes.append(int(kb) * 1024)
        except (OSError, StopIteration, ValueError, IndexError):
            pass
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        limit = _read_number(path)
        if limit is not None and limit < 2**60:  # (an unset v1 limit reads as nearly 2^63)
            sizes.append(limit)
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft not in (resource.RLIM_INFINITY, -1) and soft > 0:
            sizes.append(soft)
    except (ImportError, ValueError, OSError):
        pass
    return min(sizes) if sizes else None


def memory_budget(memory=None) -> float | None:
    """The budget in bytes: ``memory`` (0: none), else :data:`MEMORY_FRACTION` of the machine's."""
    if memory is None:
        total = machine_memory()
        return None if total is None else MEMORY_FRACTION * total
    if isinstance(memory, str):
        memory = parse_memory(memory)
    return limit_of(memory, "memory=", "bytes")


def parse_memory(text: str) -> float:
    """``--memory``: ``2G``, ``512M``, ``1.5GB``, ``8GiB``, ``3e9`` (bytes; 0: no limit)."""
    match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([kKmMgGtT]i?)?[bB]?\s*", str(text))
    if not match:
        raise RunError(f"--memory {text!r}: expected an amount such as 2G, 512M or 1.5GB (0: no limit)")
    return float(match.group(1)) * _UNITS[(match.group(2) or "").lower()]


def study_footprint(compiled, members: int, samples: int, until: float, method, noise_rows: int = 1,
                    record: bool = True) -> Footprint:
    """The memory a batched run of ``compiled`` needs: ``members`` side by side,
    ``samples`` recorded (the corners included) over ``until`` machine seconds,
    with ``method``; each noise generator holds ``noise_rows`` realizations; ``record=False``:
    the members' traces are not held, only each sample's moments and their last values."""
    board = compiled.board
    channels = len(board.channels) or len(compiled.net_names)
    size = compiled.n_states * members
    fp = Footprint()
    if record:
        fp.parts.append((f"the record ({members} members × {samples} samples × {channels} channels)", 8.0 * members * samples * channels))
    else:
        fp.parts.append((f"each sample's moments and the members' last values ({channels} channels)",
                         8.0 * channels * (2 * samples + members)))
    name = getattr(method, "__name__", str(method))
    if name in _EXPLICIT_VECTORS:
        fp.parts.append((f"the solver ({name}) {_EXPLICIT_VECTORS[name]} vectors of {size} states", 8.0 * _EXPLICIT_VECTORS[name] * size))
    else:
        fp.parts.append((f"the solver's Jacobian ({name}: {size} × {size} states)", 8.0 * _IMPLICIT_MATRICES * size * size + 240.0 * size))
    fp.parts.append(("step ends and samples in chunks", 8.0 * min(_CHUNKS, 8 * size * max(samples, 1)) + 32.0 * samples))
    resolver = SettingResolver(board, compiled.params, set(board.drivers()))
    noise = 0.0
    for el in board.elements:
        hook = ELEMENTS[el.kind].footprint
        if hook is not None:
            noise += hook(el, resolver, until, noise_rows)
    if noise:
        fp.parts.append((f"the noise records ({noise_rows} realization{'s' * (noise_rows != 1)} each)", noise))
    return fp


def check_footprint(fp: Footprint, what: str, memory=None, location: Location | None = None, advice: str = "") -> None:
    """Refuse a study whose estimate ``fp`` exceeds the budget (:func:`memory_budget`),
    naming the estimate, its largest parts and what brings it down."""
    budget = memory_budget(memory)
    if budget is None or fp.total <= budget:
        return
    source = "--memory" if memory is not None else f"{MEMORY_FRACTION:g} of the machine's memory; --memory"
    raise RunError(
        f"{what} would need about {format_bytes(fp.total)} of memory, more than its budget of {format_bytes(budget)} "
        f"({source}): {fp.describe()}; bring it down with {advice or 'fewer members or samples'}, or raise --memory",
        location,
    )


def check_study(compiled, what: str, members: int, samples: int, corners: int, until: float, method,
                noise_rows: int = 1, memory=None) -> Footprint:
    """:func:`study_footprint` and :func:`check_footprint` for a sweep or an ensemble:
    ``samples`` recorded, ``corners`` of them the solver's corners (they join the record)."""
    fp = study_footprint(compiled, members, samples, until, method, noise_rows)
    check_footprint(fp, what, memory, Location(compiled.board.path), ", ".join(_ways(fp, samples, corners)))
    return fp


def check_chunked(compiled, what: str, members: int, size: int, samples: int, corners: int, until: float, method,
                  keep: bool = True, workers=None, noise: bool = False, memory=None) -> Footprint:
    """The estimate of a study solved in blocks of ``size`` members (:mod:`analogsim.runtime.study`):
    a block's working set on each of the ``workers`` solving at once, and what the study keeps
    of every member (its traces if ``keep``, else its last values); refused beyond the budget."""
    blocks = -(-members // size)
    at_once = max(1, min(int(workers or 1), blocks))
    one = study_footprint(compiled, size, samples, until, method, size if noise else 1, record=keep)
    fp = Footprint([(f"{part} × {at_once} blocks at once" if at_once > 1 else part, b * at_once) for part, b in one.parts])
    channels = len(compiled.board.channels) or len(compiled.net_names)
    if blocks > 1:
        if keep:
            fp.parts.append((f"the members' traces ({members} members × {samples} samples × {channels} channels)",
                             8.0 * members * samples * channels))
        else:
            fp.parts.append((f"the statistics and every member's last values ({channels} channels)",
                             8.0 * channels * (members + 3 * samples * (at_once + 1))))
    ways = _ways(fp, samples, corners)
    if keep and blocks > 1:
        ways.insert(0, "the members' traces not kept (keep_members=False; on the command line, no --keep-members)")
    if size > 1 and not fp.largest().startswith("the members' traces"):
        ways.insert(0, "smaller blocks (--block)" + (" or fewer workers (--workers)" if at_once > 1 else ""))
    check_footprint(fp, what, memory, Location(compiled.board.path), ", ".join(ways))
    return fp


def _ways(fp: Footprint, samples: int, corners: int) -> list[str]:
    """What brings the estimate ``fp`` down, its largest part first."""
    largest = fp.largest()
    ways = []
    if largest.startswith(("the record", "the members' traces")):
        if corners > samples // 2:
            ways.append(f"fewer corners ({corners} of the {samples} samples are corners: a coarser noise step, dt)")
        ways.append("fewer samples (--samples)")
    if largest.startswith("the solver's Jacobian"):
        ways.append("an explicit method (--method DOP853)")
    ways.append("fewer members")
    return ways
