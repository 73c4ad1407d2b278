"""Compare: a patched set-up against the exact digital solution of the
equations it is meant to solve.

A board names its problem (``problem FILE``) and maps each recorder channel
to a problem variable (``var=``, default the channel's name).  ``check``
runs the board, converts machine time and machine units to problem units
(the board's ``time`` header and each channel's ``scale``), solves the
problem with the exact digital solver at the same instants, and reports
per variable the largest error as a percentage of the channel's full scale
(the problem value of one machine unit, i.e. ``|scale|``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..check import resolve_params
from ..errors import BoardError, Location
from ..netlist.ir import Board
from ..netlist.parser import resolve_beside

__all__ = ["VariableCheck", "CheckReport", "check_board", "board_problem", "DEFAULT_TOLERANCE_PCT"]

#: Default pass mark: 0.1 % of full scale, the REAC's accuracy per operation.
DEFAULT_TOLERANCE_PCT = 0.1


@dataclass(frozen=True)
class VariableCheck:
    channel: str
    variable: str
    unit: str
    full_scale: float
    max_abs_error: float
    error_pct_fs: float
    at: float  # problem time of the largest error


@dataclass
class CheckReport:
    board: str | None
    problem: str
    profile: str
    tolerance_pct: float
    variables: dict[str, VariableCheck]
    overloads: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    independent: str = "t"  # the problem's independent variable, which ``at`` is a value of
    time_unit: str = ""

    @property
    def passed(self) -> bool:
        return all(v.error_pct_fs <= self.tolerance_pct for v in self.variables.values())

    @property
    def worst_pct_fs(self) -> float:
        return max((v.error_pct_fs for v in self.variables.values()), default=0.0)

    def to_dict(self) -> dict:
        return {
            "board": self.board,
            "problem": self.problem,
            "profile": self.profile,
            "tolerance_pct_fs": self.tolerance_pct,
            "passed": self.passed,
            "variables": {name: asdict(v) for name, v in self.variables.items()},
            "independent": self.independent,
            "time_unit": self.time_unit,
            "overloads": [o.to_dict() for o in self.overloads],
            "notes": list(self.notes),
        }

    def to_text(self) -> str:
        lines = [f"check {self.board} against {self.problem} ({self.profile} profile)"]
        for v in self.variables.values():
            unit = f" {v.unit}" if v.unit else ""
            lines.append(
                f"  {v.variable:>10} ({v.channel}): max error {v.max_abs_error:.3g}{unit} = "
                f"{v.error_pct_fs:.3g}% of full scale {v.full_scale:g}{unit} at {self.independent} = {v.at:g}"
                + (f" {self.time_unit}" if self.time_unit else "")
            )
        lines += [f"  overload: {o}" for o in self.overloads]
        lines += [f"  note: {n}" for n in self.notes]
        verdict = "PASSED" if self.passed else "FAILED"
        lines.append(f"{verdict}: worst {self.worst_pct_fs:.3g}% FS, tolerance {self.tolerance_pct:g}% FS")
        return "\n".join(lines)


def board_problem(board: Board, params: dict[str, float] | None = None):
    """The problem a board implements, with the params the two share set from the board."""
    from ..problem import load_problem

    if not board.problem:
        raise BoardError("the board declares no `problem`: nothing to check it against", Location(board.path))
    loc = board.header_location("problem")
    path = resolve_beside(board.path or "<board>", board.problem, loc)
    problem = load_problem(path)
    values = resolve_params(board, params)
    shared = {k: v for k, v in values.items() if k in problem.params}
    return (problem.with_params(**shared) if shared else problem), path


def check_board(
    board: Board,
    profile: str | None = None,
    params: dict[str, float] | None = None,
    tolerance_pct: float = DEFAULT_TOLERANCE_PCT,
    samples: int = 2001,
    **solver,
) -> CheckReport:
    """Run ``board`` and its problem's exact solution side by side (see module doc)."""
    from ..problem import solve_exact

    problem, path = board_problem(board, params)
    result = board.run(profile=profile, params=params, samples=samples, **solver)
    ind = problem.independent
    tp = result.problem_t
    span = max(abs(ind.stop - ind.start), 1e-300)
    if tp[0] < ind.start - 1e-9 * span or tp[-1] > ind.stop + 1e-9 * span:
        raise BoardError(
            f"the board's run covers {ind.name} = {tp[0]:g} to {tp[-1]:g} {ind.unit}, outside the problem's "
            f"range {ind.start:g} to {ind.stop:g}: check the board's `time` and `operate`",
            board.header_location("time"),
        )
    tp = np.clip(tp, ind.start, ind.stop)
    exact = solve_exact(problem, t_eval=tp)
    variables: dict[str, VariableCheck] = {}
    notes: list[str] = []
    machine = result.problem_traces()
    for ch in board.channels:
        name = ch.variable
        if name == ind.name:
            reference = tp
        elif name in exact.traces:
            reference = exact.traces[name]
        else:
            notes.append(f"channel {ch.name!r} shows {name!r}, which the problem does not define: not compared")
            continue
        err = np.abs(machine[ch.name] - reference)
        i = int(np.argmax(err))
        fs = abs(ch.scale)
        variables[name] = VariableCheck(ch.name, name, ch.unit, fs, float(err[i]), float(err[i] / fs * 100.0), float(tp[i]))
    if not variables:
        raise BoardError("no channel of the board shows a variable of its problem: nothing to compare", Location(board.path))
    if result.overloads:
        notes.append("the run overloaded: the comparison holds only where the amplifiers stayed in range")
    return CheckReport(
        board=board.path,
        problem=str(Path(path).name),
        profile=result.profile,
        tolerance_pct=tolerance_pct,
        variables=variables,
        overloads=list(result.overloads),
        notes=notes,
        independent=ind.name,
        time_unit=ind.unit,
    )
