"""The error budget: a board on the real machine against the exact solution
of its problem, and what each imperfection contributes.

The board is checked (:func:`analogsim.verify.compare.check_board`) with every
imperfection of the profile on, then with all of them off (what is left is
the scaling and the solver), then once per imperfection with only that one
on.  Each contribution is the worst error over the board's variables, in
percent of full scale; imperfections do not simply add (a leak and a gain
error can partly cancel), so the total is measured, not summed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .compare import DEFAULT_TOLERANCE_PCT, CheckReport, check_board
from ..netlist.ir import Board
from ..machine.effects import EFFECTS, NonIdeal
from ..machine.profiles import Profile, get_profile

__all__ = ["ErrorBudget", "error_budget", "resolve_profile"]


def resolve_profile(board: Board, profile: str | Profile | None) -> Profile:
    """The profile object meant by a name, an object, or the board's own."""
    if isinstance(profile, Profile):
        return profile
    return get_profile(profile or board.profile, board.header_location("profile") if profile is None else None)


@dataclass
class ErrorBudget:
    """The check with every imperfection on, with all off, and with each alone."""

    report: CheckReport  # every imperfection of the profile on
    nonideal: NonIdeal
    all_off_pct_fs: float  # the same board with every imperfection off
    breakdown: dict[str, float] = field(default_factory=dict)  # imperfection alone -> worst % FS
    variables: dict[str, dict[str, float]] = field(default_factory=dict)  # imperfection -> variable -> % FS

    @property
    def passed(self) -> bool:
        return self.report.passed

    def to_dict(self) -> dict:
        return {
            **self.report.to_dict(),
            "nonideal": self.nonideal.describe(),
            "all_off_pct_fs": self.all_off_pct_fs,
            "breakdown": dict(self.breakdown),
            "breakdown_variables": {k: dict(v) for k, v in self.variables.items()},
        }

    def to_text(self) -> str:
        lines = [self.report.to_text()]
        if not self.breakdown:
            lines.append("error budget: the profile has no imperfection switched on")
            return "\n".join(lines)
        lines.append("error budget (each non-ideality alone, worst variable, % of full scale):")
        width = max(len(n) for n in [*self.breakdown, "every one off"])
        lines.append(f"  {'every one off':<{width}}  {self.all_off_pct_fs:10.4g}   (scaling and solver)")
        for name, pct in self.breakdown.items():
            lines.append(f"  {name:<{width}}  {pct:10.4g}   {EFFECTS[name].describe(self.nonideal)}")
        lines.append(f"  {'all together':<{width}}  {self.report.worst_pct_fs:10.4g}")
        return "\n".join(lines)


def error_budget(
    board: Board,
    profile: str | Profile | None = None,
    params: dict[str, float] | None = None,
    tolerance_pct: float = DEFAULT_TOLERANCE_PCT,
    samples: int = 2001,
    **solver,
) -> ErrorBudget:
    """Check ``board`` on ``profile`` and break its error down by imperfection
    (see the module doc).  A profile without imperfections gives an empty breakdown."""
    prof = resolve_profile(board, profile)
    ni = prof.nonideal or NonIdeal()
    report = check_board(board, profile=prof, params=params, tolerance_pct=tolerance_pct, samples=samples, **solver)
    active = ni.active()
    if not active:
        return ErrorBudget(report, ni, report.worst_pct_fs)
    off = check_board(board, profile=prof.with_(nonideal=ni.off()), params=params, tolerance_pct=tolerance_pct, samples=samples, **solver)
    budget = ErrorBudget(report, ni, off.worst_pct_fs)
    for name in active:
        alone = check_board(
            board, profile=prof.with_(nonideal=ni.only(name)), params=params, tolerance_pct=tolerance_pct, samples=samples, **solver
        )
        budget.breakdown[name] = alone.worst_pct_fs
        budget.variables[name] = {v: c.error_pct_fs for v, c in alone.variables.items()}
    return budget
