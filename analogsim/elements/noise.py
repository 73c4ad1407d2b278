"""Noise generators: band-limited Gaussian white noise from a seed.

A noise generator of the period (a gas-tube or diode noise source behind a
filter and an output amplifier) gave a random voltage whose spectrum was
flat far beyond the bandwidth of the problem it drove.  The emulated one is
reproducible: its output is the straight-line interpolation of independent
Gaussian samples ``z_k`` taken every ``dt`` machine seconds,

    out(t) = σ·[z_k + (t - k·dt)/dt · (z_{k+1} - z_k)],   k = floor(t/dt),
    σ = √(q/dt),

so that its two-sided spectral density at low frequency is ``q``
(machine units² · s).  For straight-line interpolation of independent
samples of variance σ², the time-averaged autocorrelation integrates to
``∫R(τ)dτ = σ²·dt``, and the spectral density is

    S(ω) = q · sinc⁴(ω·dt/2),   sinc x = sin x / x,

which is flat to 1% up to ω ≈ 0.245/dt and half its low-frequency value at
ω ≈ 2.00/dt rad/s.  A generator driving a problem must therefore have
``dt`` well below the problem's fastest time constant; the filter sees it
as white noise of intensity ``q``: ``E[out(t) out(t')] ≈ q δ(t - t')``.

A problem in problem units asks for white noise of intensity ``Q`` per
unit of its independent variable (``E[x(h) x(h')] = Q δ(h - h')``).  With
the board's time scale ``β`` (problem units per machine second) and one
machine unit standing for ``xm`` problem units, the generator must be set to
``q = Q / (β·xm²)``: the setting is per machine second, and the board says
how it follows from the problem (see ``patchboards/wind_filter_forward.board``).

The samples come from :func:`numpy.random.default_rng` seeded with
``[seed, block]`` in blocks of :data:`BLOCK` samples, so any stretch of the
record is the same whatever the length of the run.  In an ensemble
(:mod:`analogsim.runtime.ensemble`) member ``m`` takes row ``m`` of each block:
member 0 is the realization a single run of the board gives.  The rows come in
streams of :data:`STREAM_ROWS`: rows 0 to 2,047 from the generator seeded
``[seed, block]``, row ``m`` beyond from the one seeded ``[seed, block, m // 2048]``
(row ``m % 2048`` of it), so that the members ``a`` to ``b`` of a large ensemble
(a chunk of it, :mod:`analogsim.runtime.study`) are drawn without drawing
every member before them: member ``m`` has the same record whatever the
ensemble's size and however it is split.

The sample instants ``k·dt`` are solver segment boundaries (the
interpolated record has a corner there), so a run is an exact solution of
the board for its noise realization.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AnalogsimError
from .base import ElementRule, EmitContext, ParamSpec, Symbol, one_op

__all__ = ["NOISE", "NoiseSource", "BLOCK", "MAX_SAMPLES", "RMS_WARNING"]

#: Samples drawn per block of the record (one seeded generator per block).
BLOCK = 1024
#: A run with more noise samples than this is refused by the check: every sample is a solver corner.
MAX_SAMPLES = 1_000_000
#: Sample rms (machine units) above which the check warns: peaks of 5 rms would overload the output amplifier.
RMS_WARNING = 0.2
#: Bytes of drawn blocks a generator keeps (at least two: an interval may straddle two blocks);
#: a block let go is drawn again, the same, should it be read again.
CACHE_BYTES = 64_000_000
#: Values drawn at a time into a block (a block of a large ensemble is drawn in parts: the
#: same numbers, the stream being read in order, and a megabyte of scratch instead of the block's size).
_DRAW_VALUES = 131_072
#: Members' rows one seeded generator gives per block (the first stream is the one a single run reads).
STREAM_ROWS = 2048


class NoiseSource:
    """One generator's record: ``q`` (machine units² · s), ``dt`` (s), ``seed``.

    Calling it with machine time ``t`` (a float or an array) gives member 0's
    output with the shape of ``t``; :meth:`for_members` gives the ensemble
    variant, whose output carries the members on a last axis.
    """

    def __init__(self, q: float, dt: float, seed: int, members: int | None = None, first: int = 0):
        self.q, self.dt, self.seed = float(q), float(dt), int(seed)
        self.members = members
        self.first = int(first)  # the ensemble's member the first row is
        self.rms = math.sqrt(self.q / self.dt)
        self._rows = members or 1
        self._blocks: dict[int, np.ndarray] = {}  # in the order last read (the least recent first)
        self._keep = self.blocks_kept(self._rows)
        # the last interval of an ensemble's one-instant calls: k, the members' z_k and z_{k+1} - z_k
        self._k: int | None = None
        self._z0 = self._dz = None

    def for_members(self, members) -> "NoiseSource":
        """The same generator in an ensemble of ``members`` independent realizations
        (a count, or a ``range`` of the ensemble's members: a chunk of it)."""
        span = members if isinstance(members, range) else range(int(members))
        return NoiseSource(self.q, self.dt, self.seed, members=len(span), first=span.start)

    @staticmethod
    def blocks_kept(rows: int) -> int:
        """Blocks of ``rows`` realizations a generator keeps drawn (:data:`CACHE_BYTES`)."""
        return max(2, CACHE_BYTES // (BLOCK * rows * 8))

    @staticmethod
    def footprint(blocks: int, rows: int) -> int:
        """Bytes a generator holds over a record of ``blocks`` blocks of ``rows`` realizations."""
        block = BLOCK * rows * 8
        return min(blocks, NoiseSource.blocks_kept(rows)) * block + min(block, _DRAW_VALUES * 8)

    # -- the record ------------------------------------------------------------------
    def _block(self, b: int) -> np.ndarray:
        """Block ``b`` of the record, (BLOCK, rows): sample by sample, every member's value side by side."""
        block = self._blocks.pop(b, None)
        if block is None:
            block = self._draw(b)
            while len(self._blocks) >= self._keep:
                del self._blocks[next(iter(self._blocks))]
        self._blocks[b] = block  # (now the most recent)
        return block

    def _draw(self, b: int) -> np.ndarray:
        # drawn member by member (row by row; in parts, the one stream of each generator),
        # kept sample by sample: an ensemble reads all members of one sample at a time
        block = np.empty((BLOCK, self._rows))
        part = max(1, _DRAW_VALUES // BLOCK)
        first, end = self.first, self.first + self._rows
        for stream in range(first // STREAM_ROWS, (end - 1) // STREAM_ROWS + 1):
            rng = np.random.default_rng([self.seed, b] + ([stream] if stream else []))
            start = stream * STREAM_ROWS
            skip = max(first - start, 0)  # rows before the first member: drawn and let go
            while skip:
                rows = min(part, skip)
                rng.standard_normal((rows, BLOCK))
                skip -= rows
            r, stop = max(first, start), min(end, start + STREAM_ROWS)
            while r < stop:
                rows = min(part, stop - r)
                z = rng.standard_normal((rows, BLOCK))
                z *= self.rms  # (in place: the one scratch array)
                block[:, r - first : r - first + rows] = z.T
                r += rows
        return block

    def samples(self, k) -> np.ndarray:
        """The scaled samples ``σ·z_k`` for integer ``k >= 0``: shape ``(rows, *k.shape)``."""
        k = np.asarray(k, dtype=np.int64)
        flat = k.reshape(-1)
        out = np.empty((self._rows, flat.size))
        b, i = np.divmod(flat, BLOCK)
        for block in np.unique(b):
            mask = b == block
            out[:, mask] = self._block(int(block))[i[mask]].T
        return out.reshape((self._rows,) + k.shape)

    def _by_sample(self, k: np.ndarray) -> np.ndarray:
        """The scaled samples ``σ·z_k`` of every member for the integers ``k`` (1-D): (len(k), rows)."""
        out = np.empty((k.size, self._rows))
        b, i = np.divmod(k, BLOCK)
        for block in np.unique(b):
            mask = b == block
            out[mask] = self._block(int(block))[i[mask]]
        return out

    def value(self, t: float) -> float:
        """Member 0 at one instant (the fast path of the one-state right-hand side)."""
        u = t / self.dt
        if u <= 0.0:
            return float(self._block(0)[0, 0])  # (sample 0, member 0)
        k = int(u)
        f = u - k
        b, i = divmod(k, BLOCK)
        z0 = self._block(b)[i, 0]
        z1 = self._block(b)[i + 1, 0] if i + 1 < BLOCK else self._block(b + 1)[0, 0]
        return float(z0 + f * (z1 - z0))

    def _column(self, k: int) -> np.ndarray:
        b, i = divmod(k, BLOCK)
        return self._block(b)[i]

    def _members_at(self, u: float) -> np.ndarray:
        """Every member at ``u = t/dt`` (finite): the batch right-hand side of an
        ensemble asks for one instant at a time, mostly within one sample interval."""
        if u < 0.0:
            u = 0.0
        k = int(u)  # floor, u being >= 0
        if k != self._k:
            z0 = self._column(k)
            self._z0, self._dz, self._k = z0, self._column(k + 1) - z0, k
        return self._z0 + (u - k) * self._dz

    def __call__(self, t):
        if self.members is not None and isinstance(t, (float, int)):
            u = t / self.dt
            if math.isfinite(u):
                return self._members_at(float(u))
        t = np.asarray(t, dtype=float)
        u = np.maximum(t / self.dt, 0.0)
        k = np.floor(u).astype(np.int64)
        f = u - k
        if self.members is None:
            z0, z1 = self.samples(k), self.samples(k + 1)
            values = z0 + f * (z1 - z0)  # (rows, *t.shape)
            return values[0] if t.ndim else float(values[0])
        # members on the last axis; a trailing axis of length 1 on t (samples × members) is theirs
        flat = k.reshape(-1)
        z0, z1 = self._by_sample(flat), self._by_sample(flat + 1)
        values = (z0 + f.reshape(-1, 1) * (z1 - z0)).reshape(t.shape + (self._rows,))
        if t.ndim and t.shape[-1] == 1:
            values = values.reshape(t.shape[:-1] + (self._rows,))
        return values

    def knots(self, t0: float, t1: float) -> list[float]:
        """The sample instants strictly inside ``(t0, t1)``: solver segment boundaries."""
        first = math.floor(t0 / self.dt) + 1
        last = math.ceil(t1 / self.dt) - 1
        eps = 1e-12 * max(1.0, abs(t1))
        return [k * self.dt for k in range(max(first, 1), last + 1) if t0 + eps < k * self.dt < t1 - eps]


def _settings(el, settings) -> tuple[float, float, float]:
    """``(q, dt, seed)``; ``settings``: anything with ``number(el, key)`` (the resolver, the compiler's context)."""
    return float(settings.number(el, "q")), float(settings.number(el, "dt")), float(settings.number(el, "seed"))


def _emit_noise(el, ctx: EmitContext) -> str:
    source = NoiseSource(*_settings(el, ctx))
    # an ensemble's members each take their own row of the record
    name = ctx.constant("_nz", source, scalar=source.value, members=source.for_members)
    ctx.add_segment_source(source.knots)
    return f"{name}(t)"


def _validate_noise(el, resolver, profile):
    """(severity, message) findings on a noise generator's settings."""
    q, dt, seed = _settings(el, resolver)
    out = []
    if not q > 0:
        out.append(("error", f"noise generator {el.designator}: q={q:g}; expected a positive intensity (machine units² · s)"))
    if not dt > 0:
        out.append(("error", f"noise generator {el.designator}: dt={dt:g}; expected a positive sample spacing (machine s)"))
    if not (seed >= 0 and float(seed).is_integer() and seed < 2**63):
        out.append(("error", f"noise generator {el.designator}: seed={seed:g}; expected a whole number 0 ≤ seed < 2^63"))
    if out:
        return out
    rms = math.sqrt(q / dt)
    if rms > RMS_WARNING:
        out.append((
            "warning",
            f"noise generator {el.designator}: samples of {rms:.3g} machine units rms (q/dt = {q / dt:.3g}); "
            f"above {RMS_WARNING:g} rms the output amplifier overloads on the peaks (lower q or raise dt)",
        ))
    board = resolver.board
    if board.operate is not None:
        try:
            samples = board.operate.value(resolver.params) / dt
        except AnalogsimError:  # a bad operate formula is reported where the operate time is used
            samples = 0.0
        if samples > MAX_SAMPLES:
            out.append((
                "error",
                f"noise generator {el.designator}: dt={dt:g} s gives {samples:.3g} samples over the operate time; "
                f"at most {MAX_SAMPLES} (every sample is a corner no solver step may straddle)",
            ))
    for other in board.elements:
        if other.kind == "noise" and other.designator != el.designator and board.elements.index(other) < board.elements.index(el):
            if float(resolver.number(other, "seed")) == seed:
                out.append((
                    "warning",
                    f"noise generator {el.designator} has the same seed ({seed:g}) as {other.designator}: "
                    "the two give the same record",
                ))
    return out


def _footprint_noise(el, resolver, until: float, rows: int) -> int:
    """Bytes of the record a run of ``until`` machine seconds holds drawn (:meth:`NoiseSource.footprint`)."""
    _, dt, _ = _settings(el, resolver)
    if not (dt > 0 and until > 0 and math.isfinite(until / dt)):
        return 0
    return NoiseSource.footprint(math.ceil((until / dt + 2) / BLOCK), rows)


NOISE = ElementRule(
    kind="noise",
    aliases=("noisegen",),
    prefix="N",
    family="noise",
    min_inputs=0,
    max_inputs=0,
    gains=False,
    params=(
        ParamSpec("q", "expr", required=True, doc="two-sided spectral density at low frequency, machine units² · s"),
        ParamSpec("dt", "expr", required=True, doc="sample spacing, machine seconds (far below the problem's time constants)"),
        ParamSpec("seed", "expr", default="0", doc="a whole number; the same seed gives the same record"),
    ),
    equation="out(t) = √(q/dt)·(z_k + (t/dt - k)(z_{k+1} - z_k)), z_k iid N(0,1), k = ⌊t/dt⌋; "
    "spectral density q·sinc⁴(ω·dt/2)",
    doc="Gaussian noise generator: band-limited white noise of intensity q; sample instants are solver "
    "segment boundaries",
    emit=_emit_noise,
    validate=_validate_noise,
    footprint=_footprint_noise,
    ops=one_op,
    symbol=Symbol(shape="box", label="noise", precedes=True),
)
