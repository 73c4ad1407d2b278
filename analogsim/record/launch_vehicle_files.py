"""The launch-vehicle files beside the boards, generated from the reconstruction.

The report's § V system, set up for the emulated machine:

* ``launch_vehicle_coefficients.csv`` -- every coefficient of (45), (46) and
  (48) as a function of flight time, sampled from the reconstruction
  (:mod:`analogsim.record.launch_vehicle_model`) every :data:`STEP` s, at the
  noise start, and at every time where a coefficient has a kink (the wind
  table's corner altitudes, the tropopause, the design wind's peak).  The
  wind filter's ``wb2`` jumps at the corners (``db1/dh`` does); each jump is a
  straight step over :data:`JUMP` s just below its corner.
* ``launch_vehicle_forward.problem`` -- (45)-(46) driven by the design wind,
  40-90 s, with the bending moment an ``output``; scaled by
  :func:`~analogsim.scaling.scaler.scale_problem` into
  ``launch_vehicle_forward.board``.
* ``launch_vehicle_combined.problem`` -- (48): the vehicle with the wind
  filter appended, driven by unit white noise ``x`` in time from the noise
  start; the source of the adjoint.
* ``launch_vehicle_adjoint.problem`` and ``launch_vehicle_adjoint.board`` --
  its adjoint for the output BM (:mod:`analogsim.analysis.output_adjoint`):
  one run per flight time ``t1`` (a board param) gives the weighting function
  and the variance of BM at ``t1``.

Regenerate with ``python -m analogsim.record.launch_vehicle_files`` (after
changing the parameter file); a test keeps the shipped files in step.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from ..netlist.writer import format_number
from ..io.output import write_text
from ..io.resources import patchboards_dir
from .launch_vehicle_model import (
    TROPOPAUSE_M,
    VehicleConstants,
    VehicleData,
    climb_rate,
    design_wind,
    flight_state,
    fly_ascent,
    load_vehicle_data,
    pitch_rows,
    wind_in_time,
)
from .wind_model import WindModel

__all__ = [
    "COEFFICIENTS_FILE", "FORWARD_PROBLEM", "FORWARD_BOARD", "COMBINED_PROBLEM", "ADJOINT_PROBLEM", "ADJOINT_BOARD",
    "STEP", "JUMP", "COLUMNS", "coefficient_rows", "coefficients_text", "forward_problem_text",
    "combined_problem_text", "generate", "write_files", "stale_files", "texts_agree", "LINE_TOLERANCE", "shipped_adjoint_maxima",
]

COEFFICIENTS_FILE = "launch_vehicle_coefficients.csv"
FORWARD_PROBLEM = "launch_vehicle_forward.problem"
FORWARD_BOARD = "launch_vehicle_forward.board"
COMBINED_PROBLEM = "launch_vehicle_combined.problem"
ADJOINT_PROBLEM = "launch_vehicle_adjoint.problem"
ADJOINT_BOARD = "launch_vehicle_adjoint.board"
#: Sample spacing of the coefficient tables, s.
STEP = 1.0
#: Width of the straight step that stands for a jump of wb2 (s).
JUMP = 1e-6

#: column -> (unit, meaning)
COLUMNS: dict[str, tuple[str, str]] = {
    "t_s": ("s", "flight time"),
    "h_km": ("km", "altitude"),
    "v_mps": ("m/s", "speed"),
    "q_pa": ("Pa", "dynamic pressure Q"),
    "a11": ("1/s", "p' = a11 p + a12 phi + a13 r + c1 vw"),
    "a12": ("1/s^2", ""),
    "a13": ("rad/m/s", ""),
    "c1": ("rad/m/s", "c1 = -a13"),
    "a31": ("m/s", "r' = a31 p + a32 phi + a33 r + c2 vw"),
    "a32": ("m/s^2", ""),
    "a33": ("1/s", ""),
    "c2": ("1/s", "c2 = a34 = -a33"),
    "a61": ("N*m*s", "BM = a61 p + a62 phi + a63 r + a64 vw"),
    "a62": ("N*m", ""),
    "a63": ("N*s", ""),
    "a64": ("N*s", "the wind's own term of the angle of attack, M'alpha/v"),
    "vw": ("m/s", "the design wind (stand-in) at h(t)"),
    "wa0": ("1/s^2", "wind filter in time: s1' = s2 + wb1 w, s2' = -wa0 s1 - wa1 s2 + wb2 w"),
    "wa1": ("1/s", ""),
    "wb1": ("m/s^1.5", "(w unit white noise in time)"),
    "wb2": ("m/s^2.5", ""),
}


def _special_times(ascent, model, data: VehicleData, t_lo: float, t_hi: float) -> tuple[list[float], list[float]]:
    """(jump times: the wind corners, kink times: the tropopause and the wind's peak) inside (t_lo, t_hi)."""
    def inside(hm):
        if not ascent.h[0] <= hm <= ascent.h[-1]:
            return None
        t = ascent.time_at_altitude(hm)
        return t if t_lo < t < t_hi else None

    jumps = [t for c in model.corners if (t := inside(1000.0 * float(c))) is not None]
    kinks = [t for hm in (TROPOPAUSE_M, 1000.0 * data["design_wind_peak_km"]) if (t := inside(hm)) is not None]
    return jumps, kinks


def coefficient_rows(data: VehicleData | None = None, ascent=None, model=None) -> list[dict[str, float]]:
    """The rows of :data:`COEFFICIENTS_FILE` (one dict per time, keys :data:`COLUMNS`)."""
    data = data or load_vehicle_data()
    ascent = ascent or fly_ascent(data)
    model = model or WindModel.interim()
    k = VehicleConstants.of(data)
    scale = data["wind_model_scale"]
    t_lo = ascent.time_at_altitude(1000.0 * data["noise_start_km"])
    t_hi = data["time_end_s"]
    jumps, kinks = _special_times(ascent, model, data, t_lo, t_hi)
    grid = {float(t): 0.0 for t in np.arange(math.ceil(t_lo), math.floor(t_hi) + 1e-9, STEP) if t_lo < t <= t_hi}
    grid[t_lo] = +1.0
    grid[t_hi] = 0.0
    for t in kinks:
        grid[t] = 0.0
    for t in jumps:
        grid[t] = +1.0  # the corner itself: the segment above
        grid[t - JUMP] = -1.0  # just below it: the segment below
    rows = []
    for t in sorted(grid):
        side = grid[t]
        h, v, g = (float(x) for x in ascent.state(t))
        f = flight_state(k, t, h, v, g)
        r = pitch_rows(k, f.m, f.thrust, f.drag, f.q, v)
        hk = h / 1000.0
        piece = model.piece(hk + 1e-7 * side)  # at a corner: the segment above; just below it: the one below
        rate, accel = climb_rate(f, v, g)
        w = wind_in_time(piece, hk, rate / 1000.0, accel / 1000.0, scale)
        rows.append({
            "t_s": t, "h_km": hk, "v_mps": v, "q_pa": f.q,
            "a11": r.a11, "a12": r.a12, "a13": r.a13, "c1": r.c1, "a31": r.a31, "a32": r.a32, "a33": r.a33,
            "c2": r.c2, "a61": r.a61, "a62": r.a62, "a63": r.a63, "a64": r.a64, "vw": design_wind(data, h),
            "wa0": w[0], "wa1": w[1], "wb1": w[2], "wb2": w[3],
        })
    return rows


def coefficients_text(data: VehicleData | None = None, ascent=None, model=None) -> str:
    """The text of :data:`COEFFICIENTS_FILE`."""
    data = data or load_vehicle_data()
    rows = coefficient_rows(data, ascent, model)
    out = io.StringIO()
    comment = [
        f"Coefficients of the report's (45), (46) and (48) against flight time: {data.name}.",
        "A RECONSTRUCTION: the report gives no vehicle data; see docs/launch-vehicle.md and",
        f"{Path(data.path).name} for every value, sourced or assumed.  Sampled every {STEP:g} s from the noise start",
        f"(the vehicle passes {data['noise_start_km']:g} km) to {data['time_end_s']:g} s, and at every kink (wind-table corners,",
        f"tropopause, design-wind peak); wb2 jumps at the wind corners (a step over {JUMP:g} s below each).",
        "Generated by analogsim.record.launch_vehicle_files; do not edit by hand.",
        "Units: " + "; ".join(f"{c} {u}" for c, (u, _) in COLUMNS.items()) + ".",
    ]
    for line in comment:
        out.write(f"# {line}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(list(COLUMNS))
    for row in rows:
        writer.writerow([format_number(row[c]) for c in COLUMNS])
    return out.getvalue()


_VEHICLE_TABLES = ("a11", "a12", "a13", "c1", "a31", "a32", "a33", "c2", "a61", "a62", "a63", "a64")


def _table_lines(names) -> list[str]:
    return [f"table {n} file={COEFFICIENTS_FILE} x=t_s y={n} unit={COLUMNS[n][0]}" for n in names]


def _header(data: VehicleData, what: list[str]) -> list[str]:
    return [
        *(f"# {line}" for line in what),
        "#",
        f"# Parameter set: {data.name} -- a RECONSTRUCTION: the report gives no vehicle",
        f"# data; {len(data.assumed())} of {len(data.entries)} values in {Path(data.path).name} are assumptions (docs/launch-vehicle.md).",
        f"# The coefficient tables ({COEFFICIENTS_FILE}) are sampled from it; generated by",
        "# analogsim.record.launch_vehicle_files -- regenerate rather than edit.",
    ]


def forward_problem_text(data: VehicleData, maxima: dict[str, float] | None = None) -> str:
    """(45)-(46) driven by the design wind, with the bending moment an output."""
    maxima = maxima or {}

    def mx(name: str) -> str:
        return f" max={format_number(maxima[name])}" if name in maxima else ""

    lines = _header(data, [
        "The rigid-body pitch plane of the launch-vehicle report, (45)-(46), driven by a deterministic wind:",
        "",
        "  p'   = a11 p + a12 phi + a13 r + c1 vw      (pitch acceleration; attitude, rate control)",
        "  phi' = p",
        "  r'   = a31 p + a32 phi + a33 r + c2 vw      (lateral acceleration)",
        "  BM   = a61 p + a62 phi + a63 r + a64 vw     (bending moment at station 25, (46), an output)",
        "",
        "vw(t) is the stand-in design wind (a triangle in altitude, for the MSFC 95% speed / 99% shear",
        "profile) at the reconstructed ascent's altitude; the vehicle starts at rest at 40 s.",
        "Maxima: the exact solution's peaks times 1.25, rounded up to 1, 2, 2.5, 5 x 10^n.",
    ])
    lines += [
        "",
        "title Saturn V-class pitch plane (45)-(46) in the design wind (reconstruction)",
        "",
        f"independent t unit=s from={format_number(data['time_start_s'])} to={format_number(data['time_end_s'])}",
        "",
        *_table_lines([*_VEHICLE_TABLES, "vw"]),
        "",
        f"var p unit=rad/s{mx('p')}",
        f"var phi unit=rad{mx('phi')}",
        f"var r unit=m/s{mx('r')}",
        "",
        "eq p' = a11(t)*p + a12(t)*phi + a13(t)*r + c1(t)*vw(t)",
        "eq phi' = p",
        "eq r' = a31(t)*p + a32(t)*phi + a33(t)*r + c2(t)*vw(t)",
        "",
        f"output BM = a61(t)*p + a62(t)*phi + a63(t)*r + a64(t)*vw(t) unit=N*m{mx('BM')}",
    ]
    return "\n".join(lines) + "\n"


def combined_problem_text(data: VehicleData, t_start: float) -> str:
    """(48): the vehicle with the wind filter appended, driven by unit white noise ``x``."""
    lines = _header(data, [
        "The combined system (48) of the launch-vehicle report: the pitch plane (45) with the interim wind",
        "filter appended, the filter converted from altitude to flight time (docs/launch-vehicle.md, the chain rule):",
        "",
        "  p'   = a11 p + a12 phi + a13 r + c1 vw",
        "  phi' = p",
        "  r'   = a31 p + a32 phi + a33 r + c2 vw",
        "  vw'  = s2 + wb1 x                 (vw = s1, the wind, m/s)",
        "  s2'  = -wa0 vw - wa1 s2 + wb2 x",
        "  BM   = a61 p + a62 phi + a63 r + a64 vw",
        "",
        "x is unit white noise in time (unit white noise per km of altitude is x/sqrt(dh/dt), dh/dt in km/s),",
        f"switched on with everything at rest where the vehicle passes {data['noise_start_km']:g} km.  Its values are",
        "not used: the adjoint is generated from this file,",
        "",
        "  analogsim.analysis.output_adjoint.output_adjoint_problem(problem, 'x', 'BM')",
        "",
        f"which writes {ADJOINT_PROBLEM} and {ADJOINT_BOARD}.",
    ])
    lines += [
        "",
        "title Saturn V-class pitch plane with the interim wind filter appended, (48) (reconstruction)",
        "",
        f"independent t unit=s from={format_number(t_start)} to={format_number(data['time_end_s'])}",
        "",
        *_table_lines([*_VEHICLE_TABLES, "wa0", "wa1", "wb1", "wb2"]),
        "function x(t) = 0                 # the white-noise input: a placeholder, not used by the adjoint",
        "",
        "var p unit=rad/s",
        "var phi unit=rad",
        "var r unit=m/s",
        "var vw unit=m/s",
        "var s2 unit=m/s^2",
        "",
        "eq p' = a11(t)*p + a12(t)*phi + a13(t)*r + c1(t)*vw",
        "eq phi' = p",
        "eq r' = a31(t)*p + a32(t)*phi + a33(t)*r + c2(t)*vw",
        "eq vw' = s2 + wb1(t)*x(t)",
        "eq s2' = -wa0(t)*vw - wa1(t)*s2 + wb2(t)*x(t)",
        "",
        "output BM = a61(t)*p + a62(t)*phi + a63(t)*r + a64(t)*vw unit=N*m",
    ]
    return "\n".join(lines) + "\n"


def _board_header(board_text: str, data: VehicleData) -> str:
    """A generated board with the parameter set named at its top."""
    note = (f"# Parameter set: {data.name} -- a RECONSTRUCTION: the report gives no vehicle data\n"
            "# (docs/launch-vehicle.md).  Generated by analogsim.record.launch_vehicle_files; regenerate, do not edit.\n")
    return note + board_text


def generate(folder: str | Path, data: VehicleData | None = None, adjoint_maxima: dict | None = None) -> dict[str, str]:
    """Write every launch-vehicle file into ``folder`` (in dependency order); returns ``{name: text}``.

    ``adjoint_maxima`` (see :func:`shipped_adjoint_maxima`) skips the adjoint's
    estimate runs, which take minutes."""
    from ..analysis.output_adjoint import output_adjoint_problem
    from ..problem import load_problem, parse_problem, solve_exact
    from ..analysis.maxima import MARGIN, nice_ceiling
    from ..scaling.adjoint_board import output_adjoint_board
    from ..scaling.scaler import scale_problem

    folder = Path(folder)
    data = data or load_vehicle_data()
    ascent = fly_ascent(data)
    model = WindModel.interim()
    texts: dict[str, str] = {}

    def put(name: str, text: str) -> None:
        write_text(folder / name, text)
        texts[name] = text

    put(COEFFICIENTS_FILE, coefficients_text(data, ascent, model))
    draft = parse_problem(forward_problem_text(data), str(folder / FORWARD_PROBLEM))
    exact = solve_exact(draft, t_eval=np.linspace(draft.independent.start, draft.independent.stop, 2001))
    maxima = {n: nice_ceiling(MARGIN * float(np.max(np.abs(exact.traces[n])))) for n in ("p", "phi", "r", "BM")}
    put(FORWARD_PROBLEM, forward_problem_text(data, maxima))
    scaled = scale_problem(load_problem(folder / FORWARD_PROBLEM), problem_ref=FORWARD_PROBLEM)
    put(FORWARD_BOARD, _board_header(scaled.text, data))
    t_start = ascent.time_at_altitude(1000.0 * data["noise_start_km"])
    put(COMBINED_PROBLEM, combined_problem_text(data, t_start))
    combined = load_problem(folder / COMBINED_PROBLEM)
    adjoint = output_adjoint_problem(combined, "x", "BM", path=str(folder / ADJOINT_PROBLEM), maxima=adjoint_maxima)
    put(ADJOINT_PROBLEM, adjoint.text)
    board = output_adjoint_board(adjoint, problem_ref=ADJOINT_PROBLEM)
    put(ADJOINT_BOARD, _board_header(board.text, data))
    return texts


def write_files(folder: str | Path | None = None) -> list[Path]:
    """Regenerate the shipped files (default: the patchboards folder)."""
    folder = Path(folder or patchboards_dir())
    return [folder / name for name in generate(folder)]


def shipped_adjoint_maxima(folder: str | Path | None = None) -> dict[str, float]:
    """The maxima of the shipped adjoint: its problem's ``max=`` values and the board's g full scale."""
    from ..analysis.output_adjoint import maxima_of
    from ..netlist import load_board
    from ..problem import load_problem

    folder = Path(folder or patchboards_dir())
    board = load_board(folder / ADJOINT_BOARD)
    g = next(abs(ch.scale) for ch in board.channels if ch.name == "g")
    return maxima_of(load_problem(folder / ADJOINT_PROBLEM), g)


#: How far a number of a shipped file may lie from the regenerated one, as a
#: fraction of the largest number on its line.  The reconstruction is solved
#: to ~1e-13, but floating-point library code differs between processors in
#: the last digits, and the hinge sums amplify that: each :data:`JUMP` is a
#: slope over 1 us, so its two hinge coefficients carry the last digits of
#: the table values times 1e6 (seen between two machines: 2.3e-4 of one
#: coefficient, 1.2e-6 of the largest number on its line; the params they
#: sum to agreed within 5e-11).  1e-5 is ten times finer than a REAC pot can
#: be set, so a change anyone could see in a run still counts as stale.
LINE_TOLERANCE = 1e-5

# A number standing alone: not the digits inside a name such as ``a61_t1``.
_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")


def texts_agree(shipped: str, fresh: str, tolerance: float = LINE_TOLERANCE) -> bool:
    """Whether two generated texts say the same: identical words, and each
    number within ``tolerance`` of the largest number on its line."""
    old_lines, new_lines = shipped.splitlines(), fresh.splitlines()
    if len(old_lines) != len(new_lines):
        return False
    for old, new in zip(old_lines, new_lines):
        if old == new:
            continue
        if _NUMBER.sub("#", old) != _NUMBER.sub("#", new):
            return False
        a = np.array([float(x) for x in _NUMBER.findall(old)])
        b = np.array([float(x) for x in _NUMBER.findall(new)])
        scale = max(np.max(np.abs(a)), np.max(np.abs(b)))
        if np.max(np.abs(a - b)) > tolerance * scale:
            return False
    return True


def stale_files(folder: str | Path | None = None, scratch: str | Path | None = None,
                estimate: bool = False) -> list[str]:
    """Names of the shipped files that differ from what the reconstruction generates now.

    Differ means other words, or a number further than :data:`LINE_TOLERANCE`
    from the regenerated one (see there for why not byte for byte).  Without
    ``estimate`` the adjoint keeps the shipped maxima (the check then takes
    seconds, not minutes); with it they are estimated afresh."""
    import tempfile

    folder = Path(folder or patchboards_dir())
    maxima = None if estimate else shipped_adjoint_maxima(folder)
    with tempfile.TemporaryDirectory(dir=scratch) as tmp:
        fresh = generate(tmp, adjoint_maxima=maxima)
    return [name for name, text in fresh.items()
            if not (folder / name).is_file() or not texts_agree((folder / name).read_text(encoding="utf-8"), text)]


if __name__ == "__main__":  # regenerate the files beside the boards
    for p in write_files():
        print(f"wrote {p}")
