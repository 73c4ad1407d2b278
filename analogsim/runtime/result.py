"""Results as data: one record for a run, a sweep and an ensemble.

Every record has the samples ``t`` (machine seconds), ``traces`` (channel ->
machine units), how the channels and the time map to problem units, and the
overload log.  A sweep's or an ensemble's record has a members axis: each
trace has shape (members, samples), and each overload names its member.
Plotting lives in :mod:`analogsim.draw.plot`."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from ..errors import RunError
from ..io.output import open_replacing

__all__ = ["Overload", "MemberOverload", "Record", "Result", "SweepResult", "EnsembleResult", "channels_of", "record_fields", "lit_overloads"]


@dataclass(frozen=True)
class Overload:
    """One lit overload lamp: which element, when first beyond one machine
    unit, and how far it went (``peak``, signed, at ``peak_time``); in a
    sweep or an ensemble, which ``member``."""

    element: str
    net: str
    time: float
    peak: float
    peak_time: float
    clipped: bool = False
    member: int | None = None

    @property
    def excess_pct(self) -> float:
        """How far beyond full scale, in percent of one machine unit."""
        return (abs(self.peak) - 1.0) * 100.0

    def to_dict(self) -> dict:
        d = {} if self.member is None else {"member": self.member}
        d.update((f.name, getattr(self, f.name)) for f in fields(self) if f.name != "member")
        d["value"] = self.peak
        d["excess_pct"] = self.excess_pct
        return d

    def __str__(self) -> str:
        clip = ", clipped" if self.clipped else ""
        who = "" if self.member is None else f" member {self.member}:"
        return (
            f"OVERLOAD{who} {self.element} (net {self.net!r}) at t={self.time:.9g} s: "
            f"peak {self.peak:+.6g} at t={self.peak_time:.6g} s ({self.excess_pct:.3g}% beyond full scale{clip})"
        )


#: The name an ensemble's overloads had: every overload may name its member now.
MemberOverload = Overload


def channels_of(board, net_names) -> list:
    """The board's recorder channels; every net (one machine unit a unit) if it declares none."""
    from ..netlist.ir import Channel

    return list(board.channels) or [Channel(name=n, net=n) for n in net_names]


def record_fields(board, channels) -> dict:
    """The record's fields that come from the board: how channels and time map to problem units."""
    return {
        "scales": {c.name: c.scale for c in channels},
        "units": {c.name: c.unit for c in channels},
        "variables": {c.name: c.variable for c in channels},
        "channel_nets": {c.name: c.net for c in channels},
        "time_unit": board.time.unit,
        "time_per_second": board.time.per_second,
        "time_start": board.time.start,
        "board_path": board.path,
    }


class _ProblemTraces(dict):
    """Channels in problem units; calling it gives itself (``problem_traces()`` reads as before)."""

    def __call__(self) -> "_ProblemTraces":
        return self


@dataclass(kw_only=True)
class Result:
    """The record of a run, a sweep or an ensemble.

    ``traces[channel]``: machine units, shape (samples,) for one run and
    (members, samples) where there are ``members``; ``overloads``: every lit
    lamp, in order of its instant (each names its member where there are
    members); ``modes``: the machine's mode (IC, OP, HOLD) at each sample;
    ``nets``: every net of a single run (``traces`` holds every net when the
    board declares no channel)."""

    t: np.ndarray
    traces: dict[str, np.ndarray]
    overloads: list[Overload] = field(default_factory=list)
    members: int | None = None
    modes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype="<U4"))
    nets: dict[str, np.ndarray] = field(repr=False, default_factory=dict)
    scales: dict[str, float] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    variables: dict[str, str] = field(default_factory=dict)
    channel_nets: dict[str, str] = field(default_factory=dict)
    time_unit: str = "s"
    time_per_second: float = 1.0
    time_start: float = 0.0
    board_path: str | None = None
    profile: str = "ideal"
    solver: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    finals: dict[str, np.ndarray] = field(repr=False, default_factory=dict)  # each member's last values, where there are members

    what = "run"  # what the record is of, in messages

    @classmethod
    def from_states(cls, compiled, t, x, modes, overloads, solver, held=None) -> "Result":
        """A single run's record from its states ``x`` (n, samples) (``held``: the
        states of its elements with memory at the samples, (elements, samples))."""
        from .memory import holding

        with holding(compiled.modes, held):
            values = compiled.net_values(t, x)
        nets = {name: values[k] for k, name in enumerate(compiled.net_names)}
        board = compiled.board
        channels = channels_of(board, compiled.net_names)
        return cls(
            t=t,
            traces={c.name: nets[c.net] for c in channels},
            overloads=overloads,
            modes=modes,
            nets=nets,
            profile=compiled.profile.name,
            solver=solver,
            **record_fields(board, channels),
        )

    # -- views -------------------------------------------------------------------------
    @property
    def problem_t(self) -> np.ndarray:
        """The independent variable of the problem at each sample."""
        return self.time_start + self.time_per_second * self.t

    @property
    def problem_traces(self) -> dict[str, np.ndarray]:
        """Channels in problem units (machine units times each channel's scale)."""
        return _ProblemTraces((name, v * self.scales[name]) for name, v in self.traces.items())

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def final(self) -> dict:
        """Each channel's last value, machine units (one per member where there are members)."""
        if self.members is None:
            return {name: float(v[-1]) for name, v in self.traces.items()}
        if self.finals:  # (kept whether or not the members' traces are)
            return dict(self.finals)
        return {name: v[:, -1] for name, v in self.traces.items()}

    def overloads_of(self, member: int) -> list[Overload]:
        """The overloads of one member."""
        return [o for o in self.overloads if o.member == member]

    def _channel(self, name: str) -> np.ndarray:
        if name not in self.traces:
            raise RunError(f"the {self.what} has no channel {name!r} (channels: {', '.join(self.traces)})")
        if self.members is None:
            raise RunError(f"a single run has no members to take the statistics of channel {name!r} over")
        return self.traces[name] * self.scales[name]

    def mean(self, name: str) -> np.ndarray:
        """Mean of a channel over the members at each sample, problem units."""
        return self._channel(name).mean(axis=0)

    def variance(self, name: str, ddof: int = 1) -> np.ndarray:
        """Variance of a channel over the members at each sample, problem units squared."""
        return self._channel(name).var(axis=0, ddof=ddof)

    def variance_band(self, name: str, confidence: float = 0.99) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sample variance and the two-sided ``confidence`` band for the true variance.

        For ``M`` independent Gaussian members, ``(M-1) s²/σ²`` is χ² with ``M-1``
        degrees of freedom, so ``[(M-1)s²/χ²_{1-α/2}, (M-1)s²/χ²_{α/2}]`` covers σ²
        with probability ``confidence``.
        """
        if not 0 < confidence < 1:
            raise RunError(f"confidence must lie in (0, 1), got {confidence}")
        s2 = self.variance(name)
        dof = self.members - 1
        alpha = 1.0 - confidence
        return s2, dof * s2 / chi2.ppf(1.0 - alpha / 2, dof), dof * s2 / chi2.ppf(alpha / 2, dof)

    # -- output --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "profile": self.profile,
            "t_end": self.t_end,
            "final": self.final,
            "final_problem_units": {n: float(v[-1]) for n, v in self.problem_traces.items()},
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def to_csv(self, path: str | Path) -> None:
        """Time then every channel (machine units), one row per sample; with
        members, one column per channel and member (``x[0]``, ``x[1]``, ...)."""
        if self.members is None:
            columns = [(name, v) for name, v in self.traces.items()]
        else:
            columns = [(f"{name}[{m}]", v[m]) for name, v in self.traces.items() for m in range(self.members)]
        with open_replacing(path, "w", "CSV file", newline="") as fh:  # whole or not at all
            writer = csv.writer(fh)
            writer.writerow(["t", *(name for name, _ in columns)])
            for i, t in enumerate(self.t):
                writer.writerow([repr(float(t)), *(repr(float(v[i])) for _, v in columns)])

    def plot(self, path: str | Path, **kwargs):
        """A strip chart of the channels, every member's trace on its channel's strip
        (see :func:`analogsim.draw.plot.strip_chart`)."""
        from ..draw.plot import strip_chart

        return strip_chart(self, path, **kwargs)


#: The name the common part of the records had.
Record = Result


@dataclass(kw_only=True)
class SweepResult(Result):
    """A sweep's record: member ``j`` is the run with ``param`` at ``values[j]``."""

    param: str
    values: np.ndarray

    what = "sweep"

    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "param": self.param,
            "values": self.values.tolist(),
            "t_end": self.t_end,
            "final": {k: v.tolist() for k, v in self.final.items()},
            "overloads": [[_without_member(o) for o in self.overloads_of(j)] for j in range(self.members)],
        }


@dataclass(kw_only=True)
class EnsembleResult(Result):
    """An ensemble's record: member ``m`` runs the ``m``-th record of every noise generator.

    ``moments``: the members' mean and spread of every channel at every sample,
    accumulated block by block (:mod:`analogsim.runtime.stats`); ``traces`` holds
    every member's trace only where they were kept (``keep_members``)."""

    moments: object = None

    what = "ensemble"

    def mean(self, name: str) -> np.ndarray:
        if self.moments is None:
            return super().mean(name)
        return self._moment(name).mean[name] * self.scales[name]

    def variance(self, name: str, ddof: int = 1) -> np.ndarray:
        if self.moments is None:
            return super().variance(name, ddof)
        return self._moment(name).variance(name, ddof) * self.scales[name] ** 2

    def quantile(self, name: str, q) -> np.ndarray:
        """The members' ``q`` quantile(s) of a channel at every sample, problem units: exact
        (:func:`numpy.quantile`, linear), so it needs every member's trace (``keep_members=True``)."""
        if name in self.scales and name not in self.traces:
            raise RunError(f"the quantiles of channel {name!r} need every member's trace: run the ensemble with keep_members=True")
        return np.quantile(self._channel(name), q, axis=0)

    def _moment(self, name: str):
        if name not in self.moments.mean:
            raise RunError(f"the ensemble has no channel {name!r} (channels: {', '.join(self.moments.mean)})")
        return self.moments

    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "profile": self.profile,
            "members": self.members,
            "t_end": self.t_end,
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }


def lit_overloads(compiled, lamps, members: bool = False) -> list[Overload]:
    """The overloads of the lit lamps (:class:`~analogsim.runtime.lamps.Lamps` over
    ``compiled.watched``), in order of their instants; ``members``: each names its member."""
    clip = compiled.profile.clip
    out = []
    for lamp in lamps.lit():
        designator, k = compiled.watched[lamp.watched]
        out.append(Overload(
            designator, compiled.net_names[k], lamp.time, lamp.peak, lamp.peak_time,
            clipped=clip is not None and abs(lamp.peak) >= clip - 1e-12, member=lamp.member if members else None,
        ))
    return out


def _without_member(o: Overload) -> dict:
    d = o.to_dict()
    d.pop("member", None)
    return d
