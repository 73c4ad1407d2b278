"""``reproduce launch-vehicle``: the report's § V on the emulated machine --
the bending moment at station 25 of a Saturn V-class vehicle, 40-90 s, for a
design wind (its Figure 32) and its 3σ envelope from adjoint runs.

The report gives the equations and Table 2's formulas but no vehicle
numbers; every number here comes from the parameter file
``analogsim/data/saturn_v_pitch.json``, a **reconstruction**, and every
output says so.

* **Figure 32, mean response.**  ``patchboards/launch_vehicle_forward.board``
  (scaled by ``analogsim scale`` from ``launch_vehicle_forward.problem``: the
  pitch plane (45) driven by the design-wind stand-in, the bending moment an
  ``output`` formed by a summer) is run once; its BM channel is set beside the
  exact digital solution of the reconstruction itself
  (:func:`~analogsim.record.launch_vehicle_model.mean_response`, smooth
  coefficients, not the sampled tables), and ``check`` compares the board with
  its problem file.
* **3σ envelope.**  ``patchboards/launch_vehicle_adjoint.board`` (the adjoint
  of (48) for the output BM) is run once per flight time ``t1``; its variance
  integrator's end value gives σ_BM(t1), set beside the Lyapunov equation of
  the reconstruction (:func:`~analogsim.record.launch_vehicle_model.bending_moment_variance`).
  The wind model's amplitude is the one Table 1 implies (unit white noise per
  km; ``wind_model_scale`` m/s per model unit), so σ_BM is that model's, not a
  design value: the notes give the scale the 3σ peak would need to match the
  design-wind peak, for comparison only.
"""

from __future__ import annotations

import numpy as np

from ..verify.compare import check_board
from ..netlist import load_board
from ..io.output import save_figure
from ..io.resources import patchboards_dir
from . import Reproduction
from .launch_vehicle_files import ADJOINT_BOARD, FORWARD_BOARD
from .launch_vehicle_model import bending_moment_variance, fly_ascent, load_vehicle_data, mean_response

NAME = "launch-vehicle"
TITLE = ("Launch vehicle (§ V, reconstruction): bending moment for a design wind (Figure 32) and its 3-sigma "
         "envelope from adjoint runs vs Lyapunov, 40-90 s")

#: Flight times of the adjoint runs, s.
FLIGHT_TIMES = tuple(float(t) for t in range(40, 91, 5))
#: Pass marks: adjoint σ² vs Lyapunov (%), the forward board vs its problem (% of full scale).
VARIANCE_TOLERANCE_PCT = 1.0
CHECK_TOLERANCE_PCT = 0.1
#: Samples of the runs.
SAMPLES = 2001


def adjoint_sigma(board, t1: float, profile: str = "ideal"):
    """σ_BM(t1) from one adjoint run (the variance integrator's end value), and the run."""
    result = board.run(params={"t1": float(t1)}, profile=profile, samples=SAMPLES)
    return float(np.sqrt(max(result.problem_traces()["sigma2"][-1], 0.0))), result


def reproduce(plot_dir=None, profile: str = "ideal", flight_times=FLIGHT_TIMES) -> Reproduction:
    times = [float(t) for t in flight_times]
    data = load_vehicle_data()
    ascent = fly_ascent(data)
    folder = patchboards_dir()

    forward = load_board(folder / FORWARD_BOARD)
    run = forward.run(profile=profile, samples=SAMPLES)
    tp = run.problem_t
    emulated = run.problem_traces()["BM"]
    exact = mean_response(data, ascent, t_eval=tp)
    bm_fs = abs(next(ch.scale for ch in forward.channels if ch.name == "BM"))
    bm_error_pct = float(np.max(np.abs(emulated - exact.bm)) / bm_fs * 100.0)
    report = check_board(forward, profile=profile, tolerance_pct=CHECK_TOLERANCE_PCT)

    adjoint = load_board(folder / ADJOINT_BOARD)
    runs = {t: adjoint_sigma(adjoint, t, profile) for t in times}
    lyap = bending_moment_variance(data, ascent, t_eval=times)
    at_t = mean_response(data, ascent, t_eval=times)
    rows = []
    for i, t in enumerate(times):
        s_adj, _ = runs[t]
        s_lya = float(lyap.sigma[i])
        j = int(np.argmin(np.abs(tp - t)))
        rows.append({
            "t_s": t,
            "h_km": float(ascent.state(t)[0]) / 1000.0,
            "q_kpa": float(ascent.flight(t).q) / 1000.0,
            "bm_exact": float(at_t.bm[i]),
            "bm_emulator": float(emulated[j]),
            "sigma_bm_adjoint": s_adj,
            "sigma_bm_lyapunov": s_lya,
            "variance_error_pct": (s_adj**2 - s_lya**2) / s_lya**2 * 100.0,
            "three_sigma_bm": 3.0 * s_adj,
        })
    overloads = [f"forward: {o}" for o in run.overloads] + [f"adjoint t1={t:g}: {o}" for t, (_, r) in runs.items()
                                                            for o in r.overloads]
    worst_var = max(abs(r["variance_error_pct"]) for r in rows)
    tq, q, hq = ascent.max_q
    peak_bm = float(np.max(np.abs(exact.bm)))
    peak_3s = max(r["three_sigma_bm"] for r in rows)
    scale = data["wind_model_scale"]
    summary = {
        "forward_check_worst_pct_fs": report.worst_pct_fs,
        "forward_check_passed": report.passed,
        "bm_emulator_vs_exact_pct_fs": bm_error_pct,
        "bm_full_scale": bm_fs,
        "bm_peak_exact": peak_bm,
        "bm_peak_time_s": float(tp[int(np.argmax(np.abs(exact.bm)))]),
        "max_abs_variance_error_pct": worst_var,
        "noise_start_s": lyap.t_start,
        "max_q": {"t_s": tq, "q_pa": q, "h_km": hq / 1000.0},
        "passed": bool(report.passed and worst_var <= VARIANCE_TOLERANCE_PCT and not overloads),
    }
    label = data.label
    notes = [
        label,
        f"ascent (reconstruction): vertical rise to {data['pitch_start_s']:g} s, a {data['pitch_kick_deg']:g} deg pitch-over "
        f"in {data['pitch_kick_s']:g} s, then a gravity turn on the US Standard Atmosphere 1976; max Q {q / 1000:.4g} kPa "
        f"at {tq:.4g} s, {hq / 1000:.4g} km (sourced flight values: about 35 kPa near 83 s at about 13.4 km; see "
        "docs/launch-vehicle.md for the difference)",
        f"Figure 32: {FORWARD_BOARD} (profile {profile}) beside the exact digital solution of the reconstruction "
        f"(smooth coefficients): worst difference {bm_error_pct:.3g}% of the BM full scale {bm_fs:g} N*m; peak "
        f"|BM| {peak_bm:.4g} N*m at {summary['bm_peak_time_s']:.4g} s for the design-wind stand-in (a triangle, "
        f"{data['design_wind_peak']:g} m/s at {data['design_wind_peak_km']:g} km, standing in for the MSFC 95% speed / "
        "99% shear profile)",
        f"analogsim check {FORWARD_BOARD}: worst {report.worst_pct_fs:.3g}% FS against its problem file "
        f"({'PASSED' if report.passed else 'FAILED'}, tolerance {CHECK_TOLERANCE_PCT:g}% FS)",
        f"3-sigma envelope: {ADJOINT_BOARD}, one run per t1 ({', '.join(f'{t:g}' for t in times)} s), beside the "
        f"Lyapunov equation of (48) from the noise start at {lyap.t_start:.4g} s (the vehicle at "
        f"{data['noise_start_km']:g} km, everything at rest); worst variance error {worst_var:.3g}% "
        f"(tolerance {VARIANCE_TOLERANCE_PCT:g}%)",
        "wind model: the report drove the vehicle with its final wind model (the wind equation of its Chapter III, "
        "(47)), whose coefficients are lost with its figures; the interim model recovered from Table 1 stands in for it",
        f"wind amplitude: the interim model as Table 1 implies it (unit white noise per km, output read as "
        f"{scale:g} m/s per unit, an assumption) -- sigma_BM is that model's; a scale of about "
        f"{peak_bm / peak_3s * scale:.3g} m/s per unit would make the 3-sigma peak equal the design-wind peak "
        "(for comparison only, not used)",
    ]
    notes += overloads
    extra = {
        "parameters": data.describe(),
        "summary": summary,
        "fig32": {
            "t_s": [float(x) for x in tp[::20]],
            "bm_emulator": [float(x) for x in emulated[::20]],
            "bm_exact": [float(x) for x in exact.bm[::20]],
        },
    }
    rep = Reproduction(NAME, TITLE, rows, notes, extra=extra)
    if plot_dir is not None:
        rep.plots += [str(p) for p in _figures(rep, data, ascent, tp, emulated, exact.bm, lyap, plot_dir)]
    return rep


def _figures(rep, data, ascent, tp, emulated, exact_bm, lyap, plot_dir):
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    tag = f"{data.name}"
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(tp, exact_bm / 1e6, color="k", lw=1.2, label="exact digital (reconstruction)")
    ax.plot(tp[::40], emulated[::40] / 1e6, "o", ms=4, mfc="none", color="tab:blue", label="emulator, forward board")
    ax.grid(True, color="0.92", lw=0.5)
    ax.set_xlabel("flight time t (s)")
    ax.set_ylabel("bending moment at station 25 (MN m)")
    ax.set_title("Figure 32: bending moment in the design wind (stand-in)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    fig.text(0.01, 0.01, tag + ": a reconstruction, not the report's data", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path = folder / "launch_vehicle_fig32.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    written.append(path)

    fine = np.linspace(max(lyap.t_start, rep.rows[0]["t_s"]), rep.rows[-1]["t_s"], 201)
    sig = bending_moment_variance(data, ascent, t_eval=fine).sigma
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(fine, 3 * sig / 1e3, color="k", lw=1.2, label="3 sigma, Lyapunov (exact digital)")
    ax.plot([r["t_s"] for r in rep.rows], [r["three_sigma_bm"] / 1e3 for r in rep.rows], "o", ms=6, mfc="none",
            color="tab:blue", label="3 sigma, adjoint runs (emulator)")
    ax.grid(True, color="0.92", lw=0.5)
    ax.set_xlabel("flight time t1 (s)")
    ax.set_ylabel("3 sigma of the bending moment (kN m)")
    ax.set_title("Bending-moment envelope, interim wind model (Table 1 amplitude)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    fig.text(0.01, 0.01, tag + ": a reconstruction, not the report's data", fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path = folder / "launch_vehicle_envelope.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    written.append(path)
    return written
