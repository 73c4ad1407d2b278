"""The interim wind-model coefficients, recovered from the report's Table 1.

The report's plots of its interim coefficients (Figures 21-24) did not survive
OCR, but Table 1 lists the *calculated* frozen system function

    H_f(jω, h) = (b0 + jω b1) / (a0 - ω² + jω a1)                     (30)

at ω = 0.1 and ω = 0.01 rad/km for each altitude.  Multiplying out,

    H a0 + jωH a1 - b0 - jω b1 = ω² H,

whose real and imaginary parts at the two frequencies are four real linear
equations in the four unknowns (:mod:`analogsim.record.recovery`).  The solve is
exact, so the recovered coefficients reproduce the table to rounding.

Units: altitude ``h`` in km, ``ω`` in rad/km, ``a0`` per km², ``a1``, ``b0``,
``b1`` per km (as the report writes them).

Between table altitudes the REAC's diode function generators interpolate
linearly; :class:`WindModel` does the same over the usable altitudes and holds
the end values constant beyond them.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..analysis.coefficients import span_points
from ..errors import Location, ProblemError
from ..io.output import open_replacing
from ..io.resources import data_path
from .recovery import (
    COEFFICIENT_NAMES,
    SCALING_MAXIMA,
    coefficients_from_frozen,
    condition_number,
    largest_step,
    misprint_readings,
    smallest_stabilizing_change,
    stable,
)

__all__ = [
    "COEFFICIENT_NAMES",
    "SCALING_MAXIMA",
    "TABLE1_FILE",
    "COEFFICIENTS_FILE",
    "CoefficientRow",
    "recover_coefficients",
    "coefficients_from_frozen",
    "misprint_row",
    "load_wind_coefficients",
    "write_wind_coefficients",
    "LinearPiece",
    "WindModel",
]

#: Package-data file names.
TABLE1_FILE = "table1_frozen_system_function.csv"
COEFFICIENTS_FILE = "wind_coefficients.csv"

# What the report itself says about a row whose recovered values fall outside the
# scaling ranges; the rest of each reason is computed.
_REPORT_NOTES = {
    0.0: "the report says its data near 0 km were inaccurate",
}

_TABLE_COLUMNS = ("altitude_km", "omega", "calculated_re", "calculated_im", "usable")
_COEFF_COLUMNS = ("altitude_km", "a0", "a1", "b0", "b1", "usable", "reason")


@dataclass(frozen=True)
class CoefficientRow:
    """Wind-model coefficients at one table altitude.

    Attributes
    ----------
    altitude_km : float
        Altitude h in km.
    a0, a1, b0, b1 : float
        Coefficients of ``y'' + a1 y' + a0 y = b1 x' + b0 x`` (a0 per km²,
        the others per km).
    usable : bool
        False for rows judged unusable (outside the scaling ranges or unstable).
    reason : str
        Why the row is unusable, with the recovered values; empty when usable.
    """

    altitude_km: float
    a0: float
    a1: float
    b0: float
    b1: float
    usable: bool
    reason: str = ""

    def values(self) -> np.ndarray:
        """The coefficients as an array ``[a0, a1, b0, b1]``."""
        return np.array([self.a0, self.a1, self.b0, self.b1])


# ---------------------------------------------------------------------------
# Recovery from Table 1
# ---------------------------------------------------------------------------


def _records(path: Path, required: Sequence[str], what: str):
    """Yield ``(location, {column: text})`` for each data line of a ``#``-commented CSV.

    Raises
    ------
    ProblemError
        If the file cannot be read, has no header, lacks a required column,
        or a line has the wrong number of fields.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ProblemError(f"cannot read {path}: {err.strerror}", Location(str(path))) from err
    header = None
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = Location(str(path), number)
        fields = next(csv.reader([line]))
        if header is None:
            missing = [name for name in required if name not in fields]
            if missing:
                raise ProblemError(
                    f"missing column(s) {', '.join(missing)}; expected {','.join(required)}",
                    where,
                )
            header = fields
        elif len(fields) != len(header):
            raise ProblemError(f"expected {len(header)} fields, got {len(fields)}", where)
        else:
            yield where, dict(zip(header, fields))
    if header is None:
        raise ProblemError(f"empty {what} (no header line)", Location(str(path)))


def _parse_float(text: str, column: str, where: Location) -> float:
    """A finite float from a CSV field, or a ProblemError saying which field."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise ProblemError(f"column {column}: expected a finite number, got {text!r}", where)
    return value


def _parse_yes_no(text: str, column: str, where: Location) -> bool:
    """``yes``/``no`` as a bool."""
    word = text.strip().lower()
    if word not in ("yes", "no"):
        raise ProblemError(f"column {column}: expected yes or no, got {text!r}", where)
    return word == "yes"


def _computer(get, where) -> complex | None:
    """The REAC's value on a line (None where the table gives none or has no such columns)."""
    parts = [get.get(key, "").strip() for key in ("computer_re", "computer_im")]
    if not all(parts):
        return None
    return complex(_parse_float(parts[0], "computer_re", where), _parse_float(parts[1], "computer_im", where))


def _read_table1(path: Path) -> dict[float, dict]:
    """Table 1 grouped by altitude: ``{h: {"omega": [...], "H": [...], "computer": [...],
    "usable": bool}}`` (``computer``: the REAC's values, None where not given)."""
    table: dict[float, dict] = {}
    for where, get in _records(path, _TABLE_COLUMNS, "table"):
        h = _parse_float(get["altitude_km"], "altitude_km", where)
        entry = table.setdefault(h, {"omega": [], "H": [], "computer": [], "usable": True, "where": where})
        entry["omega"].append(_parse_float(get["omega"], "omega", where))
        entry["H"].append(
            complex(
                _parse_float(get["calculated_re"], "calculated_re", where),
                _parse_float(get["calculated_im"], "calculated_im", where),
            )
        )
        entry["computer"].append(_computer(get, where))
        # One "no" on either frequency's line disqualifies the altitude.
        entry["usable"] &= _parse_yes_no(get["usable"], "usable", where)
    for h, entry in table.items():
        if len(set(entry["omega"])) != 2 or len(entry["omega"]) != 2:
            raise ProblemError(
                f"altitude {h:g} km: the two-frequency method needs exactly two "
                f"distinct frequencies, got {entry['omega']}",
                entry["where"],
            )
    return table


def _violations(values: np.ndarray) -> list[str]:
    """Reasons a coefficient set cannot be used: outside the maxima, or unstable."""
    found = []
    for name, value in zip(COEFFICIENT_NAMES, values):
        problems = []
        if name in ("a0", "a1") and value < 0:
            problems.append("< 0")
        if abs(value) > SCALING_MAXIMA[name]:
            problems.append(f"outside |{name}| <= {SCALING_MAXIMA[name]:g}")
        if problems:
            found.append(f"{name} = {value:.4g} " + " and ".join(problems))
    return found


def _complex_text(value: complex) -> str:
    return f"{value.real:g}{value.imag:+g}j"


def _settled_remark(entry: dict) -> str:
    """A row whose recovered filter is unstable although the report's REAC settled on it."""
    omegas, values = entry["omega"], entry["H"]
    settled = ", ".join(f"{_complex_text(c)} against {_complex_text(v)} calculated at omega = {w:g}"
                        for w, c, v in zip(omegas, entry["computer"], values))
    text = (f"not an unstable filter: the report's REAC settled here ({settled}), so its frozen filter was stable; "
            "what fails is recovering four coefficients from four rounded numbers, through equations of condition "
            f"number {condition_number(omegas, values):.2g}")
    change = smallest_stabilizing_change(omegas, values)
    if change is not None:
        index, delta = change
        k, part = divmod(index, 2)
        printed = (values[k].real, values[k].imag)[part]
        text += (f": a change of {delta:+.2g} in the calculated {('real', 'imaginary')[part]} part at omega = "
                 f"{omegas[k]:g} ({printed:g}) makes a0, a1 > 0")
    return text


def _misprint_remark(found: dict) -> str:
    """A row whose recovered filter is unstable, with the readings of its out-of-line number."""
    told = []
    for r in found["readings"]:
        c = dict(zip(COEFFICIENT_NAMES, r.coefficients))
        if not r.stable:
            what = "; ".join(f"{n} = {c[n]:.4g} < 0" for n in ("a0", "a1") if c[n] < 0)
        else:
            what = (f"stable{', inside the maxima' if r.inside else ', outside the maxima'}, a step of "
                    f"{r.step_pct:.2g} % of a maximum per km from the {found['neighbour_km']:g} km row")
        told.append(f"{r.label} ({r.value:+g}): {what}")
    chosen = found["chosen"]
    verdict = (f"only {chosen[0].value:+g} ({chosen[0].label}) continues the table, the likeliest reading; the model "
               "leaves the row out all the same: a reading that changes a printed number is not the table"
               if len(chosen) == 1 else "no single reading continues the table")
    return (f"the calculated {found['part']} part {found['printed']:g} at omega = {found['omega']:g} is out of line "
            f"({found['neighbour_value']:g} at {found['neighbour_km']:g} km); read " + "; ".join(told)
            + f" (the usable rows step at most {found['threshold_pct']:.2g} % per km): {verdict}")


def misprint_row(h: float, table_path: str | Path | None = None) -> dict | None:
    """The readings of the most out-of-line number of the row at ``h`` (None if the row has
    no usable neighbour): ``readings`` (:class:`~analogsim.record.recovery.Reading`), the
    ones that continue the table (``chosen``: stable, inside the maxima, and stepping from the
    nearest usable row no more per km than the usable rows step), and where the number sits."""
    table = _read_table1(Path(table_path) if table_path is not None else data_path(TABLE1_FILE))
    solved = {a: coefficients_from_frozen(e["omega"], e["H"]) for a, e in sorted(table.items())}
    usable = [a for a, c in solved.items() if table[a]["usable"] and not _violations(c)]
    if not usable:
        return None
    near = min(usable, key=lambda a: (abs(a - h), a))
    entry, other = table[h], table[near]
    numbers = [(v.real, v.imag)[p] for v in entry["H"] for p in (0, 1)]
    theirs = [(v.real, v.imag)[p] for v in other["H"] for p in (0, 1)]
    index = int(np.argmax([abs(x) / max(abs(y), 1e-12) for x, y in zip(numbers, theirs)]))
    readings = misprint_readings(entry["omega"], entry["H"], index, solved[near], h - near)
    steps = [largest_step(solved[b], solved[a], b - a) for a, b in zip(usable, usable[1:])]
    threshold = max(steps) if steps else 0.0
    return {
        "altitude_km": h,
        "omega": entry["omega"][index // 2],
        "part": ("real", "imaginary")[index % 2],
        "printed": numbers[index],
        "neighbour_km": near,
        "neighbour_value": theirs[index],
        "threshold_pct": threshold,
        "readings": readings,
        "chosen": [r for r in readings if r.continues and r.step_pct <= threshold],
    }


def _judge(h: float, values: np.ndarray, table_usable: bool, entry: dict, path: Path) -> tuple[bool, str]:
    """Decide usability and write the reason (recovered values first, then what they mean)."""
    reasons = _violations(values)
    if not table_usable and not reasons:
        reasons.append("marked unusable in Table 1's data file")
    if h in _REPORT_NOTES and reasons:
        reasons.append(_REPORT_NOTES[h])
    elif not stable(values) and all(c is not None for c in entry["computer"]):
        reasons.append(_settled_remark(entry))
    elif not stable(values):
        found = misprint_row(h, path)
        if found is not None:
            reasons.append(_misprint_remark(found))
    return (not reasons, "; ".join(reasons))


def recover_coefficients(table_path: str | Path | None = None) -> list[CoefficientRow]:
    """Recover a0, a1, b0, b1 at every Table 1 altitude by the two-frequency method.

    A row is usable when Table 1's data file does not mark it unusable *and*
    its recovered coefficients lie inside :data:`SCALING_MAXIMA` with
    ``a0, a1 >= 0``.  Unusable rows are kept, with the reason.

    Parameters
    ----------
    table_path : str or Path, optional
        A Table 1 CSV (columns ``altitude_km, omega, calculated_re,
        calculated_im, usable``; ``#`` comments allowed).  Defaults to the
        shipped copy of the report's table.

    Returns
    -------
    list of CoefficientRow
        One row per altitude, ascending.

    Raises
    ------
    ProblemError
        If the file cannot be read, lacks a column, has a bad number, or an
        altitude does not have exactly two distinct frequencies.
    """
    path = Path(table_path) if table_path is not None else data_path(TABLE1_FILE)
    rows = []
    for h, entry in sorted(_read_table1(path).items()):
        values = coefficients_from_frozen(entry["omega"], entry["H"])
        usable, reason = _judge(h, values, entry["usable"], entry, path)
        rows.append(CoefficientRow(h, *map(float, values), usable=usable, reason=reason))
    return rows


# ---------------------------------------------------------------------------
# The shipped coefficient file
# ---------------------------------------------------------------------------


def write_wind_coefficients(
    rows: Sequence[CoefficientRow] | None = None, path: str | Path | None = None
) -> Path:
    """Write coefficient rows as CSV (default: recover from Table 1 into the package data).

    Numbers are written in full (shortest round-trip form), so a model
    read back from the file is the model recovered from the table, bit for
    bit: the equations are ill-conditioned (condition numbers up to ~2e4),
    and rounded coefficients would not give Table 1 back to rounding.

    Returns
    -------
    Path
        The file written.
    """
    rows = recover_coefficients() if rows is None else rows
    path = Path(path) if path is not None else data_path(COEFFICIENTS_FILE)
    with open_replacing(path, "w", newline="", encoding="utf-8") as stream:
        stream.write(
            "# Interim wind-model coefficients recovered from Table 1 by the two-frequency\n"
            "# method (analogsim.record.recovery); generated by "
            "analogsim.record.wind_model.write_wind_coefficients.\n"
            "# altitude_km: km; a0: 1/km^2; a1, b0, b1: 1/km.  usable=no rows are kept "
            "for the record only.\n"
        )
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(_COEFF_COLUMNS)
        for row in rows:
            numbers = [repr(float(getattr(row, name))) for name in COEFFICIENT_NAMES]
            writer.writerow(
                [f"{row.altitude_km:g}", *numbers, "yes" if row.usable else "no", row.reason]
            )
    return path


def load_wind_coefficients(path: str | Path | None = None) -> list[CoefficientRow]:
    """Read a coefficient CSV (default: the shipped ``wind_coefficients.csv``).

    Returns
    -------
    list of CoefficientRow
        In file order.

    Raises
    ------
    ProblemError
        If the file cannot be read or a field is malformed.
    """
    path = Path(path) if path is not None else data_path(COEFFICIENTS_FILE)
    rows = []
    for where, get in _records(path, _COEFF_COLUMNS, "coefficient file"):
        numbers = [_parse_float(get[n], n, where) for n in ("altitude_km", *COEFFICIENT_NAMES)]
        usable = _parse_yes_no(get["usable"], "usable", where)
        rows.append(CoefficientRow(*numbers, usable=usable, reason=get["reason"]))
    return rows


# ---------------------------------------------------------------------------
# Coefficient models
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class LinearPiece:
    """The coefficients on one segment between corners: value + slope·(h - h_ref).

    Integrators evaluate a segment through its own piece rather than through
    the global interpolant, so that the piecewise-constant ``b1'`` is the
    segment's slope even at the segment's end points (where the global
    function would already have jumped to the next slope).
    """

    h_ref: float
    value: tuple[float, float, float, float]
    slope: tuple[float, float, float, float]

    def coefficients(self, h: float) -> tuple[float, float, float, float]:
        """``(a0, a1, b0, b1)`` at altitude ``h`` (km), extended linearly."""
        d = h - self.h_ref
        v, s = self.value, self.slope
        return (v[0] + s[0] * d, v[1] + s[1] * d, v[2] + s[2] * d, v[3] + s[3] * d)

    def b1_slope(self, h: float) -> float:
        """``db1/dh`` on this segment (per km²)."""
        return self.slope[3]


def _as_output(value: np.ndarray, h) -> float | np.ndarray:
    """A float for scalar input, an array otherwise."""
    return float(value) if np.ndim(h) == 0 else value


class WindModel:
    """Piecewise-linear wind-model coefficients, constant beyond the end corners.

    Parameters
    ----------
    corners : array_like
        Strictly increasing altitudes (km) where the coefficients are given.
    a0, a1, b0, b1 : array_like
        Coefficient values at the corners.

    Notes
    -----
    This is what the REAC's diode function generators do: straight lines
    between break points, flat outside them.  Use :meth:`interim` for the
    report's interim model (the usable Table 1 altitudes 2, 3, 4, 5, 7, 8,
    9 km), or :meth:`from_rows` for any list of :class:`CoefficientRow`.
    """

    def __init__(self, corners, a0, a1, b0, b1):
        self._corners = np.asarray(corners, dtype=float)
        if self._corners.ndim != 1 or self._corners.size < 1:
            raise ProblemError("a wind model needs at least one corner altitude")
        columns = [np.asarray(c, dtype=float) for c in (a0, a1, b0, b1)]
        if any(c.shape != self._corners.shape for c in columns):
            raise ProblemError("each coefficient needs one value per corner altitude")
        self._values = np.array(columns)
        if np.any(np.diff(self._corners) <= 0):
            raise ProblemError("corner altitudes must be strictly increasing")
        if not np.all(np.isfinite(self._values)) or not np.all(np.isfinite(self._corners)):
            raise ProblemError("wind-model corners and coefficients must be finite")
        # Slope of each coefficient on each segment between consecutive corners.
        self._slopes = np.diff(self._values, axis=1) / np.diff(self._corners)

    @classmethod
    def from_rows(cls, rows: Sequence[CoefficientRow]) -> "WindModel":
        """A model over the usable rows of a coefficient table (sorted by altitude)."""
        usable = sorted((r for r in rows if r.usable), key=lambda r: r.altitude_km)
        if not usable:
            raise ProblemError("no usable coefficient rows to build a wind model from")
        columns = {n: [getattr(r, n) for r in usable] for n in COEFFICIENT_NAMES}
        return cls([r.altitude_km for r in usable], **columns)

    @classmethod
    def interim(cls) -> "WindModel":
        """The report's interim wind model, from the shipped coefficient file."""
        return cls.from_rows(load_wind_coefficients())

    @property
    def corners(self) -> np.ndarray:
        """The corner altitudes (km): where the coefficients have kinks."""
        return self._corners.copy()

    def values(self, name: str) -> np.ndarray:
        """The corner values of coefficient ``name`` (``"a0"``, ``"a1"``, ``"b0"``, ``"b1"``)."""
        return self._values[COEFFICIENT_NAMES.index(name)].copy()

    def _interp(self, index: int, h):
        return _as_output(np.interp(h, self._corners, self._values[index]), h)

    def a0(self, h):
        """a0(h) in 1/km² (vectorized over ``h`` in km)."""
        return self._interp(0, h)

    def a1(self, h):
        """a1(h) in 1/km."""
        return self._interp(1, h)

    def b0(self, h):
        """b0(h) in 1/km."""
        return self._interp(2, h)

    def b1(self, h):
        """b1(h) in 1/km."""
        return self._interp(3, h)

    def coefficients(self, h) -> tuple:
        """``(a0, a1, b0, b1)`` at ``h``."""
        return tuple(self._interp(i, h) for i in range(4))

    def b1_slope(self, h):
        """db1/dh (1/km²): piecewise constant, zero beyond the end corners.

        At a corner itself the slope of the segment *above* it is returned
        (right-continuous), the one a forward run leaves the corner on.
        """
        h_arr = np.asarray(h, dtype=float)
        segment = np.searchsorted(self._corners, h_arr, side="right") - 1
        inside = (segment >= 0) & (segment < self._corners.size - 1)
        slopes = np.zeros(h_arr.shape)
        slopes[inside] = self._slopes[3][segment[inside]]
        return _as_output(slopes, h)

    def breakpoints(self, h_from: float, h_to: float) -> np.ndarray:
        """Segment ends from ``h_from`` to ``h_to`` (either direction), corners in between."""
        return span_points(self._corners, h_from, h_to)

    def piece(self, h_mid: float) -> LinearPiece:
        """The linear piece of the segment containing ``h_mid`` (not at a corner)."""
        k = int(np.searchsorted(self._corners, h_mid, side="right")) - 1
        if k < 0 or k >= self._corners.size - 1:
            # Beyond the ends: held constant at the nearest end corner.
            end = 0 if k < 0 else self._corners.size - 1
            return LinearPiece(float(self._corners[end]), tuple(self._values[:, end]), (0.0,) * 4)
        return LinearPiece(
            float(self._corners[k]), tuple(self._values[:, k]), tuple(self._slopes[:, k])
        )

    def pieces(self, h_from: float, h_to: float) -> list[tuple[float, float, LinearPiece]]:
        """``(start, end, piece)`` segments covering ``h_from → h_to``, split at corners."""
        points = self.breakpoints(h_from, h_to)
        return [
            (float(a), float(b), self.piece(0.5 * (a + b))) for a, b in zip(points[:-1], points[1:])
        ]

    def __repr__(self) -> str:
        return f"WindModel(corners={self._corners.tolist()})"


if __name__ == "__main__":  # regenerate the shipped coefficient file
    print(write_wind_coefficients())
