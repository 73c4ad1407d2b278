"""The wind shaping filter's boards: their files, settings, and the two data
files beside them.

``patchboards/wind_filter_forward.board`` realizes the filter (2) in the
state-space form derived in docs/adjoint.md (no differentiator), driven by a noise
generator; ``patchboards/wind_filter_adjoint.board`` is its adjoint, written
by ``analogsim adjoint`` from ``wind_filter_forward.problem``.

Two CSV files sit beside them, both generated here (a test keeps them equal
to what this module writes):

* ``wind_b1_slope.csv`` -- ``b1'(h)``, the slope of the piecewise-linear
  ``b1`` table: constant on each segment, zero beyond the ends.  A table is
  piecewise linear, so each jump is a straight step over
  :data:`SLOPE_STEP` km just below the corner (the value at a corner is the
  slope of the segment above it, as :meth:`WindModel.b1_slope` has it).
  The step changes σ² by less than 1e-6 relative.
* ``wind_filter_noise.csv`` -- the record of the forward board's noise
  generator (seed :data:`SEED`) in problem units, one row per sample, so that
  the forward problem is driven by exactly the input the board sees and
  ``analogsim check`` can compare the two.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..elements.noise import NoiseSource
from ..netlist.writer import format_number
from ..io.output import open_replacing
from ..io.resources import patchboards_dir
from .wind_model import WindModel

__all__ = [
    "FORWARD_BOARD",
    "FORWARD_PROBLEM",
    "ADJOINT_BOARD",
    "ADJOINT_PROBLEM",
    "SLOPE_FILE",
    "NOISE_FILE",
    "H0",
    "H1",
    "PER_SECOND",
    "XM",
    "DT",
    "SEED",
    "SLOPE_STEP",
    "noise_source",
    "slope_rows",
    "noise_rows",
    "write_data_files",
    "coefficient_model",
]

FORWARD_BOARD = "wind_filter_forward.board"
FORWARD_PROBLEM = "wind_filter_forward.problem"
ADJOINT_BOARD = "wind_filter_adjoint.board"
ADJOINT_PROBLEM = "wind_filter_adjoint.problem"
SLOPE_FILE = "wind_b1_slope.csv"
NOISE_FILE = "wind_filter_noise.csv"

#: The noise is switched on at H0 (zero state); the boards cover H0 to H1, km.
H0, H1 = 2.0, 9.0
#: Time scale of both boards: km of altitude per machine second.
PER_SECOND = 1.0
#: Problem units of the white noise x per machine unit of the noise generator's output.
XM = 100.0
#: The noise generator's sample spacing, machine seconds (0.01 km of altitude).
DT = 0.01
#: The forward board's seed (the record in wind_filter_noise.csv).
SEED = 1
#: Width of the straight step that stands for each jump of b1', km.
SLOPE_STEP = 1e-6


def coefficient_model() -> WindModel:
    """The interim coefficients (the usable rows the boards' ``wind_coefficients.csv`` copies)."""
    return WindModel.interim()


def noise_source() -> NoiseSource:
    """The forward board's noise generator: unit white noise per km, in machine units.

    ``E[x(h) x(h')] = δ(h - h')`` with ``x = XM · out`` and ``h = H0 + PER_SECOND · t``
    needs ``q = 1 / (PER_SECOND · XM²)`` machine units² · s.
    """
    return NoiseSource(1.0 / (PER_SECOND * XM**2), DT, SEED)


def slope_rows(model: WindModel) -> list[tuple[float, float]]:
    """``(altitude_km, b1')`` points of the stepped slope table."""
    corners = model.corners
    slopes = np.diff(model.values("b1")) / np.diff(corners)
    values = [0.0, *slopes, 0.0]  # below the first corner, each segment, above the last
    rows = []
    for i, c in enumerate(corners):
        rows.append((float(c) - SLOPE_STEP, float(values[i])))
        rows.append((float(c), float(values[i + 1])))
    return rows


def noise_rows(until: float = H1 - H0) -> list[tuple[float, float]]:
    """``(altitude_km, x)`` of the forward board's noise record at every sample instant."""
    source = noise_source()
    k = np.arange(int(round(until / DT)) + 1)
    t = k * DT
    x = XM * source(t)
    return [(H0 + PER_SECOND * float(tt), float(v)) for tt, v in zip(t, x)]


def _write(path: Path, header: list[str], comment: list[str], rows) -> None:
    with open_replacing(path, "w", newline="", encoding="utf-8") as stream:
        for line in comment:
            stream.write(f"# {line}\n")
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(header)
        for row in rows:
            writer.writerow([format_number(v) for v in row])


def write_data_files(folder: str | Path | None = None) -> list[Path]:
    """Write ``wind_b1_slope.csv`` and ``wind_filter_noise.csv`` into ``folder`` (default: the patchboards)."""
    folder = Path(folder or patchboards_dir())
    model = coefficient_model()
    slope, noise = folder / SLOPE_FILE, folder / NOISE_FILE
    _write(
        slope,
        ["altitude_km", "b1_slope"],
        [
            "b1'(h), 1/km^2: the slope of the b1 table of wind_coefficients.csv, constant on each segment and",
            "zero beyond the ends; each jump is a straight step over 1e-6 km just below its corner (a table is",
            "piecewise linear).  Generated by analogsim.record.wind_filter.write_data_files.",
        ],
        slope_rows(model),
    )
    q = 1.0 / (PER_SECOND * XM**2)
    _write(
        noise,
        ["altitude_km", "x"],
        [
            f"The record of the noise generator of wind_filter_forward.board (seed {SEED}, q = {q:g} machine units^2 s,",
            f"dt = {DT:g} s), in problem units: x = {XM:g} x (machine units) at h = {H0:g} km + {PER_SECOND:g} km/s * t,",
            "unit white noise per km (E[x(h) x(h')] = delta(h - h')) band-limited by the straight-line interpolation",
            "between samples.  Generated by analogsim.record.wind_filter.write_data_files.",
        ],
        noise_rows(),
    )
    return [slope, noise]


if __name__ == "__main__":  # regenerate the data files beside the boards
    for p in write_data_files():
        print(f"wrote {p}")
    print(f"(sample rms {math.sqrt(noise_source().q / DT):g} machine units)")
