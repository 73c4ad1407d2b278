"""``reproduce wind-variance``: the nonstationary variance of the wind filter
by the adjoint method on the emulated machine, beside three references.

The report's central method (its section II-2; docs/adjoint.md): the
variance of the shaping filter's output at altitude ``h1`` is one run of
the *adjoint* board -- machine time forward, altitude backwards from ``h1``,
``g(h1, τ) = λ·B`` squared and integrated -- instead of an ensemble of
forward runs.  For ``h1`` every 0.5 km from 2.5 to 9 km (noise switched on
at 2 km, the filter at rest) this runs ``patchboards/wind_filter_adjoint.board``
once per ``h1`` and sets its σ² beside

* (a) **Lyapunov**: ``P' = AP + PAᵀ + BBᵀ``, ``P(2 km) = 0``, solved by the
  exact digital solver (:func:`analogsim.analysis.variance.lyapunov_variance`);
* (b) **Monte Carlo**: an ensemble of the forward board
  (``patchboards/wind_filter_forward.board``, driven by its noise generator),
  all members in one vectorized solve, with the two-sided 99% χ² band of the
  sample variance;
* (c) the **weighting function integrated digitally**
  (:func:`analogsim.analysis.variance.adjoint_variance`).

The covariance ``R(h1, h2)`` comes from two adjoint runs, as the report
describes: the first (at the higher altitude) records ``g(h1, τ)``, which a
function generator plays back, by altitude, during the second, where a
multiplier and an integrator form ``∫ g(h1, τ) g(h2, τ) dτ``
(:func:`analogsim.scaling.adjoint_board.with_playback`); it is set beside
:func:`lyapunov_covariance`.
"""

from __future__ import annotations

import numpy as np

from ..analysis.variance import adjoint_covariance, adjoint_variance, lyapunov_covariance, lyapunov_variance
from ..compile import compile_board
from ..runtime.ensemble import run_ensemble
from ..netlist import load_board
from ..io.resources import patchboards_dir
from ..scaling.adjoint_board import with_playback
from . import Reproduction
from .wind_filter import ADJOINT_BOARD, DT, FORWARD_BOARD, H0, SEED, XM
from .wind_model import WindModel

NAME = "wind-variance"
TITLE = "Nonstationary variance of the wind filter: adjoint runs on the emulated machine vs Lyapunov and Monte Carlo"

#: Output altitudes, km: every 0.5 km from 2.5 to 9 (5, 7 and 9 among them).
GRID = tuple(float(h) for h in np.arange(2.5, 9.0001, 0.5))
#: Members of the Monte Carlo ensemble of the forward board.
MEMBERS = 2000
#: Two-sided level of the Monte Carlo band.
CONFIDENCE = 0.99
#: Pass marks: adjoint vs Lyapunov (%), covariance vs Lyapunov (%), share of grid points inside the Monte Carlo band.
VARIANCE_TOLERANCE_PCT = 0.5
COVARIANCE_TOLERANCE_PCT = 1.0
INSIDE_SHARE = 0.95
#: The higher altitude of the covariance runs (its g is recorded and played back), and an extra pair.
COVARIANCE_TOP = 9.0
COVARIANCE_PAIRS = ((7.0, 5.0), (5.0, 3.0))
#: Samples of each adjoint run (the recorded g has one point per sample).
SAMPLES = 2001


def adjoint_runs(board, h1_values, profile: str = "ideal") -> dict[float, object]:
    """One run of the adjoint board per output altitude: ``{h1: Result}``."""
    return {float(h1): board.run(params={"h1": float(h1)}, profile=profile, samples=SAMPLES) for h1 in h1_values}


def variance_of(result) -> float:
    """σ²(h1) in problem units: what the variance integrator holds at the end of the run."""
    return float(result.problem_traces()["sigma2"][-1])


def weighting_of(result) -> tuple[np.ndarray, np.ndarray]:
    """``(tau, g)`` recorded during an adjoint run, problem units."""
    traces = result.problem_traces()
    return traces["tau"], traces["g"]


def covariance_run(board, recorded, h2: float, profile: str = "ideal"):
    """The second run at ``h2`` with the first run's g played back; returns (R, Result)."""
    tau, g = weighting_of(recorded)
    result = with_playback(board, tau, g).run(params={"h1": float(h2)}, profile=profile, samples=SAMPLES)
    return float(result.problem_traces()["R"][-1]), result


def monte_carlo(forward, h1_values, members: int, profile: str = "ideal"):
    """Ensemble of the forward board sampled at the output altitudes; (variance, lower, upper, result, profile).

    A profile whose amplifier lags make the set-up stiff (``reac``) is out of
    reach for an ensemble (see :func:`analogsim.runtime.ensemble.run_ensemble`): the
    ensemble then runs on the ideal profile, and the profile used is returned.
    """
    tb = forward.time
    t_eval = (np.asarray(h1_values, dtype=float) - tb.start) / tb.per_second
    if compile_board(forward, profile=profile).solver_hint.get("method"):
        profile = "ideal"
    ens = run_ensemble(forward, members, t_eval=t_eval, profile=profile)
    var, lower, upper = ens.variance_band("y", CONFIDENCE)
    return var, lower, upper, ens, profile


def reproduce(plot_dir=None, profile: str = "ideal", h1=GRID, members: int = MEMBERS) -> Reproduction:
    h1_values = [float(h) for h in h1]
    folder = patchboards_dir()
    adjoint = load_board(folder / ADJOINT_BOARD)
    forward = load_board(folder / FORWARD_BOARD)
    model = WindModel.interim()

    runs = adjoint_runs(adjoint, sorted(set(h1_values) | {COVARIANCE_TOP} | {h for pair in COVARIANCE_PAIRS for h in pair}),
                        profile)
    lyapunov = lyapunov_variance(model, H0, h1_values).variance
    digital = np.atleast_1d(adjoint_variance(model, h1_values, H0))
    mc, lower, upper, ens, mc_profile = monte_carlo(forward, h1_values, members, profile)
    rows = []
    for i, h in enumerate(h1_values):
        s2 = variance_of(runs[h])
        rows.append({
            "h1_km": h,
            "sigma2_adjoint": s2,
            "sigma2_lyapunov": float(lyapunov[i]),
            "sigma2_weighting": float(digital[i]),
            "sigma2_montecarlo": float(mc[i]),
            "montecarlo_lower": float(lower[i]),
            "montecarlo_upper": float(upper[i]),
            "adjoint_error_pct": (s2 - lyapunov[i]) / lyapunov[i] * 100.0,
            "montecarlo_error_pct": (mc[i] - lyapunov[i]) / lyapunov[i] * 100.0,
            "montecarlo_inside": bool(lower[i] <= lyapunov[i] <= upper[i]),
        })
    rows = [{k: (float(v) if isinstance(v, np.floating) else v) for k, v in r.items()} for r in rows]

    pairs = [(COVARIANCE_TOP, h) for h in h1_values if h <= COVARIANCE_TOP] + list(COVARIANCE_PAIRS)
    covariance, covariance_results = [], {}
    for top, low in pairs:
        R, result = covariance_run(adjoint, runs[top], low, profile)
        covariance_results[(top, low)] = result
        ref = float(lyapunov_covariance(model, top, low, H0))
        covariance.append({
            "h1_km": top, "h2_km": low, "R_adjoint": R, "R_lyapunov": ref,
            "R_weighting": float(adjoint_covariance(model, top, low, H0)),
            "error_pct": (R - ref) / ref * 100.0,
        })

    overloads = [(h, o) for h, r in runs.items() for o in r.overloads]
    overloads += [(f"{a:g}/{b:g}", o) for (a, b), r in covariance_results.items() for o in r.overloads]
    inside = sum(r["montecarlo_inside"] for r in rows)
    worst = max(abs(r["adjoint_error_pct"]) for r in rows)
    worst_cov = max(abs(c["error_pct"]) for c in covariance)
    summary = {
        "max_abs_adjoint_error_pct": worst,
        "montecarlo_inside_share": inside / len(rows),
        "max_abs_covariance_error_pct": worst_cov,
        "members": members,
        "montecarlo_profile": mc_profile,
        "passed": bool(worst <= VARIANCE_TOLERANCE_PCT and inside / len(rows) >= INSIDE_SHARE
                       and worst_cov <= COVARIANCE_TOLERANCE_PCT and not overloads and not ens.overloads),
    }
    q = 1.0 / XM**2
    notes = [
        f"adjoint: {ADJOINT_BOARD} (written by `analogsim adjoint` from wind_filter_forward.problem), one run per h1 "
        f"(`--set h1=...`), {SAMPLES} samples, profile {profile}; sigma2_adjoint is what its variance integrator holds "
        "at the end of the run, in problem units",
        "Lyapunov: P' = AP + PA^T + BB^T from P(2 km) = 0 (exact digital solver); weighting: the digital adjoint, "
        "sigma^2 = integral of g^2 (analysis.variance); the coefficients are the interim model's, b1' its "
        "piecewise-constant slope",
        f"Monte Carlo: {members} members of {FORWARD_BOARD} in one vectorized solve on the {mc_profile} profile"
        + ("" if mc_profile == profile else f" (an ensemble of the {profile} profile's stiff amplifier lags is out of reach)")
        + f", noise generator seed {SEED} "
        f"(member 0 is the board's own record), q = {q:g} machine units^2 s, dt = {DT:g} s (0.01 km); band: two-sided "
        f"{CONFIDENCE:.0%} chi-square interval of the sample variance; {inside} of {len(rows)} points hold the "
        "Lyapunov value inside it",
        "Monte Carlo bias: the straight-line noise has the intensity q at low frequencies, but the integral of the "
        "record over (0, T) has the variance q (T - dt/2); the direct path b1 x of the filter takes this deficit, "
        f"about {DT / (2 * (h1_values[0] - H0)) * 100:.2g}% at h1 = {h1_values[0]:g} km and less above, far inside the "
        "sampling band",
        f"covariance: two adjoint runs, the first at h1 recorded, its g played back by a function generator driven by "
        f"the count-down during the second at h2, where a multiplier and an integrator form the integral of "
        f"g(h1, tau) g(h2, tau); pass marks: adjoint {VARIANCE_TOLERANCE_PCT:g}%, covariance "
        f"{COVARIANCE_TOLERANCE_PCT:g}%, Monte Carlo inside the band at {INSIDE_SHARE:.0%} of the points",
    ]
    notes.append(
        f"covariance from two adjoint runs (in `extra.covariance`): worst {worst_cov:.3g}% of the Lyapunov value over "
        + ", ".join(f"R({c['h1_km']:g}, {c['h2_km']:g}) = {c['R_adjoint']:.6g}" for c in covariance[-3:])
        + f" and {len(covariance) - 3} more"
    )
    for h, o in overloads:
        notes.append(f"adjoint run {h}: {o}")
    notes += [f"Monte Carlo: {o}" for o in ens.overloads[:20]]
    if len(ens.overloads) > 20:
        notes.append(f"Monte Carlo: {len(ens.overloads) - 20} more overloads")
    rep = Reproduction(NAME, TITLE, rows, notes, extra={"covariance": covariance, "summary": summary})
    if plot_dir is not None:
        from .variance_figures import variance_figures

        rep.plots += [str(p) for p in variance_figures(rows, runs, covariance, model, plot_dir)]
    return rep
