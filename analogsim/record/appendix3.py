"""Appendix III of the launch-vehicle report: the best-fit basis ``psi1``,
``psi2`` of the wind covariance ``R(h, tau)``, and what its frequency says
about the constant-coefficient filter the appendix prints.

The appendix expands ``R(h, tau) = psi1(tau) phi1(h) + psi2(tau) phi2(h)`` with
``phi1(t) = exp(-0.2 t/19000) sin(pi t/19000)`` (``t`` in metres) and ``phi2``
its companion, homogeneous solutions of ``y'' + a1 y' + a0 y = 0``.  Such a
solution ``exp(-alpha t) sin(beta t)`` has ``a1 = 2 alpha`` and
``a0 = alpha² + beta²``; the appendix prints ``a1 = .021`` and ``a0 = .00684``.
:func:`a0_check` sets the printed values beside those the ``phi`` functions
imply and beside the frequency of the shipped ``psi`` table itself.
"""

from __future__ import annotations

import csv
import math

import numpy as np
from scipy.optimize import curve_fit

from ..io.resources import data_path

__all__ = ["PSI_FILE", "PRINTED_A0", "PRINTED_A1", "PHI_DECAY", "PHI_FREQUENCY", "load_psi", "psi_frequencies", "a0_check"]

#: The shipped table (package data).
PSI_FILE = "appendix3_psi.csv"
#: The coefficients the appendix prints: a0 per km², a1 per km.
PRINTED_A0 = 0.00684
PRINTED_A1 = 0.021
#: The phi functions' decay and frequency as printed, per metre.
PHI_DECAY = 0.2 / 19000.0
PHI_FREQUENCY = math.pi / 19000.0


def load_psi(path=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The table: ``tau`` (metres), ``psi1``, ``psi2``."""
    with open(path or data_path(PSI_FILE), encoding="utf-8") as stream:
        rows = list(csv.DictReader(line for line in stream if not line.startswith("#")))
    return tuple(np.array([float(r[k]) for r in rows]) for k in ("tau_m", "psi1", "psi2"))


def _damped(t, amplitude, growth, frequency, phase):
    return amplitude * np.exp(growth * t) * np.sin(frequency * t + phase)


def psi_frequencies() -> dict[str, dict[str, float]]:
    """Each column fitted by ``A exp(g tau) sin(w tau + p)`` (least squares): its
    frequency ``w`` per km, ``w`` over the phi functions' ``pi/19`` per km, and the rms residual."""
    tau, *columns = load_psi()
    km = tau / 1000.0
    out = {}
    for name, y, phase in (("psi1", columns[0], 0.0), ("psi2", columns[1], math.pi / 2)):
        guess = (float(np.max(np.abs(y))), 0.0, PHI_FREQUENCY * 1000.0, phase)
        (amplitude, growth, frequency, p), _ = curve_fit(_damped, km, y, p0=guess, maxfev=20000)
        residual = y - _damped(km, amplitude, growth, frequency, p)
        out[name] = {
            "frequency_per_km": float(frequency),
            "over_phi_frequency": float(frequency / (PHI_FREQUENCY * 1000.0)),
            "rms_residual": float(np.sqrt(np.mean(residual**2))),
        }
    return out


def a0_check() -> dict:
    """The printed ``a0``, ``a1`` beside what the phi functions (and the psi table's own
    frequency) imply, per km² and per km."""
    alpha, beta = PHI_DECAY * 1000.0, PHI_FREQUENCY * 1000.0  # per km
    psi = psi_frequencies()
    return {
        "a0_printed": PRINTED_A0,
        "a1_printed": PRINTED_A1,
        "a0_from_phi": alpha**2 + beta**2,
        "a1_from_phi": 2.0 * alpha,
        "a0_from_psi": {name: alpha**2 + f["frequency_per_km"] ** 2 for name, f in psi.items()},
        "psi_fit": psi,
        # what frequency the printed a0 stands for, against the phi functions'
        "printed_a0_frequency_over_phi": math.sqrt(max(PRINTED_A0 - alpha**2, 0.0)) / beta,
    }
