"""Pictures of the adjoint reproductions: σ²(h1) by three routes, the
weighting functions the adjoint runs recorded, the covariance from two runs,
and the Zadeh cross-check.  Headless (Agg), saved as PNG."""

from __future__ import annotations

from pathlib import Path

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.variance import lyapunov_covariance, lyapunov_variance, weighting_function  # noqa: E402
from ..io.output import save_figure  # noqa: E402
from .wind_filter import H0  # noqa: E402

__all__ = ["variance_figures", "zadeh_figure"]


def _grid(ax) -> None:
    ax.grid(True, color="0.92", lw=0.5)
    ax.axhline(0.0, color="0.85", lw=0.5)


def variance_figures(rows: list[dict], runs: dict, covariance: list[dict], model, plot_dir) -> list[Path]:
    """``wind_variance.png`` (σ² by the three routes, the Monte Carlo band as error bars),
    ``wind_weighting.png`` (g(h1, τ) of some runs beside the digital adjoint) and
    ``wind_covariance.png`` (R(9 km, h) from two runs beside Lyapunov)."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []

    h = np.array([r["h1_km"] for r in rows])
    fine = np.linspace(H0, max(h.max(), H0 + 0.5), 300)
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ax.plot(fine, lyapunov_variance(model, H0, fine).variance, color="k", lw=1.2, label="Lyapunov (exact digital)")
    ax.plot(h, [r["sigma2_adjoint"] for r in rows], "o", color="tab:blue", ms=6, mfc="none", label="adjoint runs (emulator)")
    mc = np.array([r["sigma2_montecarlo"] for r in rows])
    err = np.array([[m - r["montecarlo_lower"], r["montecarlo_upper"] - m] for m, r in zip(mc, rows)]).T
    ax.errorbar(h, mc, yerr=err, fmt="s", color="tab:red", ms=3, capsize=3, lw=0.8, label="Monte Carlo, forward board (99% band)")
    _grid(ax)
    ax.set_xlabel("output altitude h1 (km)")
    ax.set_ylabel("variance of y")
    ax.set_title("Variance of the wind filter output, noise switched on at 2 km")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path = folder / "wind_variance.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    written.append(path)

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    shown = [v for v in (3.0, 5.0, 7.0, 9.0) if v in runs]
    for color, h1 in zip(("tab:blue", "tab:green", "tab:orange", "tab:red"), shown):
        tr = runs[h1].problem_traces()
        ax.plot(tr["tau"], tr["g"], color=color, lw=1.2, label=f"g({h1:g} km, tau), adjoint run")
        w = weighting_function(model, h1, H0)
        ax.plot(w.tau[::40], w.g[::40], "o", ms=3, mfc="none", color=color)
    _grid(ax)
    ax.set_xlabel("impulse altitude tau (km)")
    ax.set_ylabel("weighting function g(h1, tau)")
    ax.set_title("Weighting functions from the adjoint runs (circles: digital adjoint)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = folder / "wind_weighting.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    written.append(path)

    top = [c for c in covariance if c["h1_km"] == max(c["h1_km"] for c in covariance)]
    if top:
        h1 = top[0]["h1_km"]
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
        lows = np.linspace(H0 + 1e-9, h1, 200)
        ax.plot(lows, lyapunov_covariance(model, h1, lows, H0), color="k", lw=1.2, label="Lyapunov (exact digital)")
        ax.plot([c["h2_km"] for c in top], [c["R_adjoint"] for c in top], "o", color="tab:blue", mfc="none",
                label="two adjoint runs (emulator)")
        _grid(ax)
        ax.set_xlabel("second altitude h2 (km)")
        ax.set_ylabel(f"covariance R({h1:g} km, h2)")
        ax.set_title(f"Covariance between {h1:g} km and the altitudes below")
        ax.legend(fontsize=8, loc="upper left")
        fig.tight_layout()
        path = folder / "wind_covariance.png"
        save_figure(fig, path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def zadeh_figure(rows: list[dict], plot_dir) -> list[Path]:
    """``zadeh_check.png``: Hr and Hi of the transformed weighting function beside the
    zero-state solution of (28)-(29), one panel per frequency."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    omegas = sorted({r["omega"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(len(omegas), 1, sharex=True, figsize=(7.5, 3.2 * len(omegas)), squeeze=False)
    for ax, omega in zip(axes[:, 0], omegas):
        sel = [r for r in rows if r["omega"] == omega]
        h = [r["h1_km"] for r in sel]
        for part, color in (("Hr", "tab:blue"), ("Hi", "tab:red")):
            ax.plot(h, [r[f"{part}_zadeh"] for r in sel], color=color, lw=1.2, label=f"{part}, zero-state (28)-(29)")
            ax.plot(h, [r[f"{part}_adjoint"] for r in sel], "o", color=color, mfc="none", label=f"{part}, transform (5) of g, adjoint run")
        _grid(ax)
        ax.set_ylabel(f"H at omega = {omega:g}")
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("altitude h1 (km)")
    fig.suptitle("Zadeh cross-check: the transform of the weighting function is the system function")
    fig.tight_layout()
    path = folder / "zadeh_check.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return [path]
