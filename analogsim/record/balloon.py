"""``reproduce balloon``: the balloon-borne platform on the emulated REAC.

The second source report ("Effect of wind gusts on the motion of a
balloon-borne observation platform", NASA CR-168947) solved its double
pendulum digitally; here the same equations are patched on the machine twice
(``docs/balloon.md``, section "On the emulated REAC"):

* the **coupled** boards wire ``M q'' + K q = P x''`` solved for ``q''`` with
  summers and pots (``patchboards/balloon_coupled*.board``);
* the **modal** boards wire the two uncoupled oscillators of the modal
  analysis and form ``q = U eta`` with summers and pots
  (``patchboards/balloon_modal*.board``).

Three results are reproduced beside the report and the digital solvers of
:mod:`analogsim.record.balloon_model`:

1. **Tables II-III**: each board released in each mode shape (theta1(0) = 1
   deg, theta2(0) = shape x 1 deg); the period from the zero crossings of
   theta1 over the whole run (linearly interpolated, a least-squares line
   through crossing time against crossing number), the mode shape as the
   least-squares ratio theta2/theta1 over the run;
2. **Appendix II**: the straight line ``x'' = c0 + c1 t`` against its closed
   form (:func:`~analogsim.record.balloon_model.appendix2_response`), error in % of
   each channel's full scale;
3. **gust response**: both flight segments of the synthetic record on both
   boards, peak |theta| beside the exact solver
   (:func:`~analogsim.record.balloon_model.exact_response`) and the report's
   trapezoidal convolution (:func:`~analogsim.record.balloon_model.trapezoid_response`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import RunError
from ..machine.profiles import get_profile
from ..netlist import load_board
from ..io.resources import patchboards_dir
from . import Reproduction
from .balloon_model import (
    GUST_SEGMENTS,
    appendix2_closed_form,
    appendix2_response,
    exact_response,
    load_gust_series,
    modal_analysis,
    report_tables,
    trapezoid_response,
)

__all__ = [
    "NAME",
    "TITLE",
    "BOARDS",
    "KINDS",
    "APPENDIX2_LINE",
    "FreeRun",
    "zero_crossings",
    "period_from_crossings",
    "least_squares_ratio",
    "load_balloon_board",
    "channel_scale",
    "free_oscillation",
    "appendix2_run",
    "gust_run",
    "reproduce",
]

NAME = "balloon"
TITLE = "Balloon-borne platform on the emulated REAC: Tables II-III, the Appendix II check, gust pendulation"

#: The two set-ups.
KINDS = ("coupled", "modal")
#: Board of each set-up and input: "line" (straight line / free modes), 1 and 2 (gust segments).
BOARDS = {
    "coupled": {"line": "balloon_coupled_ramp.board", 1: "balloon_coupled.board", 2: "balloon_coupled_seg2.board"},
    "modal": {"line": "balloon_modal_ramp.board", 1: "balloon_modal.board", 2: "balloon_modal_seg2.board"},
}
#: Appendix II's line: x'' = c0 + c1 t over 0-200 s (segment one's first 200 s), m/s², m/s³.
APPENDIX2_LINE = (-0.04, 0.0002, 200.0)
#: Free oscillations: released with theta1(0) = 1 deg, run for 200 s (19 slow periods, 97 fast ones).
FREE_THETA1_DEG = 1.0
FREE_SECONDS = 200.0
FREE_SAMPLES = 20001  # one every 0.01 s
#: Appendix II runs: one sample every 0.05 s.
LINE_SAMPLES = 4001
#: Gust runs: one sample every 0.05 s (every tenth is a sample of the record).
GUST_SAMPLES = 10001
#: Pass marks of the acceptance: periods within 0.3 % of the exact eigen-solution,
#: mode shapes within 1 %, the Appendix II line within 0.1 % of full scale.
PERIOD_TOL_PCT = 0.3
RATIO_TOL_PCT = 1.0
LINE_TOL_PCT_FS = 0.1


def load_balloon_board(kind: str, case):
    """The board of set-up ``kind`` (coupled, modal) for ``case`` ("line", 1, 2)."""
    try:
        name = BOARDS[kind][case]
    except KeyError:
        raise RunError(f"no balloon board for {kind!r}, {case!r}: kinds {', '.join(KINDS)}, cases line, 1, 2") from None
    return load_board(patchboards_dir() / name)


def channel_scale(board, name: str) -> float:
    """Problem units per machine unit of the board's channel ``name``."""
    for ch in board.channels:
        if ch.name == name:
            return float(ch.scale)
    raise RunError(f"board {board.path} has no channel {name!r}")


def _profile_for(board, profile: str) -> str:
    """``profile``, or ``ideal`` where the profile's function generators cannot
    hold a table of the board (the gust record: 2001 segments).

    On the REAC such a record came from a servo function table (a curve
    follower) run by the machine's time drive; a 500 s time base from an
    integrator would drift, and the record re-fitted to ten diode segments
    would not be the record.  The gust boards are patched for the ideal machine.
    """
    p = get_profile(profile)
    longest = max((len(tb.x) - 1 for tb in board.tables), default=0)
    if p.fgen_max_segments is not None and longest > p.fgen_max_segments:
        return "ideal"
    return profile


# --------------------------------------------------------------------------
# Measuring a free oscillation


def zero_crossings(t, y) -> np.ndarray:
    """Times where ``y`` changes sign, linearly interpolated between samples."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = np.concatenate([[True], np.diff(t) > 0])  # drop repeated sample times
    t, y = t[keep], y[keep]
    s = np.sign(y)
    i = np.nonzero(s[:-1] * s[1:] < 0)[0]
    times = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    on_zero = t[s == 0]  # a sample exactly at zero is a crossing of its own
    return np.sort(np.concatenate([times, on_zero]))


def period_from_crossings(crossings) -> float:
    """Period of an oscillation from its zero-crossing times: twice the slope of
    the least-squares line through crossing time against crossing number."""
    c = np.asarray(crossings, dtype=float)
    if c.size < 3:
        raise RunError(f"{c.size} zero crossings: too few to measure a period")
    n = np.arange(c.size)
    slope = np.polyfit(n, c, 1)[0]
    return float(2.0 * slope)


def least_squares_ratio(a, b) -> float:
    """The ``r`` that makes ``b ≈ r a`` in least squares: Σab / Σa²."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(np.dot(a, b) / np.dot(a, a))


@dataclass
class FreeRun:
    """One free oscillation released in a mode shape, as measured on a board."""

    kind: str
    mode: int  # 0 slow, 1 fast
    theta2_0: float  # deg
    period: float  # s
    ratio: float  # theta2/theta1
    crossings: int
    t: np.ndarray
    theta: np.ndarray  # (2, n) deg
    overloads: list
    profile: str


def free_oscillation(kind: str, mode: int, profile: str = "ideal", samples: int = FREE_SAMPLES) -> FreeRun:
    """Release board ``kind`` in mode ``mode`` (0, 1) and measure period and shape.

    The initial angles are theta1 = 1 deg and theta2 = the exact eigen-solution's
    shape times 1 deg; the straight-line input is switched off (c0 = c1 = 0).
    """
    shape = float(modal_analysis().shapes[1, mode])
    board = load_balloon_board(kind, "line")
    params = {"c0": 0.0, "c1": 0.0, "theta1_0": FREE_THETA1_DEG, "theta2_0": shape * FREE_THETA1_DEG, "T": FREE_SECONDS}
    result = board.run(profile=_profile_for(board, profile), params=params, samples=samples)
    traces = result.problem_traces()
    theta = np.vstack([traces["theta1"], traces["theta2"]])
    crossings = zero_crossings(result.t, theta[0])
    return FreeRun(
        kind=kind,
        mode=mode,
        theta2_0=shape * FREE_THETA1_DEG,
        period=period_from_crossings(crossings),
        ratio=least_squares_ratio(theta[0], theta[1]),
        crossings=int(crossings.size),
        t=result.t,
        theta=theta,
        overloads=list(result.overloads),
        profile=result.profile,
    )


# --------------------------------------------------------------------------
# Appendix II: the straight line


def appendix2_run(kind: str, profile: str = "ideal", samples: int = LINE_SAMPLES) -> dict:
    """Board ``kind`` driven by Appendix II's line, against the closed form.

    Returns the machine time ``t`` (= problem time), the emulated and
    closed-form angles (deg, shape (2, n)), each channel's error in % of its
    full scale and, on the modal board, the same for ``xi1`` (mode 1's share of
    theta1, ``U11 eta1``).
    """
    c0, c1, seconds = APPENDIX2_LINE
    board = load_balloon_board(kind, "line")
    result = board.run(profile=_profile_for(board, profile), params={"c0": c0, "c1": c1, "T": seconds}, samples=samples)
    traces = result.problem_traces()
    t = result.problem_t
    analysis = modal_analysis()
    closed = np.degrees(appendix2_response(analysis, c0, c1, t))
    theta = np.vstack([traces["theta1"], traces["theta2"]])
    errors, peaks, full_scale = {}, {}, {}
    for i, ch in enumerate(("theta1", "theta2")):
        fs = full_scale[ch] = abs(channel_scale(board, ch))
        errors[ch] = float(np.max(np.abs(theta[i] - closed[i])) / fs * 100.0)
        peaks[ch] = (float(np.max(np.abs(theta[i]))), float(np.max(np.abs(closed[i]))))
    out = {"t": t, "theta": theta, "closed": closed, "error_pct_fs": errors, "peaks": peaks, "full_scale": full_scale,
           "overloads": list(result.overloads), "profile": result.profile}
    if "xi1" in traces:
        eta1 = appendix2_closed_form(analysis.omega[0], analysis.modal_force[0], c0, c1, t)
        xi1 = np.degrees(analysis.U[0, 0] * eta1)
        fs = full_scale["xi1"] = abs(channel_scale(board, "xi1"))
        errors["xi1"] = float(np.max(np.abs(traces["xi1"] - xi1)) / fs * 100.0)
        peaks["xi1"] = (float(np.max(np.abs(traces["xi1"]))), float(np.max(np.abs(xi1))))
        out["xi1"], out["xi1_closed"] = traces["xi1"], xi1
    return out


# --------------------------------------------------------------------------
# The gust record


def gust_run(kind: str, segment: int, profile: str = "ideal", samples: int = GUST_SAMPLES, series=None) -> dict:
    """Board ``kind`` driven by flight segment ``segment`` of the gust record, from rest.

    Returns the problem time, the emulated angles (deg), the exact response at
    the same times, each angle's error in % of full scale, and the peaks at the
    record's own samples (0.5 s) for the emulator, the exact solver and the
    report's trapezoid rule, and on the whole run (every 0.05 s) for the
    emulator and the exact solver.
    """
    series = series or load_gust_series()
    t_rec, a_rec = series.part(segment)
    board = load_balloon_board(kind, segment)
    result = board.run(profile=_profile_for(board, profile), samples=samples)
    traces = result.problem_traces()
    t = np.clip(result.problem_t, t_rec[0], t_rec[-1])
    theta = np.vstack([traces["theta1"], traces["theta2"]])
    exact = np.degrees(exact_response(None, t_rec, a_rec, t_eval=t).q)
    at_samples = np.vstack([np.interp(t_rec, t, theta[i]) for i in range(2)])
    exact_samples = np.degrees(exact_response(None, t_rec, a_rec).q)
    trapezoid = np.degrees(trapezoid_response(None, t_rec, a_rec).q)
    errors = {}
    for i, ch in enumerate(("theta1", "theta2")):
        fs = abs(channel_scale(board, ch))
        errors[ch] = float(np.max(np.abs(theta[i] - exact[i])) / fs * 100.0)

    def peak(q):
        return [float(v) for v in np.max(np.abs(q), axis=1)]

    return {
        "t": t,
        "theta": theta,
        "exact": exact,
        "t_record": t_rec,
        "accel": a_rec,
        "trapezoid": trapezoid,
        "error_pct_fs": errors,
        "peaks_samples": {"emulator": peak(at_samples), "exact": peak(exact_samples), "trapezoid": peak(trapezoid)},
        "peaks_run": {"emulator": peak(theta), "exact": peak(exact)},
        "overloads": list(result.overloads),
        "profile": result.profile,
    }


# --------------------------------------------------------------------------
# The reproduction


def _row(section, quantity, unit, report=None, exact=None, trapezoid=None, coupled=None, modal=None,
         error_unit="", coupled_error=None, modal_error=None, passed=None) -> dict:
    return {
        "section": section,
        "quantity": quantity,
        "unit": unit,
        "report": report,
        "exact": exact,
        "trapezoid": trapezoid,
        "coupled": coupled,
        "modal": modal,
        "error_unit": error_unit,
        "coupled_error": coupled_error,
        "modal_error": modal_error,
        "passed": passed,
    }


def _pct(value, reference):
    return None if value is None else 100.0 * (value - reference) / reference


def reproduce(plot_dir=None, profile: str = "ideal") -> Reproduction:
    """Run both set-ups' boards: free modes, the Appendix II line and the gust record, beside the exact and the report."""
    analysis = modal_analysis()
    report = {r.name: r.value for r in report_tables()}
    free = {(kind, mode): free_oscillation(kind, mode, profile) for kind in KINDS for mode in (0, 1)}
    line = {kind: appendix2_run(kind, profile) for kind in KINDS}
    series = load_gust_series()
    gust = {(kind, seg.number): gust_run(kind, seg.number, profile, series=series) for kind in KINDS for seg in GUST_SEGMENTS}

    rows = [*_mode_rows(analysis, report, free), *_line_rows(line), *_gust_rows(gust)]
    rep = Reproduction(NAME, TITLE, rows, _notes(profile, free, line, gust), _extra(profile, analysis, report, free, line, gust, rows))
    if plot_dir is not None:
        from .balloon_figures import appendix2_figure, free_modes_figure, gust_figure

        rep.plots.append(str(free_modes_figure(free, plot_dir)))
        rep.plots.append(str(appendix2_figure(line, plot_dir)))
        for seg in GUST_SEGMENTS:
            rep.plots.append(str(gust_figure({k: gust[(k, seg.number)] for k in KINDS}, seg.number, plot_dir)))
    return rep


def _mode_rows(analysis, report: dict, free: dict) -> list[dict]:
    """Tables II-III: periods, frequencies and mode shapes of the free runs against the eigen-solution."""
    rows = []
    for mode in (0, 1):
        i = mode + 1
        period = {k: free[(k, mode)].period for k in KINDS}
        ratio = {k: free[(k, mode)].ratio for k in KINDS}
        exact_p, exact_r = float(analysis.period[mode]), float(analysis.shapes[1, mode])
        ok_p = all(abs(_pct(period[k], exact_p)) <= PERIOD_TOL_PCT for k in KINDS)
        ok_r = all(abs(_pct(ratio[k], exact_r)) <= RATIO_TOL_PCT for k in KINDS)
        rows.append(_row("modes", f"period {i}", "s", report[f"period_{i}"], exact_p, None, period["coupled"], period["modal"],
                         "% of exact", _pct(period["coupled"], exact_p), _pct(period["modal"], exact_p), ok_p))
        w = {k: 2.0 * math.pi / period[k] for k in KINDS}
        exact_w = float(analysis.omega[mode])
        rows.append(_row("modes", f"omega {i}", "rad/s", report[f"omega_{i}"], exact_w, None, w["coupled"], w["modal"],
                         "% of exact", _pct(w["coupled"], exact_w), _pct(w["modal"], exact_w), ok_p))
        exact_w2 = float(analysis.omega2[mode])
        rows.append(_row("modes", f"omega^2 {i}", "1/s^2", report[f"omega2_{i}"], exact_w2, None, w["coupled"] ** 2, w["modal"] ** 2,
                         "% of exact", _pct(w["coupled"] ** 2, exact_w2), _pct(w["modal"] ** 2, exact_w2), ok_p))
        rows.append(_row("modes", f"mode {i} shape theta2/theta1", "", report[f"shape_{i}"], exact_r, None, ratio["coupled"], ratio["modal"],
                         "% of exact", _pct(ratio["coupled"], exact_r), _pct(ratio["modal"], exact_r), ok_r))
    return rows


def _line_rows(line: dict) -> list[dict]:
    """Appendix II: the peaks on the straight-line input against the closed form."""
    rows = []
    for ch in ("theta1", "theta2", "xi1"):
        vals = {k: line[k]["peaks"].get(ch) for k in KINDS}
        errs = {k: line[k]["error_pct_fs"].get(ch) for k in KINDS}
        closed = next(v[1] for v in vals.values() if v is not None)
        ok = all(e <= LINE_TOL_PCT_FS for e in errs.values() if e is not None)
        rows.append(_row("appendix2", f"peak |{ch}|, line {APPENDIX2_LINE[0]:g} + {APPENDIX2_LINE[1]:g} t", "deg", None, closed, None,
                         None if vals["coupled"] is None else vals["coupled"][0], None if vals["modal"] is None else vals["modal"][0],
                         "% FS vs closed form", errs["coupled"], errs["modal"], ok))
    return rows


def _gust_rows(gust: dict) -> list[dict]:
    """The gust record: peak angles at the record's samples and over the run, against the exact response."""
    rows = []
    for seg in GUST_SEGMENTS:
        for i, ch in enumerate(("theta1", "theta2")):
            g = {k: gust[(k, seg.number)] for k in KINDS}
            rows.append(_row(
                "gust", f"segment {seg.number} peak |{ch}| at the record's samples", "deg", None,
                g["coupled"]["peaks_samples"]["exact"][i], g["coupled"]["peaks_samples"]["trapezoid"][i],
                g["coupled"]["peaks_samples"]["emulator"][i], g["modal"]["peaks_samples"]["emulator"][i],
                "% FS vs exact", g["coupled"]["error_pct_fs"][ch], g["modal"]["error_pct_fs"][ch],
                all(g[k]["error_pct_fs"][ch] <= LINE_TOL_PCT_FS for k in KINDS),
            ))
            rows.append(_row(
                "gust", f"segment {seg.number} peak |{ch}| over the run (every 0.05 s)", "deg", None,
                g["coupled"]["peaks_run"]["exact"][i], None,
                g["coupled"]["peaks_run"]["emulator"][i], g["modal"]["peaks_run"]["emulator"][i],
                "% FS vs exact", g["coupled"]["error_pct_fs"][ch], g["modal"]["error_pct_fs"][ch],
                all(g[k]["error_pct_fs"][ch] <= LINE_TOL_PCT_FS for k in KINDS),
            ))
    return rows


def _notes(profile: str, free: dict, line: dict, gust: dict) -> list[str]:
    used = sorted({r.profile for r in free.values()} | {v["profile"] for v in gust.values()})
    overloads = [f"{k} {m}: {o}" for (k, m), r in free.items() for o in r.overloads]
    overloads += [f"{k} line: {o}" for k, v in line.items() for o in v["overloads"]]
    overloads += [f"{k} segment {s}: {o}" for (k, s), v in gust.items() for o in v["overloads"]]
    notes = [
        "boards: " + ", ".join(BOARDS[k][c] for k in KINDS for c in ("line", 1, 2)) + f"; profile(s) {', '.join(used)}",
        "modes: each board released from rest in each exact mode shape (theta1 = 1 deg, theta2 = shape deg), "
        f"c0 = c1 = 0, {FREE_SECONDS:g} s; period = twice the slope of the least-squares line through theta1's "
        "interpolated zero crossings against their number; shape = least-squares theta2/theta1 over the run",
        "exact = the generalized eigen-solution of Table I (scipy.linalg.eigh(K, M), standard gravity); report = Tables II-III",
        f"appendix2: x'' = {APPENDIX2_LINE[0]:g} + {APPENDIX2_LINE[1]:g} t m/s^2 for {APPENDIX2_LINE[2]:g} s from rest, "
        "error = max |emulator - closed form| over the run in % of the channel's full scale (theta 10 deg, xi1 2 deg)",
        "gust: the synthetic record (analogsim/data/balloon_gust.csv), each segment from rest; error = max |emulator - "
        "exact_response| over the run in % of the channel's full scale (5 deg); trapezoid = the report's convolution "
        "by the trapezoid rule at the record's 0.5 s samples",
        "the report found about 1 deg at most (mostly 0.6 deg or less) for its measured records; the synthetic record "
        "puts its energy near the slow mode and gives 3.4-3.9 deg (docs/balloon.md)",
    ]
    if any(v["profile"] != profile for v in gust.values()):
        notes.append(f"the gust record has 2001 segments, beyond the {profile} profile's diode function generators "
                     f"({get_profile(profile).fgen_max_segments} segments): the gust boards ran on the ideal profile (the "
                     "REAC played such a record from a servo function table driven by its time drive)")
    return notes + [f"overload: {o}" for o in overloads]


def _extra(profile: str, analysis, report: dict, free: dict, line: dict, gust: dict, rows: list[dict]) -> dict:
    """The JSON beside the rows: periods, shapes and gust peaks of each set-up, the exact and the report's."""
    return {
        "profile": profile,
        "periods_s": [free[("coupled", m)].period for m in (0, 1)],
        "mode_ratio": [free[("coupled", m)].ratio for m in (0, 1)],
        "emulator": {
            k: {
                "periods_s": [free[(k, m)].period for m in (0, 1)],
                "mode_ratio": [free[(k, m)].ratio for m in (0, 1)],
                "appendix2_error_pct_fs": line[k]["error_pct_fs"],
                "gust_peaks_deg": {str(s.number): gust[(k, s.number)]["peaks_samples"]["emulator"] for s in GUST_SEGMENTS},
                "gust_error_pct_fs": {str(s.number): gust[(k, s.number)]["error_pct_fs"] for s in GUST_SEGMENTS},
            }
            for k in KINDS
        },
        "exact": {
            "periods_s": [float(p) for p in analysis.period],
            "mode_ratio": [float(s) for s in analysis.shapes[1]],
            "gust_peaks_deg": {str(s.number): gust[("coupled", s.number)]["peaks_samples"]["exact"] for s in GUST_SEGMENTS},
        },
        "trapezoid": {
            "gust_peaks_deg": {str(s.number): gust[("coupled", s.number)]["peaks_samples"]["trapezoid"] for s in GUST_SEGMENTS},
        },
        "report": {"periods_s": [report["period_1"], report["period_2"]], "mode_ratio": [report["shape_1"], report["shape_2"]]},
        "passed": all(r["passed"] for r in rows),
    }
