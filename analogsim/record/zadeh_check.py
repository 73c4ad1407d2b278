"""``reproduce zadeh-check``: Zadeh's system function two ways.

By definition (5) the system function is the Fourier transform of the
weighting function, ``H(jω, h1) = ∫ g(h1, τ) e^{-jω(h1-τ)} dτ``; with the
input switched on at ``h0`` and the filter at rest it is also the solution
of (28)-(29) from the zero state ``H(h0) = 0``, ``Hr'(h0) = b1(h0)``,
``Hi'(h0) = 0`` (docs/system-functions.md, the start).  The two routes share nothing but the
coefficients:

* **transform of g**: one run of the adjoint board per ``h1`` with a
  transform circuit added (:func:`analogsim.scaling.adjoint_board.with_transform`):
  since ``h1 - τ`` is the machine time (times the time scale), a quadrature
  oscillator gives ``cos ω(h1-τ)`` and ``sin ω(h1-τ)``, and two multipliers
  and two integrators accumulate ``Hr`` and ``Hi`` while the adjoint runs;
* **(28)-(29)**: the exact digital zero-state solution
  (:func:`analogsim.analysis.sysfun.solve_system_function`, ``init="zero"``),
  and beside it the emulated one: the Figure 25/26 boards of the system
  function, whose default start is the zero state, run from 2 km.

The pass mark is 0.1% of the largest ``|H|`` over the altitudes, per frequency.
"""

from __future__ import annotations

import numpy as np

from ..analysis.maxima import MARGIN, nice_ceiling
from ..analysis.sysfun import solve_system_function
from ..netlist import load_board
from ..io.resources import patchboards_dir
from ..scaling.adjoint_board import with_transform
from . import Reproduction
from .sysfun_boards import BOARD_FILES, load_sysfun_board
from .wind_filter import ADJOINT_BOARD, H0
from .wind_variance import GRID
from .wind_model import WindModel

NAME = "zadeh-check"
TITLE = "Zadeh cross-check: the transform (5) of the weighting function vs the zero-state solution of (28)-(29)"

#: Frequencies, rad/km (those of the report's set-ups).
OMEGAS = tuple(BOARD_FILES)
#: Pass mark: % of the largest |H| over the altitudes of one frequency.
TOLERANCE_PCT = 0.1


def transform_run(board, omega: float, h1: float, full_scale: float, profile: str = "ideal") -> tuple[complex, list]:
    """H(jω, h1) from one adjoint run with the transform circuit; (H, overloads)."""
    result = with_transform(board, omega, full_scale).run(params={"h1": float(h1)}, profile=profile)
    tr = result.problem_traces()
    return complex(tr["Hr"][-1], tr["Hi"][-1]), list(result.overloads)


def system_function_board_run(omega: float, h1_values, profile: str = "ideal") -> tuple[np.ndarray, list]:
    """The Figure 25/26 board of ``omega`` from its (zero-state) default start up to max(h1): H at each h1."""
    board = load_sysfun_board(omega)
    top = max(h1_values)
    result = board.run(until=(top - board.time.start) / board.time.per_second, profile=profile,
                       samples=int(round((top - board.time.start) * 100)) + 1)
    tr = result.problem_traces()
    h = result.problem_t
    H = np.interp(h1_values, h, tr["Hr"]) + 1j * np.interp(h1_values, h, tr["Hi"])
    return H, list(result.overloads)


def reproduce(plot_dir=None, profile: str = "ideal", h1=GRID, omegas=OMEGAS) -> Reproduction:
    h1_values = [float(h) for h in h1]
    model = WindModel.interim()
    adjoint = load_board(patchboards_dir() / ADJOINT_BOARD)
    rows, notes, overloads = [], [], []
    for omega in omegas:
        exact = solve_system_function(model, omega, H0, max(h1_values), init="zero", h_eval=h1_values).H
        largest = float(np.max(np.abs(exact)))
        full_scale = nice_ceiling(MARGIN * max(np.max(np.abs(exact.real)), np.max(np.abs(exact.imag))))
        fig, fig_over = system_function_board_run(omega, h1_values, profile)
        overloads += [(f"Figure board, omega = {omega:g}", o) for o in fig_over]
        for h, z, zf in zip(h1_values, exact, fig):
            H, over = transform_run(adjoint, omega, h, full_scale, profile)
            overloads += [(f"adjoint, omega = {omega:g}, h1 = {h:g}", o) for o in over]
            rows.append({
                "omega": float(omega),
                "h1_km": h,
                "Hr_adjoint": H.real,
                "Hi_adjoint": H.imag,
                "Hr_zadeh": float(z.real),
                "Hi_zadeh": float(z.imag),
                "Hr_board": float(zf.real),
                "Hi_board": float(zf.imag),
                "difference_pct_of_max": abs(H - z) / largest * 100.0,
                "board_difference_pct_of_max": abs(H - zf) / largest * 100.0,
                "passed": abs(H - z) / largest * 100.0 <= TOLERANCE_PCT,
            })
        notes.append(
            f"omega = {omega:g} rad/km: largest |H| = {largest:.5g} over h1 = {min(h1_values):g} to {max(h1_values):g} km; "
            f"the transform integrators are scaled to {full_scale:g} (margin {MARGIN:g} on the digital solution)"
        )
    notes += [
        f"adjoint: {ADJOINT_BOARD} plus a quadrature oscillator (amplitude 0.5 machine units, omega rad per machine "
        "second at 1 km per second), two multipliers and two integrators; one run per h1 (`--set h1=...`)",
        f"zadeh: the exact digital solution of (28)-(29) from the zero state at {H0:g} km; board: "
        f"{BOARD_FILES[0.1]} and {BOARD_FILES[0.01]} from their default (zero-state) start, one run to the top altitude",
        f"difference_pct_of_max: |H(adjoint) - H(zadeh)| in % of the largest |H| of that frequency; pass mark "
        f"{TOLERANCE_PCT:g}%",
    ]
    notes += [f"{where}: {o}" for where, o in overloads]
    worst = max(r["difference_pct_of_max"] for r in rows)
    summary = {"max_difference_pct_of_max": worst, "passed": bool(worst <= TOLERANCE_PCT and not overloads)}
    rep = Reproduction(NAME, TITLE, rows, notes, extra={"summary": summary})
    if plot_dir is not None:
        from .variance_figures import zadeh_figure

        rep.plots += [str(p) for p in zadeh_figure(rows, plot_dir)]
    return rep
