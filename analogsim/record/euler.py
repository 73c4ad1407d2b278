"""``reproduce euler``: the system function of the Euler equation
``Y' + Y/(a + t) = X`` (the launch-vehicle report, section IV.5) on the emulated
machine, beside its closed form (24),

    H(jω, t) = 1/(jω) - 1/((a + t)(jω)²) = 1/((a + t) ω²) - j/ω,   a = 1.

Two kinds of set-up are run:

* for each ω in {0.1, 1, 10} rad/s, the board ``analogsim sysfun`` builds from
  ``patchboards/euler_equation.problem`` (equation (26) split into real and
  imaginary parts, scaled for that ω; ``1/(a + t)`` from a function generator),
  started on (24) at t = 0;
* at ω = 1 rad/s, the hand-wired ``patchboards/euler_system_function.board``,
  which forms ``1/(a + t)`` as the solution of ``q' = -q²``.

Each row is one (board, ω, t) with the emulated ``H`` beside (24); the pass mark
is 0.5% of ``|H|``.  The hand-wired board is also started off the closed form
-- at rest (the input switched on at t = 0) and on the frozen value
``1/(jω + 1/a)`` -- to show that the error then decays only like
``1/(a + t)``: ``(a + t)·|H - H_(24)|`` stays at ``a·|H(0) - H_(24)(0)|``.
"""

from __future__ import annotations

import numpy as np

from ..netlist import load_board
from ..problem import load_problem
from ..io.resources import patchboards_dir
from ..scaling.sysfun import system_function_board
from . import Reproduction
from .euler_model import euler_system_function
from .zadeh_runs import run_traces, values_at

NAME = "euler"
TITLE = "Euler equation Y' + Y/(a + t) = X: emulated system function H(j omega, t) beside the closed form (24), a = 1"

#: Frequencies (rad/s) and times (s) of the table.
OMEGAS = (0.1, 1.0, 10.0)
TIMES = (0.0, 1.0, 2.0, 5.0, 10.0)
#: Pass mark: the emulated H within this percentage of |H| of (24).
TOLERANCE_PCT = 0.5
#: The source problem and the hand-wired board, in patchboards/.
SOURCE = "euler_equation.problem"
BOARD = "euler_system_function.board"
#: The hand-wired board's frequency.
BOARD_OMEGA = 1.0
#: Samples of each run (10 s: one every 0.01 s).
SAMPLES = 1001
#: Frequencies of the pictures (Figures 19 and 20) and times of the surface.
PLOT_OMEGAS = tuple(float(w) for w in np.geomspace(0.1, 10.0, 9))
SURFACE_TIMES = tuple(float(t) for t in np.linspace(0.0, 10.0, 41))


def source_problem():
    return load_problem(patchboards_dir() / SOURCE)


def closed_form(omega, t, a: float):
    return euler_system_function(omega, t, a)


def sysfun_setup(omega: float, source=None):
    """The ``sysfun`` set-up at ``omega``, started on (24) at t = 0."""
    source = source or source_problem()
    start = closed_form(omega, 0.0, source.params["a"])
    return system_function_board(source, omega, input="X", init={"Hr": start.real, "Hi": start.imag})


def _rows(board: str, omega: float, run, a: float) -> list[dict]:
    H = values_at(run.t, run.H, TIMES)
    rows = []
    for t, h in zip(TIMES, H):
        ref = closed_form(omega, t, a)
        err = abs(h - ref) / abs(ref) * 100.0
        rows.append({
            "board": board,
            "omega": omega,
            "t": t,
            "emulator_re": float(h.real),
            "emulator_im": float(h.imag),
            "closed_re": float(ref.real),
            "closed_im": float(ref.imag),
            "abs_H": float(abs(ref)),
            "error_pct_abs_h": float(err),
            "passed": bool(err <= TOLERANCE_PCT),
        })
    return rows


def off_closed_form(board, a: float, omega: float = BOARD_OMEGA, profile: str = "ideal") -> dict:
    """The hand-wired board started at rest and on the frozen value: error against (24)."""
    starts = {"at rest": 0j, "frozen": 1.0 / (1j * omega + 1.0 / a)}
    out = {}
    for label, h0 in starts.items():
        params = {"omega": omega, "Hr0": h0.real, "Hi0": h0.imag}
        run = run_traces(board, samples=SAMPLES, profile=profile, params=params)
        err = np.abs(run.H - closed_form(omega, run.t, a))
        predicted = a * abs(h0 - closed_form(omega, 0.0, a))
        out[label] = {"t": run.t, "error": err, "predicted": float(predicted), "run": run}
    return out


def reproduce(plot_dir=None, profile: str = "ideal") -> Reproduction:
    source = source_problem()
    a = float(source.params["a"])
    rows, notes, runs, setups = [], [], {}, {}
    for omega in OMEGAS:
        setup = sysfun_setup(omega, source)
        run = run_traces(setup.scaled.board, samples=SAMPLES, profile=profile)
        setups[omega], runs[omega] = setup, run
        rows += _rows(f"sysfun {SOURCE}", omega, run, a)
    board = load_board(patchboards_dir() / BOARD)
    hand = run_traces(board, samples=SAMPLES, profile=profile, params={"omega": BOARD_OMEGA})
    rows += _rows(BOARD, BOARD_OMEGA, hand, a)

    worst = max(r["error_pct_abs_h"] for r in rows)
    for omega, setup in setups.items():
        m = setup.maxima
        notes.append(
            f"omega = {omega:g} rad/s: `analogsim sysfun {SOURCE} --omega {omega:g} --input X --init Hr=1/(a*omega**2) "
            f"--init Hi=-1/omega`; Hr, Hi full scale {m[0]:g}, time scale {setup.scaled.time_scale:g} s per machine "
            f"second; 1/(a + t) from a function generator ({len(setup.sfp.wrapped)} coefficient sampled at 401 points)"
        )
    notes.append(
        f"{BOARD}: hand-wired at omega = {BOARD_OMEGA:g} rad/s, Hr, Hi full scale 2; 1/(a + t) is q, the solution of "
        "q' = -q^2, q(0) = 1/a (an integrator fed by a multiplier squaring its output)"
    )
    notes.append(f"error_pct_abs_h = |emulator - (24)| / |(24)| in %; pass mark {TOLERANCE_PCT:g}%; worst {worst:.3g}%")

    decay = off_closed_form(board, a, profile=profile)
    extra_rows = []
    for label, d in decay.items():
        err = values_at(d["t"], d["error"], TIMES)
        scaled = err * (a + np.array(TIMES))
        spread = float(np.max(np.abs(d["error"] * (a + d["t"]) - d["predicted"])) / d["predicted"] * 100.0)
        for t, e, s in zip(TIMES, err, scaled):
            extra_rows.append({"start": label, "t": t, "error_abs": float(e), "error_times_a_plus_t": float(s),
                               "predicted": d["predicted"]})
        notes.append(
            f"started {label} (H(0) = {complex(d['run'].H[0]):.4g}) on {BOARD}: |H - (24)| falls from "
            f"{err[0]:.4g} to {err[-1]:.4g} between t = 0 and 10 s, while (a + t)|H - (24)| stays at "
            f"{d['predicted']:.6g} = a|H(0) - H_(24)(0)| to {spread:.2g}%: the error decays only like 1/(a + t)"
        )
    for omega, run in [*runs.items(), (f"{BOARD_OMEGA:g} ({BOARD})", hand)]:
        for o in run.overloads:
            notes.append(f"omega = {omega}: overload {o}")
        for o in run.at_full_scale:
            notes.append(f"omega = {omega}: {o.element} (net {o.net!r}) reached one machine unit at t = {o.time:.6g} s "
                         "to rounding (the end of its range), not beyond it")
    extra = {
        "tolerance_pct_abs_h": TOLERANCE_PCT,
        "worst_error_pct_abs_h": worst,
        "passed": all(r["passed"] for r in rows),
        "off_closed_form": extra_rows,
    }
    rep = Reproduction(NAME, TITLE, rows, notes, extra)
    if plot_dir is not None:
        rep.plots += [str(p) for p in _pictures(plot_dir, source, runs, decay, a, profile)]
    return rep


def _pictures(plot_dir, source, runs: dict, decay: dict, a: float, profile: str) -> list:
    from pathlib import Path

    from ..draw.sysfun import bode_family, start_error_decay, system_function_surface

    folder = Path(plot_dir)
    grid = {}
    for omega in PLOT_OMEGAS:
        match = next((r for w, r in runs.items() if np.isclose(w, omega, rtol=1e-12)), None)
        if match is None:
            match = run_traces(sysfun_setup(omega, source).scaled.board, samples=SAMPLES, profile=profile)
        grid[omega] = match
    closed = lambda w, t: closed_form(w, t, a)  # noqa: E731
    emulated = {t: [values_at(r.t, r.H, [t])[0] for r in grid.values()] for t in TIMES}
    paths = [bode_family(PLOT_OMEGAS, emulated, closed, folder / "fig19_euler_bode.png",
                         title="Figure 19: Euler equation system function, a = 1 (emulator o, closed form (24) -)")]
    surface = np.array([values_at(r.t, r.H, SURFACE_TIMES) for r in grid.values()])
    paths.append(system_function_surface(PLOT_OMEGAS, SURFACE_TIMES, surface, closed, folder / "fig20_euler_surface.png",
                                         title="Figure 20: Euler equation system function over omega and t, a = 1"))
    label_t = next(iter(decay.values()))["t"]
    paths.append(start_error_decay(label_t, {k: v["error"] for k, v in decay.items()}, a,
                                   {k: v["predicted"] for k, v in decay.items()}, folder / "euler_off_closed_form.png",
                                   traces={k: v["run"].H for k, v in decay.items()},
                                   closed=closed_form(BOARD_OMEGA, label_t, a),
                                   title=f"{BOARD} at omega = {BOARD_OMEGA:g} started off (24): error ~ 1/(a + t)"))
    return paths
