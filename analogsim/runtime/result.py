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

__all__ = ["Overload", "MemberOverload", "Record", "Result", "SweepResult", "EnsembleResult", "channels_of", "record_fields", "lit_overloads", "json_default"]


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
        "title": board.title,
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
    title: str = ""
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

    def __getitem__(self, name: str) -> np.ndarray:
        """A channel's trace in problem units (``result["x"]``)."""
        if name not in self.traces:
            raise RunError(f"the {self.what} has no channel {name!r} (channels: {', '.join(self.traces)})")
        return self.traces[name] * self.scales.get(name, 1.0)

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def time_is_machine_time(self) -> bool:
        """Whether the problem's time is machine seconds (``time s per_second=1 start=0``)."""
        return (self.time_unit, self.time_per_second, self.time_start) == ("s", 1.0, 0.0)

    @property
    def problem_t_end(self) -> float:
        """The problem's independent variable at the last sample."""
        return float(self.problem_t[-1])

    @property
    def final_problem(self) -> dict:
        """Each channel's last value, problem units (one per member where there are members)."""
        # (from the last values, which a study keeps whether or not it keeps the members' traces)
        return {name: v * self.scales.get(name, 1.0) for name, v in self.final.items()}

    def time_column(self) -> str:
        """The problem time's column name in tables (CSV): ``problem_t [UNIT]``."""
        return f"problem_t [{self.time_unit or '1'}]"

    def column(self, name: str, member: int | None = None) -> str:
        """A channel's column name in problem units: ``name [unit]`` (``[1]``: no unit;
        a member's: ``name[member] [unit]``)."""
        base = name if member is None else f"{name}[{member}]"
        return f"{base} [{self.units.get(name) or '1'}]"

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
    def units_dict(self) -> dict:
        """How the record maps to problem units: each channel's unit, scale and variable, and the time base."""
        return {
            "title": self.title,
            "units": dict(self.units),
            "scales": dict(self.scales),
            "variables": dict(self.variables),
            "time": {"unit": self.time_unit, "per_second": self.time_per_second, "start": self.time_start},
        }

    def traces_dict(self) -> dict:
        """Every sample: machine time ``t`` (s), ``problem_t``, the channels in problem
        units (``traces``) and in machine units (``machine_traces``)."""
        return {
            "t": self.t.tolist(),
            "problem_t": self.problem_t.tolist(),
            "traces": {name: v.tolist() for name, v in self.problem_traces.items()},
            "machine_traces": {name: v.tolist() for name, v in self.traces.items()},
        }

    def to_dict(self, traces: bool = False) -> dict:
        """The record as data: final values (machine units, and problem units), the
        units, scales and time base, the overloads; with ``traces``, every sample."""
        d = {
            "board": self.board_path,
            "profile": self.profile,
            "t_end": self.t_end,
            "problem_t_end": self.problem_t_end,
            "final": self.final,
            "final_problem_units": self.final_problem,
            **self.units_dict(),
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }
        return {**d, **self.traces_dict()} if traces else d

    def to_json(self, traces: bool = False) -> str:
        return json.dumps(self.to_dict(traces=traces), indent=2, default=json_default)

    def _repr_html_(self) -> str:
        """What a notebook shows: final values in problem units, the lit lamps, a small strip chart."""
        from ..draw.inline import result_html

        return result_html(self)

    def to_csv(self, path: str | Path, machine_units: bool = False) -> None:
        """One row per sample: machine time ``t [s]``, the problem's time
        (``problem_t [UNIT]``), every channel in problem units (``x [m]``); with
        ``machine_units``, time then every channel in machine units (``t,x,...``).
        With members, one column per channel and member (``x[0] [m]``, ...)."""
        values = self.traces if machine_units else self.problem_traces

        def name(channel, member=None):
            if not machine_units:
                return self.column(channel, member)
            return channel if member is None else f"{channel}[{member}]"

        if self.members is None:
            columns = [(name(c), v) for c, v in values.items()]
        else:
            columns = [(name(c, m), v[m]) for c, v in values.items() for m in range(self.members)]
        times = [("t", self.t)] if machine_units else [("t [s]", self.t), (self.time_column(), self.problem_t)]
        columns = times + columns
        with open_replacing(path, "w", "CSV file", newline="") as fh:  # whole or not at all
            writer = csv.writer(fh)
            writer.writerow([label for label, _ in columns])
            for i in range(len(self.t)):
                writer.writerow([repr(float(v[i])) for _, v in columns])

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

    def to_dict(self, traces: bool = False) -> dict:
        d = {
            "board": self.board_path,
            "param": self.param,
            "values": self.values.tolist(),
            "t_end": self.t_end,
            "final": {k: v.tolist() for k, v in self.final.items()},
            "final_problem_units": {k: v.tolist() for k, v in self.final_problem.items()},
            **self.units_dict(),
            "overloads": [[_without_member(o) for o in self.overloads_of(j)] for j in range(self.members)],
        }
        return {**d, **self.traces_dict()} if traces else d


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

    def to_dict(self, traces: bool = False) -> dict:
        d = {
            "board": self.board_path,
            "profile": self.profile,
            "members": self.members,
            "t_end": self.t_end,
            **self.units_dict(),
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }
        return {**d, **self.traces_dict()} if traces else d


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


def json_default(value):
    """numpy's numbers and arrays as JSON (a batch's final values are arrays)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def _without_member(o: Overload) -> dict:
    d = o.to_dict()
    d.pop("member", None)
    return d
