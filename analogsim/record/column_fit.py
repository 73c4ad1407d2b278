"""How likely a printed column is under an ensemble of emulated machines, and the
maximum-likelihood setting error with its confidence interval.

One column (one frequency's set-up) is a vector of readings, ``(Hr, Hi)`` at
every altitude of the column; every member of an ensemble gives one such
vector (the same machine frozen at each altitude).  At each setting error
``sigma`` of a grid, the members' vectors are taken as normally distributed
with their own mean and covariance, widened by the rounding of the printed
digits (a printed value is uniform within half a unit of its last digit), and
the log-likelihood of the printed column is that normal density at it.  The
estimate is the maximum of a smooth interpolant of the log-likelihood over
``log sigma``; the interval is where it stays within ``chi2(1).ppf(level)/2``
of the maximum (the likelihood-ratio interval).
"""

from __future__ import annotations

from decimal import Decimal, InvalidOperation

import numpy as np
from scipy import optimize, stats
from scipy.interpolate import CubicSpline

__all__ = ["printed_variance", "log_likelihood", "mahalanobis", "fit_sigma", "LEVEL"]

#: Confidence level of the interval on the setting error.
LEVEL = 0.95


def printed_variance(text: str) -> float:
    """The variance of a value known only to its printed digits: uniform within
    half a unit of the last digit (``"0.0015"``: ±0.00005)."""
    try:
        exponent = Decimal(text.strip()).as_tuple().exponent
    except InvalidOperation:
        raise ValueError(f"not a printed number: {text!r}") from None
    unit = 10.0 ** int(exponent)
    return unit * unit / 12.0


def _covariance(samples: np.ndarray, rounding: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and predictive covariance of a new draw: the members' covariance times
    ``1 + 1/K`` (the mean is itself estimated from them), plus the rounding."""
    k = samples.shape[0]
    mean = samples.mean(axis=0)
    cov = np.cov(samples, rowvar=False, ddof=1).reshape(samples.shape[1], -1) if k > 1 else np.zeros((mean.size,) * 2)
    return mean, cov * (1.0 + 1.0 / k) + np.diag(rounding)


def log_likelihood(samples: np.ndarray, observed: np.ndarray, rounding: np.ndarray) -> float:
    """The log-density of ``observed`` under the normal distribution of ``samples``
    (members × readings), widened by the printed rounding ``rounding`` (variances)."""
    samples = np.asarray(samples, dtype=float)
    if samples.shape[0] < 2:
        return float("nan")
    mean, cov = _covariance(samples, np.asarray(rounding, dtype=float))
    return float(stats.multivariate_normal(mean, cov, allow_singular=False).logpdf(np.asarray(observed, dtype=float)))


def mahalanobis(samples: np.ndarray, observed: np.ndarray, rounding: np.ndarray) -> float | None:
    """The standardized distance of ``observed`` from the samples' distribution
    (rounding included); None without two samples."""
    samples = np.asarray(samples, dtype=float)
    if samples.shape[0] < 2:
        return None
    mean, cov = _covariance(samples, np.asarray(rounding, dtype=float))
    d = np.asarray(observed, dtype=float) - mean
    return float(np.sqrt(d @ np.linalg.solve(cov, d)))


#: Grid points whose log-likelihood lies more than this below the best are left out of the
#: interpolant (the steep tail of a poor fit says nothing about where the maximum is).
TAIL = 30.0


def _curve(g: np.ndarray, ll: np.ndarray):
    """A smooth interpolant of ``ll`` over ``g``: a cubic spline, a parabola through three points."""
    if g.size >= 4:
        return CubicSpline(g, ll)
    return np.poly1d(np.polyfit(g, ll, 2))


def fit_sigma(grid, loglik, level: float = LEVEL) -> dict:
    """The maximum-likelihood ``sigma`` from log-likelihoods on a grid, and its interval.

    Returns ``sigma``, ``low``, ``high`` (None where the interval runs past the end
    of the grid), ``level``, ``log_likelihood`` at the maximum and ``at_edge``
    (the maximum lies at an end of the grid: the estimate is a bound)."""
    grid, loglik = np.asarray(grid, dtype=float), np.asarray(loglik, dtype=float)
    keep = np.isfinite(loglik) & (grid > 0)
    g, ll = np.log(grid[keep]), loglik[keep]
    empty = {"sigma": None, "low": None, "high": None, "level": level, "log_likelihood": None, "at_edge": None}
    if g.size < 3:
        return empty
    best = int(np.argmax(ll))
    a, b = best, best  # the run of points around the best that are not in the tail
    while a > 0 and ll[a - 1] > ll[best] - TAIL:
        a -= 1
    while b < g.size - 1 and ll[b + 1] > ll[best] - TAIL:
        b += 1
    a, b = max(0, min(a, best - 1)), min(g.size - 1, max(b, best + 1))
    g, ll, best = g[a : b + 1], ll[a : b + 1], best - a
    curve = _curve(g, ll)
    lo, hi = g[max(best - 1, 0)], g[min(best + 1, g.size - 1)]
    found = optimize.minimize_scalar(lambda v: -float(curve(v)), bounds=(lo, hi), method="bounded",
                                     options={"xatol": 1e-6})
    top = float(found.x) if -found.fun >= ll[best] else float(g[best])
    peak = float(curve(top))
    drop = stats.chi2.ppf(level, 1) / 2.0

    def target(v):
        return float(curve(v)) - (peak - drop)

    def bound(points) -> float | None:
        """Where the curve first falls below the cut, walking from the top over ``points``."""
        last = top
        for v in points:
            if target(v) < 0:
                return float(np.exp(optimize.brentq(target, min(last, v), max(last, v))))
            last = v
        return None

    edge = a == 0 and best == 0 or (b == keep.sum() - 1 and best == g.size - 1)
    return {
        "sigma": float(np.exp(top)),
        "low": bound(g[g < top][::-1]),
        "high": bound(g[g > top]),
        "level": level,
        "log_likelihood": peak,
        "at_edge": bool(edge),
    }
