"""``reproduce table1``: the report's Table 1 -- frozen system functions,
"computer" (its REAC) against "calculated" -- re-run on the emulated machine.

For every altitude of the table and both frequencies, the Figure 25
(ω = 0.1 rad/km) or Figure 26 (ω = 0.01 rad/km) board is run *frozen*: its
time base is held at ``h/20 km`` so that the function generators give the
coefficients of that one altitude, and OP runs until every integrator's rate
is below 1e-9 machine units per second.  The settled ``Hr + j Hi`` is the
emulator's frozen system function, printed beside Table 1's two columns and
the digital frozen formula (30), ``H_f = (b0 + jω b1)/(a0 - ω² + jω a1)``,
evaluated on the same interim wind model.

At the altitudes whose Table 1 rows were judged unusable (0, 6 and 10 km)
the model does not use those rows: its coefficients are held at the 2 km
values below 2 km, interpolated between 5 and 7 km at 6 km, and held at the
9 km values above 9 km, and the rows say ``usable: false``.
"""

from __future__ import annotations

import csv

import numpy as np

from ..analysis.sysfun import frozen_system_function
from ..io.resources import data_path
from . import Reproduction
from .sysfun_boards import BOARD_FILES, CHUNK, HM, MAX_TIME, channel_scale, frozen_run, load_sysfun_board, overload_dicts
from .wind_model import TABLE1_FILE, WindModel, recover_coefficients

NAME = "table1"
TITLE = "Table 1: frozen system function H_f = Hr + j Hi, emulator (frozen Figure 25/26 boards) vs the report and formula (30)"

#: Acceptance: the emulator within 1% of Hm of the frozen formula (30).
TOLERANCE_PCT_HM = 1.0
#: Samples of each Figure 27 trace.
FIG27_SAMPLES = 601


def read_table1(path=None) -> list[dict]:
    """Table 1 as rows: ``altitude_km, omega, computer_re/im`` (None where the
    table gives none), ``calculated_re/im``, ``usable`` (bool), and ``printed``:
    the computer column's numbers as the table prints them (their digits)."""
    path = path or data_path(TABLE1_FILE)
    with open(path, encoding="utf-8") as stream:
        lines = [line for line in stream if line.strip() and not line.lstrip().startswith("#")]
    rows = []
    for rec in csv.DictReader(lines):
        number = lambda key: float(rec[key]) if rec[key].strip() else None  # noqa: E731
        rows.append({
            "altitude_km": float(rec["altitude_km"]),
            "omega": float(rec["omega"]),
            "computer_re": number("computer_re"),
            "computer_im": number("computer_im"),
            "calculated_re": float(rec["calculated_re"]),
            "calculated_im": float(rec["calculated_im"]),
            "usable": rec["usable"].strip().lower() == "yes",
            "printed": {key: rec[key].strip() for key in ("computer_re", "computer_im")},
        })
    return rows


def _pct_hm(a: complex | None, b: complex | None) -> float | None:
    return None if a is None or b is None else abs(a - b) / HM * 100.0


def _coefficient_source(model: WindModel, h: float) -> str:
    """Where the model's coefficients at ``h`` come from (for the unusable rows)."""
    corners = model.corners
    if h < corners[0]:
        return f"coefficients held at the {corners[0]:g} km row (constant below the table)"
    if h > corners[-1]:
        return f"coefficients held at the {corners[-1]:g} km row (constant above the table)"
    if h in corners:
        return f"coefficients of the {h:g} km row"
    k = int(np.searchsorted(corners, h))
    return f"coefficients interpolated between the {corners[k - 1]:g} and {corners[k]:g} km rows"


def reproduce(plot_dir=None, profile: str = "ideal", max_time: float = MAX_TIME) -> Reproduction:
    model = WindModel.interim()
    reasons = {r.altitude_km: r.reason for r in recover_coefficients()}
    boards = {omega: load_sysfun_board(omega) for omega in BOARD_FILES}
    rows = []
    for ref in sorted(read_table1(), key=lambda r: (-r["omega"], r["altitude_km"])):
        h, omega = ref["altitude_km"], ref["omega"]
        run = frozen_run(boards[omega], h, profile=profile, max_time=max_time)
        formula = frozen_system_function(model, h, omega)
        calculated = complex(ref["calculated_re"], ref["calculated_im"])
        computer = (
            complex(ref["computer_re"], ref["computer_im"])
            if ref["computer_re"] is not None and ref["computer_im"] is not None
            else None
        )
        notes = []
        if not ref["usable"]:
            notes.append(f"unusable row: {_coefficient_source(model, h)}")
        if run.message:
            notes.append(run.message)
        H = run.H
        rows.append({
            "altitude_km": h,
            "omega": omega,
            "usable": ref["usable"],
            "emulator_re": None if H is None else H.real,
            "emulator_im": None if H is None else H.imag,
            "formula_re": formula.real,
            "formula_im": formula.imag,
            "calculated_re": calculated.real,
            "calculated_im": calculated.imag,
            "computer_re": ref["computer_re"],
            "computer_im": ref["computer_im"],
            "error_pct_hm": _pct_hm(H, formula),
            "error_vs_calculated_pct_hm": _pct_hm(H, calculated),
            "computer_error_pct_hm": _pct_hm(computer, calculated),
            "steady": run.steady,
            "machine_time_s": run.machine_time,
            "overload": bool(run.overloads),
            "overloads": overload_dicts(run.overloads),
            "note": "; ".join(notes),
        })

    summary = {}
    notes = [
        "each row is a frozen run: the board's time base held at h/20 km (`freeze={\"h\": h/20}`), OP from the board's "
        "zero-state ICs until every integrator's rate is below 1e-9 machine units per second "
        f"(abandoned after {max_time:g} s of machine time, or on divergence: `steady: false`)",
        f"boards: {BOARD_FILES[0.1]} (omega = 0.1 rad/km), {BOARD_FILES[0.01]} (omega = 0.01 rad/km); "
        f"profile {profile}",
        "formula: the frozen system function (30) on the interim wind model; calculated, computer: Table 1 of the report "
        "(computer = its REAC); errors are |difference| in % of Hm = 0.2",
        "the interim coefficients are recovered from this table's calculated column (`reproduce wind-coefficients`), so "
        "at the usable altitudes (30) is that column to its rounding by construction, and the emulator's agreement with "
        "it checks the boards, not the model; the REAC's computer column is the independent measurement "
        "(`reproduce reac-column`)",
    ]
    for omega in BOARD_FILES:
        usable = [r for r in rows if r["omega"] == omega and r["usable"]]
        errors = [r["error_pct_hm"] for r in usable if r["error_pct_hm"] is not None]
        settled = len(errors) == len(usable)
        worst = max(errors) if errors else None
        computer = [r["computer_error_pct_hm"] for r in usable if r["computer_error_pct_hm"] is not None]
        summary[str(omega)] = {
            "max_error_pct_hm": worst,
            "all_steady": settled,
            "passed": settled and worst is not None and worst <= TOLERANCE_PCT_HM,
            "report_computer_max_error_pct_hm": max(computer) if computer else None,
        }
        # the realistic machine (--profile reac) beside the REAC's historical column
        vs_calculated = [r["error_vs_calculated_pct_hm"] for r in usable if r["error_vs_calculated_pct_hm"] is not None]
        summary[str(omega)]["max_error_vs_calculated_pct_hm"] = max(vs_calculated) if vs_calculated else None
        if getattr(profile, "name", profile) != "ideal" and vs_calculated and computer:
            notes.append(
                f"omega = {omega:g} on the {getattr(profile, 'name', profile)} machine: the frozen values lie within "
                f"{max(vs_calculated):.3g}% of Hm of Table 1's calculated column at the usable altitudes, beside the "
                f"report's REAC within {max(computer):.3g}%"
            )
        notes.append(
            f"omega = {omega:g}: emulator vs (30) at the usable altitudes, worst {worst:.3g}% of Hm "
            f"(acceptance {TOLERANCE_PCT_HM:g}%: {'passed' if summary[str(omega)]['passed'] else 'FAILED'}); "
            f"the report's REAC was within {max(computer):.3g}% of Hm of its calculated column"
            if worst is not None and computer
            else f"omega = {omega:g}: some usable frozen runs did not settle"
        )
    for r in rows:
        if r["overload"]:
            names = ", ".join(f"{o['element']} (peak {o['peak']:+.4f})" for o in r["overloads"])
            beyond = [f"{part} = {r[key]:+.4g}" for part, key in (("Hr", "formula_re"), ("Hi", "formula_im")) if abs(r[key]) > HM]
            why = f"the frozen value {', '.join(beyond)} is beyond Hm = {HM:g}" if beyond else "the transient leaves the machine range"
            notes.append(f"{r['altitude_km']:g} km, omega = {r['omega']:g}: {why}, so {names} overload")
    unusable = sorted({r["altitude_km"] for r in rows if not r["usable"]})
    for h in unusable:
        notes.append(f"{h:g} km: unusable Table 1 row ({reasons.get(h) or 'marked unusable in the table'})")
    notes.append(
        f"rows at {', '.join(f'{h:g}' for h in unusable)} km are unusable Table 1 rows: the emulator and (30) use the "
        "model's coefficients there (constant beyond 2 and 9 km, interpolated between 5 and 7 km), so their Table 1 "
        "values are not expected to agree"
    )
    rep = Reproduction(NAME, TITLE, rows, notes, extra={"summary": summary})
    if plot_dir is not None:
        from .figures import table1_figure

        rep.plots.append(str(table1_figure(rows, model, plot_dir)))
        rep.plots += [str(p) for p in fig27_figures(boards, rows, plot_dir, profile)]
    return rep


def fig27_figures(boards: dict, rows: list[dict], plot_dir, profile: str = "ideal") -> list:
    """The report's Figure 27, its sample computer solutions: each frozen run's transient
    as the REAC's recorder drew it, Hr and Hi against machine time settling on their
    frozen values (dashed), one panel per altitude, one sheet per frequency.

    The runs are the frozen runs of ``rows`` again, from the same zero-state ICs, for
    as long as each took to come to rest, sampled finely enough to draw."""
    from pathlib import Path

    from ..draw.plot import recorder_panels

    written = []
    for omega, board in boards.items():
        panels = []
        for r in (r for r in rows if r["omega"] == omega):
            h = r["altitude_km"]
            result = board.run(profile=profile, freeze={"h": h / channel_scale(board, "h")},
                               until=max(r["machine_time_s"], CHUNK), samples=FIG27_SAMPLES)
            traces = result.problem_traces()
            panels.append({
                "title": f"{h:g} km" + ("" if r["usable"] else " (unusable row)"),
                "t": result.t,
                "traces": {"Hr": traces["Hr"], "Hi": traces["Hi"]},
                "targets": {"Hr": r["emulator_re"], "Hi": r["emulator_im"]},
            })
        path = Path(plot_dir) / ("fig27_w" + f"{omega:g}".replace(".", "p") + ".png")
        recorder_panels(
            panels, path, full_scale=HM,
            title=f"Figure 27, sample computer solutions: {BOARD_FILES[omega]} (omega = {omega:g} rad/km) frozen at "
                  "each altitude, Hr and Hi from the zero-state start settling on the frozen system function "
                  "(dashed); ±Hm dotted",
        )
        written.append(path)
    return written
