"""The record: historical results reproduced on the emulated machine, each
printed beside the report's numbers.

Each result is a module of this package with ``NAME``, ``TITLE`` and
``reproduce(plot_dir=None, profile="ideal") -> Reproduction``; the registry
below names them so that ``analogsim reproduce list`` can show them without
importing them all.
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass, field

from ..errors import AnalogsimError, did_you_mean

__all__ = ["Reproduction", "REGISTRY", "reproduce", "names"]

#: name -> (module, one-line description)
REGISTRY: dict[str, tuple[str, str]] = {}


def register(name: str, module: str, description: str) -> None:
    REGISTRY[name] = (module, description)


@dataclass
class Reproduction:
    """A reproduced result: rows of data (one dict per row, the same keys in
    every row), notes on what was run and why, and any plots written."""

    name: str
    title: str
    rows: list[dict]
    notes: list[str] = field(default_factory=list)
    extra: dict = field(default_factory=dict)
    plots: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"name": self.name, "title": self.title, "rows": self.rows, "notes": self.notes, "plots": self.plots, **self.extra}

    def to_text(self) -> str:
        """The human text, within 100 columns (:mod:`analogsim.record.text`)."""
        from .text import to_text

        return to_text(self.title, self.rows, self.notes, self.plots)


def names() -> list[str]:
    return list(REGISTRY)


def reproduce(name: str, plot_dir=None, profile: str = "ideal", **options) -> Reproduction:
    """Reproduce the named historical result."""
    if name not in REGISTRY:
        raise AnalogsimError(f"no reproducible result {name!r}{did_you_mean(name, [*REGISTRY, 'list'])}; known: {', '.join(REGISTRY) or 'none'}")
    module = importlib.import_module(REGISTRY[name][0])
    known = inspect.signature(module.reproduce).parameters
    unknown = sorted(key for key in options if key not in known)
    if unknown:
        raise AnalogsimError(f"reproduce {name} takes no option {', '.join(unknown)}")
    return module.reproduce(plot_dir=plot_dir, profile=profile, **options)


# The registry: one line per result (the modules are imported only when run).
register("wind-coefficients", "analogsim.record.wind_coefficients", "interim wind-model coefficients recovered from Table 1")
register("table1", "analogsim.record.table1", "Table 1: frozen system functions on the frozen Figure 25/26 boards beside the report and formula (30)")
register("fig30", "analogsim.record.fig30", "Figure 30: time-varying system function on the Figure 25/26 boards, frozen and zero starts, vs the exact solution")
register("balloon", "analogsim.record.balloon", "balloon platform on the coupled and modal boards: Tables II-III, the Appendix II line, gust pendulation")
register("euler", "analogsim.record.euler", "Euler equation Y' + Y/(a+t) = X: emulated system function vs the closed form (24), and a start off it")
register("wind-sysfun", "analogsim.record.wind_sysfun", "wind model system function from `sysfun` boards: |H| and phase vs altitude, time-varying beside frozen")
# adjoint loops (issue 5): variance and covariance by adjoint runs, and the Zadeh cross-check
register("wind-variance", "analogsim.record.wind_variance", "wind filter variance from adjoint runs (one per altitude) vs Lyapunov and a Monte Carlo ensemble; covariance from two runs")
register("zadeh-check", "analogsim.record.zadeh_check", "transform (5) of the weighting function from adjoint runs vs the zero-state solution of (28)-(29)")
# the launch vehicle of section V (issue 13): Figure 32 and the adjoint bending-moment envelope (a reconstruction)
register("launch-vehicle", "analogsim.record.launch_vehicle", "launch vehicle (reconstruction): design-wind bending moment (Figure 32) and 3-sigma envelope from adjoint runs vs Lyapunov")
# what the REAC's own column says (issue 22): hand-set machines, the setting error fitted to Table 1's computer column
register("reac-column", "analogsim.record.reac_column", "Table 1's computer column beside hand-set emulated REACs: setting error fitted per set-up")
