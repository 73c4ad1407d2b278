"""``reproduce wind-sysfun``: the wind model's system function from boards that
``analogsim sysfun`` builds out of the shaping filter itself
(``patchboards/wind_shaping_filter.problem``), against altitude, the
time-varying beside the frozen.

For ω = 0.1 and 0.01 rad/km the generated board runs from 2 km to 20 km with
the input switched on at 2 km (zero state), so that ``H`` is the transform (5)
of the weighting function.  Each row (ω, altitude) prints the emulated ``H``,
its magnitude and phase, the frozen system function (30) of the same altitude,
and ``H`` from the weighting function by the adjoint (an independent digital
route).  The notes give the board's check against the exact solution of its
(26)-problem and its agreement with the hand-wired Figure 25/26 boards, run
from the same start.
"""

from __future__ import annotations

import numpy as np

from ..analysis.zadeh import frozen_system_function, system_function_from_weighting
from ..netlist import load_board
from ..problem import load_problem, solve_exact
from ..io.resources import patchboards_dir
from ..scaling.sysfun import system_function_board
from . import Reproduction
from .zadeh_runs import run_traces, values_at

NAME = "wind-sysfun"
TITLE = "Wind model system function from `sysfun` boards: |H| and phase against altitude, time-varying beside frozen"

SOURCE = "wind_shaping_filter.problem"
OMEGAS = (0.1, 0.01)
ALTITUDES = (2.0, 3.0, 4.0, 5.0, 7.0, 9.0, 12.0, 16.0, 20.0)
#: The hand-wired boards of the same frequencies (Figures 25 and 26).
HAND_WIRED = {0.1: "fig25_system_function_w0p1.board", 0.01: "fig26_system_function_w0p01.board"}
#: Their channels, by the generated board's channel names.
CHANNEL_PAIRS = (("Hr", "Hr"), ("Hi", "Hi"), ("Hr_d1", "dHr"), ("Hi_d1", "dHi"))
#: Pass mark: 0.1% of full scale.
TOLERANCE_PCT_FS = 0.1
#: Samples of each 18 km run (one every 0.01 km).
SAMPLES = 1801


def source_problem():
    return load_problem(patchboards_dir() / SOURCE)


def sysfun_setup(omega: float, source=None, **options):
    """The generated set-up at ``omega`` (zero-state start at 2 km, maxima estimated)."""
    return system_function_board(source or source_problem(), omega, **options)


def check_against_exact(setup, result) -> dict[str, float]:
    """Largest |board - exact (26)| per channel, % of the channel's full scale."""
    tp = np.clip(result.problem_t, *setup.sfp.system.span)
    exact = solve_exact(setup.problem, t_eval=tp)
    machine = result.problem_traces()
    out = {}
    for ch in setup.scaled.board.channels:
        if ch.variable in exact.traces:
            out[ch.name] = float(np.max(np.abs(machine[ch.name] - exact.traces[ch.variable])) / abs(ch.scale) * 100.0)
    return out


def compare_with_hand_wired(result, omega: float, profile: str | None = None, samples: int = SAMPLES) -> dict[str, float] | None:
    """Largest |generated - hand-wired| per channel pair, % of the hand-wired channel's
    full scale, both from their default (zero-state) start; None if the board is not there."""
    path = patchboards_dir() / HAND_WIRED[omega]
    if not path.exists():
        return None
    hand = load_board(path).run(samples=samples, profile=profile)
    ref_t, ref = hand.problem_t, hand.problem_traces()
    gen_t, gen = result.problem_t, result.problem_traces()
    out = {}
    for mine, theirs in CHANNEL_PAIRS:
        fs = abs(hand.scales[theirs])
        out[theirs] = float(np.max(np.abs(ref[theirs] - np.interp(ref_t, gen_t, gen[mine]))) / fs * 100.0)
    return out


def _rows(omega, start, system, run, fs, reference) -> list[dict]:
    H = values_at(run.t, run.H, ALTITUDES)
    frozen = frozen_system_function(system, np.array(ALTITUDES), omega)
    rows = []
    for h, e, f, r in zip(ALTITUDES, H, frozen, reference):
        rows.append({
            "omega": omega,
            "start": start,
            "altitude_km": h,
            "emulator_re": float(e.real),
            "emulator_im": float(e.imag),
            "abs_H": float(abs(e)),
            "phase_deg": float(np.degrees(np.angle(e))) if e != 0 else 0.0,
            "frozen_re": float(f.real),
            "frozen_im": float(f.imag),
            "frozen_abs": float(abs(f)),
            "frozen_phase_deg": float(np.degrees(np.angle(f))),
            "digital_re": float(r.real),
            "digital_im": float(r.imag),
            "error_pct_fs": float(abs(e - r) / fs * 100.0),
        })
    return rows


def reproduce(plot_dir=None, profile: str = "ideal") -> Reproduction:
    source = source_problem()
    rows, notes, curves, frozen_curves, points = [], [], {}, {}, {}
    for omega in OMEGAS:
        curves[omega] = {}
        for start in ("zero", "frozen"):
            setup = sysfun_setup(omega, source, start=start)
            system = setup.sfp.system
            run = run_traces(setup.scaled.board, "Hr", "Hi", samples=SAMPLES, profile=profile)
            fs = setup.maxima[0]
            if start == "zero":
                reference = system_function_from_weighting(system, np.array(ALTITUDES), omega)
                points[omega] = (np.array(ALTITUDES), reference)
            else:
                exact = solve_exact(setup.problem, t_eval=np.array(ALTITUDES))
                reference = exact.traces["Hr"] + 1j * exact.traces["Hi"]
            rows += _rows(omega, start, system, run, fs, reference)
            checked = check_against_exact(setup, run.result)
            worst = max(checked.values())
            command = f"analogsim sysfun {SOURCE} --omega {omega:g}" + (" --start frozen" if start == "frozen" else "")
            notes.append(
                f"omega = {omega:g} rad/km, {start} start: `{command}`: Hr, Hi full scale {fs:g}, "
                f"Hr', Hi' {setup.maxima[1]:g} per km, time scale {setup.scaled.time_scale:g} km per machine second; "
                f"against the exact solution of its (26)-problem: worst {worst:.3g}% FS "
                f"({'PASSED' if worst <= TOLERANCE_PCT_FS else 'FAILED'}, pass mark {TOLERANCE_PCT_FS:g}%)"
            )
            if start == "zero":
                hand = compare_with_hand_wired(run.result, omega, profile=profile)
                if hand is None:
                    notes.append(f"omega = {omega:g}: {HAND_WIRED[omega]} is not in {patchboards_dir()}: not compared")
                else:
                    text = ", ".join(f"{k} {v:.3g}%" for k, v in hand.items())
                    notes.append(f"omega = {omega:g}: against the hand-wired {HAND_WIRED[omega]} (zero-state start from "
                                 f"2 km): largest difference per channel, % of its full scale: {text}")
            for o in run.overloads:
                notes.append(f"omega = {omega:g}, {start} start: overload {o}")
            curves[omega][start] = (run.t, run.H)
        frozen_curves[omega] = system
    notes.append("digital: for the zero start H from the weighting function (5), by the adjoint; for the frozen start the "
                 "exact solution of (26) from the same start; error_pct_fs: |emulator - digital| in % of Hr, Hi full scale")
    notes.append("start zero: the input switched on at 2 km (H = 0, Hr' = b1(2 km)); start frozen: H(2 km) = H_f(2 km), "
                 "derivatives zero (the report's Figure 30).  The frozen system function follows each altitude's "
                 "coefficients at once; the time-varying H lags behind it by the filter's memory")
    rep = Reproduction(NAME, TITLE, rows, notes)
    if plot_dir is not None:
        from pathlib import Path

        from ..draw.sysfun import altitude_response

        h = curves[OMEGAS[0]]["zero"][0]
        tv = {w: {k: np.interp(h, t, H.real) + 1j * np.interp(h, t, H.imag) for k, (t, H) in c.items()}
              for w, c in curves.items()}
        path = altitude_response(
            h, tv, {w: frozen_system_function(sys_, h, w) for w, sys_ in frozen_curves.items()},
            Path(plot_dir) / "wind_sysfun_altitude.png", reference=points,
            title="Wind model: |H| and phase against altitude, time-varying (sysfun boards) beside frozen (30)",
        )
        rep.plots.append(str(path))
    return rep
