"""Results as data: sampled channels in machine units, the overload log, and
conversions to problem units.  Plotting lives in :mod:`analogsim.draw.plot`."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Overload", "Record", "Result"]


@dataclass(frozen=True)
class Overload:
    """One lit overload lamp: which element, when first beyond one machine
    unit, and how far it went (``peak``, signed, at ``peak_time``)."""

    element: str
    net: str
    time: float
    peak: float
    peak_time: float
    clipped: bool = False

    @property
    def excess_pct(self) -> float:
        """How far beyond full scale, in percent of one machine unit."""
        return (abs(self.peak) - 1.0) * 100.0

    def to_dict(self) -> dict:
        d = asdict(self)
        d["value"] = self.peak
        d["excess_pct"] = self.excess_pct
        return d

    def __str__(self) -> str:
        clip = ", clipped" if self.clipped else ""
        return (
            f"OVERLOAD {self.element} (net {self.net!r}) at t={self.time:.9g} s: "
            f"peak {self.peak:+.6g} at t={self.peak_time:.6g} s ({self.excess_pct:.3g}% beyond full scale{clip})"
        )


def channels_of(board, net_names) -> list:
    """The board's recorder channels; every net (one machine unit a unit) if it declares none."""
    from ..netlist.ir import Channel

    return list(board.channels) or [Channel(name=n, net=n) for n in net_names]


def record_fields(board, channels) -> dict:
    """The :class:`Record` fields that come from the board: how channels and time map to problem units."""
    return {
        "scales": {c.name: c.scale for c in channels},
        "units": {c.name: c.unit for c in channels},
        "variables": {c.name: c.variable for c in channels},
        "time_unit": board.time.unit,
        "time_per_second": board.time.per_second,
        "time_start": board.time.start,
        "board_path": board.path,
    }


@dataclass(kw_only=True)
class Record:
    """What every record of runs has: samples ``t`` (machine seconds), ``traces``
    (channel -> machine units), how channels and time map to problem units,
    and where the record came from."""

    t: np.ndarray
    traces: dict[str, np.ndarray]
    scales: dict[str, float] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    variables: dict[str, str] = field(default_factory=dict)
    time_unit: str = "s"
    time_per_second: float = 1.0
    time_start: float = 0.0
    board_path: str | None = None
    profile: str = "ideal"
    solver: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def problem_t(self) -> np.ndarray:
        """The independent variable of the problem at each sample."""
        return self.time_start + self.time_per_second * self.t

    def problem_traces(self) -> dict[str, np.ndarray]:
        """Channels in problem units (machine units times each channel's scale)."""
        return {name: v * self.scales[name] for name, v in self.traces.items()}


@dataclass(kw_only=True)
class Result(Record):
    """A run's record.  ``traces`` holds every net when the board declares no channel."""

    overloads: list[Overload]
    modes: np.ndarray
    nets: dict[str, np.ndarray] = field(repr=False, default_factory=dict)

    @classmethod
    def from_states(cls, compiled, t, x, modes, overloads, solver) -> "Result":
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
    def t_end(self) -> float:
        return float(self.t[-1])

    @property
    def final(self) -> dict[str, float]:
        """Each channel's last value, machine units."""
        return {name: float(v[-1]) for name, v in self.traces.items()}

    # -- output --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "profile": self.profile,
            "t_end": self.t_end,
            "final": self.final,
            "final_problem_units": {n: float(v[-1]) for n, v in self.problem_traces().items()},
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    def to_csv(self, path: str | Path) -> None:
        """Time then every channel (machine units), one row per sample."""
        names = list(self.traces)
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["t", *names])
            for i, t in enumerate(self.t):
                writer.writerow([repr(float(t)), *(repr(float(self.traces[n][i])) for n in names)])

    def plot(self, path: str | Path, **kwargs):
        """A strip chart of the channels (see :func:`analogsim.draw.plot.strip_chart`)."""
        from ..draw.plot import strip_chart

        return strip_chart(self, path, **kwargs)
