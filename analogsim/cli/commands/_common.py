"""Helpers shared by the commands."""

from __future__ import annotations

from ...deadline import DEFAULT_SECONDS
import math

from ...errors import AnalogsimError


#: The range of ``--time-scale``, problem units per machine second.
TIME_SCALE = (1e-9, 1e9)


def time_scale_option(value):
    """``--time-scale``, in :data:`TIME_SCALE` (None: chosen by the scaler)."""
    return number_option(value, "--time-scale", f"problem units per machine second, {TIME_SCALE[0]:g} to {TIME_SCALE[1]:g}",
                         *TIME_SCALE)


def load_any(path: str):
    """A board from a file: a ``.board``, a DDA program or a LUCIDAC configuration
    (by extension, else by content; see analogsim.io.formats)."""
    from ...io.formats import read_board

    return read_board(path)


def add_timeout(p) -> None:
    """``--timeout``: the command's wall-clock budget (analogsim.deadline; every command has one)."""
    p.add_argument(
        "--timeout",
        type=float,
        metavar="SECONDS",
        help=f"wall-time limit of the whole command (default {DEFAULT_SECONDS:g} s; 0: none)",
    )


def budgets_epilog() -> str:
    """The budgets of a run on every profile, for a command's ``--help``."""
    from ...runtime.guard import profile_budgets

    return "budgets, by profile (docs/reliability.md):\n" + "\n".join(f"  {line}" for line in profile_budgets())
def number_option(value, option: str, what: str, low: float | None = None, high: float | None = None, above: bool = False):
    """``value`` as given to ``option`` (None: not given); one error naming the option unless it
    is a finite number within ``[low, high]`` (``above``: strictly above ``low``).  ``what``
    says what is expected ("a positive number of machine seconds up to 1e+09")."""
    if value is None:
        return None
    number = float(value)
    ok = math.isfinite(number)
    if ok and low is not None:
        ok = number > low if above else number >= low
    if ok and high is not None:
        ok = number <= high
    if not ok:
        raise AnalogsimError(f"{option} {value!r}: expected {what}")
    return number


def count_option(value, option: str, what: str, low: int, high: int):
    """``value`` as given to ``option`` (None: not given); one error naming the option unless it
    is a whole number from ``low`` to ``high``."""
    if value is None:
        return None
    if not low <= value <= high:
        raise AnalogsimError(f"{option} {value!r}: expected {what}, {low} to {high}")
    return int(value)
