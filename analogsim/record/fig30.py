"""``reproduce fig30``: the system function on the time-varying set-ups, from
2 km to 20 km, beside the frozen system function -- the report's Figure 30
(and the style of its Figures 27-29).

Both boards (Figure 25, ω = 0.1 rad/km; Figure 26, ω = 0.01 rad/km) run their
18 s of operate time, 2 km to 20 km, from two starts:

* ``frozen``: the report's Figure 30 start, ``H(2 km) = H_f(2 km)`` with zero
  derivatives;
* ``zero``: the input switched on at 2 km with zero state, ``H = 0``,
  ``Hr' = b1(2 km)``, ``Hi' = 0``, for which ``H`` is exactly the transform (5)
  of the weighting function.

Each run is compared with the exact digital solution of (28)-(29) from the same
start (:func:`analogsim.analysis.sysfun.solve_system_function`), channel by
channel, in % of the channel's full scale.

At ω = 0.1 the frozen start has ``Hi(2 km) = -0.202``, i.e. -1.01 machine
units: beyond the one machine unit a pot from the reference can set.  The
board is not rescaled (it is the report's); the IC is clamped to the reachable
-1 machine unit (``Hi0 = -0.2``) and the exact solution is started from the
same clamped state, and the row and the notes say so.
"""

from __future__ import annotations

import numpy as np

from ..analysis.sysfun import frozen_system_function, solve_system_function
from . import Reproduction
from .sysfun_boards import BOARD_FILES, HM, beyond_full_scale, channel_scale, clamp_ics, load_sysfun_board, overload_dicts
from .wind_model import WindModel

NAME = "fig30"
TITLE = "Figure 30: time-varying system function on the Figure 25/26 boards, 2 to 20 km, vs the exact solution and H_f"

#: Pass mark per channel: 0.1% of full scale.
TOLERANCE_PCT_FS = 0.1
#: Samples of each 18 s run (one every 0.01 km).
SAMPLES = 1801
#: Start and end of the runs, km.
H0, H1 = 2.0, 20.0

#: channel -> field of SystemFunctionSolution
_CHANNELS = {"Hr": "Hr", "Hi": "Hi", "dHr": "dHr", "dHi": "dHi"}


def starting_state(model, omega: float, start: str) -> dict[str, float]:
    """The wanted ICs (problem units) of a start: ``frozen`` or ``zero``."""
    if start == "frozen":
        hf = frozen_system_function(model, H0, omega)
        return {"Hr0": hf.real, "Hi0": hf.imag, "dHr0": 0.0, "dHi0": 0.0}
    if start == "zero":
        return {"Hr0": 0.0, "Hi0": 0.0, "dHr0": float(model.b1(H0)), "dHi0": 0.0}
    raise ValueError(f"start must be 'frozen' or 'zero', got {start!r}")


def run_start(model, omega: float, start: str, profile: str = "ideal", samples: int = SAMPLES) -> dict:
    """One time-varying run and its exact reference; returns the row and the traces."""
    board = load_sysfun_board(omega)
    wanted = starting_state(model, omega, start)
    ics, clamp_notes = clamp_ics(board, wanted)
    result = board.run(profile=profile, params=ics, samples=samples)
    overloads = beyond_full_scale(result.overloads)
    h = np.clip(result.problem_t, H0, H1)
    init = (ics["Hr0"], ics["Hi0"], ics["dHr0"], ics["dHi0"])
    exact = solve_system_function(model, omega, H0, H1, init=init, h_eval=h)
    machine = result.problem_traces()
    errors = {}
    for ch, key in _CHANNELS.items():
        fs = abs(channel_scale(board, ch))
        errors[ch] = float(np.max(np.abs(machine[ch] - getattr(exact, key))) / fs * 100.0)
    H = machine["Hr"] + 1j * machine["Hi"]
    frozen = frozen_system_function(model, h, omega)
    departure = np.abs(H - frozen) / HM * 100.0
    note = "; ".join(clamp_notes)
    if clamp_notes:
        note += "; the exact solution starts from the same clamped state"
    row = {
        "omega": omega,
        "start": start,
        "Hr0": ics["Hr0"],
        "Hi0": ics["Hi0"],
        "dHr0": ics["dHr0"],
        "dHi0": ics["dHi0"],
        "ic_clamped": bool(clamp_notes),
        "max_error_pct_fs": max(errors.values()),
        **{f"error_{ch}_pct_fs": errors[ch] for ch in _CHANNELS},
        "passed": max(errors.values()) <= TOLERANCE_PCT_FS,
        "final_Hr": float(machine["Hr"][-1]),
        "final_Hi": float(machine["Hi"][-1]),
        "max_departure_from_frozen_pct_hm": float(departure.max()),
        "departure_at_km": float(h[int(np.argmax(departure))]),
        "overload": bool(overloads),
        "overloads": overload_dicts(overloads),
        "note": note,
    }
    traces = {"h": h, "H": H, "exact": exact.H, "frozen": frozen, "wanted": wanted, "ics": ics}
    return {"row": row, "traces": traces, "result": result}


def reproduce(plot_dir=None, profile: str = "ideal") -> Reproduction:
    model = WindModel.interim()
    rows, runs = [], {}
    for omega in BOARD_FILES:
        for start in ("frozen", "zero"):
            run = run_start(model, omega, start, profile=profile)
            rows.append(run["row"])
            runs[(omega, start)] = run["traces"]
    notes = [
        f"boards: {BOARD_FILES[0.1]} (omega = 0.1 rad/km), {BOARD_FILES[0.01]} (omega = 0.01 rad/km), each run for its "
        f"operate time of 18 s, 2 km to 20 km at 1 km per machine second; profile {profile}",
        "start frozen: H(2 km) = H_f(2 km) from (30), zero derivatives (the report's Figure 30); start zero: H = 0, "
        "Hr' = b1(2 km), Hi' = 0 (the input switched on at 2 km)",
        "errors: the largest |emulator - exact| over the run, in % of each channel's full scale "
        f"(Hr, Hi 0.2; Hr', Hi' 0.05 per km); exact = the digital solution of (28)-(29) from the same start; "
        f"pass mark {TOLERANCE_PCT_FS:g}%",
        "max_departure_from_frozen_pct_hm: how far the time-varying H strays from the frozen H_f(h) of the same altitude, "
        "in % of Hm",
    ]
    for r in rows:
        if r["ic_clamped"]:
            wanted = runs[(r["omega"], r["start"])]["wanted"]
            notes.append(
                f"omega = {r['omega']:g}, {r['start']} start: the wanted IC Hi(2 km) = {wanted['Hi0']:.5g} "
                f"({wanted['Hi0'] / HM:+.4f} machine units) cannot be set from the reference through a pot; the board is "
                f"not rescaled: ran instead with the IC clamped to one machine unit (Hi0 = {r['Hi0']:+g}) and compared "
                "with the exact solution from that same clamped start"
            )
        if r["overload"]:
            names = ", ".join(f"{o['element']} (from t = {o['time_s']:.3g} s, peak {o['peak']:+.4f})" for o in r["overloads"])
            notes.append(f"omega = {r['omega']:g}, {r['start']} start: overload of {names}")
    rep = Reproduction(NAME, TITLE, rows, notes)
    if plot_dir is not None:
        from .figures import fig30_figures

        rep.plots += [str(p) for p in fig30_figures(runs, plot_dir)]
    return rep
