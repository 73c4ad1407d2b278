"""``reproduce wind-coefficients``: the interim wind model's coefficients,
recovered from Table 1 by the two-frequency method, with the rows that
cannot be used flagged and the reason given."""

from __future__ import annotations

from . import Reproduction
from .wind_model import recover_coefficients

NAME = "wind-coefficients"
TITLE = "Interim wind-model coefficients recovered from Table 1 (a0 per km², a1, b0, b1 per km)"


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
    return Reproduction(NAME, TITLE, rows, notes)
