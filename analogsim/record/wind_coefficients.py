"""``reproduce wind-coefficients``: the interim wind model's coefficients,
recovered from Table 1 by the two-frequency method, with the rows that
cannot be used flagged and the reason given; and the readings of the 10 km
row's out-of-line number, with the Figure 30 curves above 9 km that each
reading would give."""

from __future__ import annotations

import numpy as np

from ..analysis.sysfun import solve_system_function
from . import Reproduction
from .appendix3 import PSI_FILE, a0_check
from .fig30 import H0, H1
from .sysfun_boards import BOARD_FILES, HM
from .wind_model import CoefficientRow, WindModel, load_wind_coefficients, misprint_row, recover_coefficients

NAME = "wind-coefficients"
TITLE = "Interim wind-model coefficients recovered from Table 1 (a0 per km², a1, b0, b1 per km)"

#: The row whose out-of-line number is read again, and the altitudes its curves are shown at.
MISPRINT_KM = 10.0
CURVE_KM = (9.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0)


def _curves(found: dict, h: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Per frequency, the time-varying H from Figure 30's frozen start at 2 km: the model
    as shipped (the row left out), and with the row added under each reading."""
    shipped = load_wind_coefficients()
    models = {"model (10 km row left out)": WindModel.from_rows(shipped)}
    for r in found["readings"]:
        row = CoefficientRow(found["altitude_km"], *r.coefficients, usable=True)
        rows = [x for x in shipped if x.altitude_km != row.altitude_km] + [row]
        models[f"{r.label}: {r.value:+g}"] = WindModel.from_rows(rows)
    out = {}
    for omega in BOARD_FILES:
        out[f"omega = {omega:g} rad/km"] = {
            label: solve_system_function(model, omega, H0, H1, init="frozen", h_eval=h).H
            for label, model in models.items()
        }
    return out


def _misprint(found: dict, plot_dir) -> tuple[dict, list[str], list[str]]:
    h = np.linspace(H0, H1, 361)
    curves = _curves(found, h)
    at = [int(np.argmin(np.abs(h - a))) for a in CURVE_KM]
    readings = []
    for r in found["readings"]:
        key = f"{r.label}: {r.value:+g}"
        readings.append({
            "reading": r.label,
            "value": r.value,
            **dict(zip(("a0", "a1", "b0", "b1"), r.coefficients)),
            "stable": r.stable,
            "inside_maxima": r.inside,
            "step_pct_per_km": r.step_pct,
            "chosen": r in found["chosen"],
            "fig30_above_9km": {
                column: {"Hr": [float(curves[column][key][i].real) for i in at],
                         "Hi": [float(curves[column][key][i].imag) for i in at]}
                for column in curves
            },
        })
    shipped = next(iter(curves.values()))
    extra = {
        "altitude_km": found["altitude_km"],
        "omega": found["omega"],
        "part": found["part"],
        "printed": found["printed"],
        "neighbour_km": found["neighbour_km"],
        "usable_step_pct_per_km": found["threshold_pct"],
        "chosen": [r.value for r in found["chosen"]],
        "curve_km": list(CURVE_KM),
        "readings": readings,
        "model_fig30_above_9km": {
            column: {"Hr": [float(v[i].real) for i in at], "Hi": [float(v[i].imag) for i in at]}
            for column, v in ((c, curves[c][next(iter(shipped))]) for c in curves)
        },
    }
    notes = [
        f"{found['altitude_km']:g} km: the calculated {found['part']} part {found['printed']:g} at omega = "
        f"{found['omega']:g} read as printed, with its sign changed, with a lost digit, and with both "
        f"(`misprint_{found['altitude_km']:g}km`): "
        + "; ".join(f"{r['value']:+g} {'stable' if r['stable'] else 'unstable'}, a step of {r['step_pct_per_km']:.2g} % "
                    "per km" for r in readings)
        + f" (the usable rows step at most {found['threshold_pct']:.2g} % per km); chosen: "
        + (", ".join(f"{v:+g}" for v in extra["chosen"]) or "none")
        + "; the model keeps the row out (a reading that changes a printed number is not the table)",
    ]
    plots = []
    if plot_dir is not None:
        from pathlib import Path

        from ..draw.sysfun import altitude_family

        above = h >= 8.0
        families = {c: {k: v[above] for k, v in curves[c].items()} for c in curves}
        plots.append(str(altitude_family(
            h[above], families, Path(plot_dir) / "wind_coefficients_10km_readings.png", full_scale=HM,
            title=f"Figure 30 (frozen start at 2 km) above 9 km under each reading of the {found['altitude_km']:g} km "
                  f"row's {found['printed']:g}",
        )))
    return extra, notes, plots


def reproduce(plot_dir=None, profile: str = "ideal") -> Reproduction:
    rows = []
    for row in recover_coefficients():
        rows.append({
            "altitude_km": row.altitude_km,
            "a0": row.a0,
            "a1": row.a1,
            "b0": row.b0,
            "b1": row.b1,
            "usable": row.usable,
            "reason": row.reason,
        })
    usable = [r["altitude_km"] for r in rows if r["usable"]]
    notes = [
        "each row solves the four real equations H·a0 + jωH·a1 - b0 - jω·b1 = ω²H at ω = 0.1 and 0.01 rad/km "
        "(Table 1's calculated column)",
        f"usable altitudes: {', '.join(f'{a:g}' for a in usable)} km; between them piecewise linear, constant beyond the ends",
    ]
    rep = Reproduction(NAME, TITLE, rows, notes)
    check = a0_check()
    rep.extra["appendix3_a0"] = check
    rep.notes.append(
        f"Appendix III ({PSI_FILE}): its phi functions exp(-0.2 t/19000) sin(pi t/19000) (t in metres) need a1 = "
        f"{check['a1_from_phi']:.4g} (printed {check['a1_printed']:g}) and a0 = {check['a0_from_phi']:.4g} per km² "
        f"(its psi table's own frequency gives {check['a0_from_psi']['psi1']:.4g}); the printed a0 = "
        f"{check['a0_printed']:g} stands for {check['printed_a0_frequency_over_phi']:.3g} times their frequency"
    )
    found = misprint_row(MISPRINT_KM)
    if found is not None:
        extra, more, plots = _misprint(found, plot_dir)
        rep.extra[f"misprint_{MISPRINT_KM:g}km"] = extra
        rep.notes += more
        rep.plots += plots
    return rep
