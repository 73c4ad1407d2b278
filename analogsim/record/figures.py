"""Pictures of the system-function reproductions, in the manner of the
report's Figures 27-30: Hr and Hi against altitude, the frozen system
function beside the time-varying one.  Headless (Agg), saved as PNG."""

from __future__ import annotations

from pathlib import Path

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.sysfun import frozen_system_function  # noqa: E402
from ..io.output import save_figure  # noqa: E402
from .sysfun_boards import HM  # noqa: E402

__all__ = ["fig30_figures", "table1_figure"]


def _omega_tag(omega: float) -> str:
    return f"w{omega:g}".replace(".", "p")


def _limits(ax) -> None:
    for level in (-HM, HM):
        ax.axhline(level, color="0.6", lw=0.6, ls="--")
    ax.axhline(0.0, color="0.85", lw=0.5)
    ax.grid(True, color="0.92", lw=0.5)


def fig30_figures(runs: dict, plot_dir) -> list[Path]:
    """One PNG per frequency: Hr and Hi against altitude, the time-varying runs
    (frozen and zero starts, emulator lines, exact solution dotted) beside the
    frozen system function H_f(h).

    ``runs`` maps ``(omega, start)`` to the traces of
    :func:`analogsim.record.fig30.run_start` (``h``, ``H``, ``exact``, ``frozen``).
    """
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    styles = {"frozen": ("k", "-", "time-varying, frozen start (Fig. 30)"), "zero": ("tab:blue", "-", "time-varying, zero start")}
    for omega in sorted({w for w, _ in runs}, reverse=True):
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6.5))
        any_run = next(v for (w, _), v in runs.items() if w == omega)
        for ax, part, label in zip(axes, ("real", "imag"), ("Hr", "Hi")):
            ax.plot(any_run["h"], getattr(any_run["frozen"], part), color="tab:red", lw=1.2, ls="--", label="frozen H_f(h), (30)")
            for start, (color, ls, text) in styles.items():
                if (omega, start) not in runs:
                    continue
                tr = runs[(omega, start)]
                ax.plot(tr["h"], getattr(tr["H"], part), color=color, lw=1.2, ls=ls, label=f"emulator, {text}")
                ax.plot(tr["h"][::60], getattr(tr["exact"], part)[::60], "o", ms=3, mfc="none", color=color, label=f"exact, {start} start")
            _limits(ax)
            ax.set_ylabel(label)
        axes[0].legend(fontsize=7, loc="best")
        axes[-1].set_xlabel("altitude h (km)")
        fig.suptitle(f"System function at omega = {omega:g} rad/km: time-varying beside frozen (±Hm dashed)")
        fig.tight_layout()
        path = folder / f"fig30_{_omega_tag(omega)}.png"
        save_figure(fig, path)
        plt.close(fig)
        written.append(path)
    return written


def table1_figure(rows: list[dict], model, plot_dir) -> Path:
    """Table 1 as a picture: the frozen formula (30) against altitude, the
    emulator's frozen runs, and the report's computer and calculated columns."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    omegas = sorted({r["omega"] for r in rows}, reverse=True)
    fig, axes = plt.subplots(2, len(omegas), figsize=(5.0 * len(omegas), 6.5), squeeze=False)
    h = np.linspace(0.0, 10.0, 401)
    for j, omega in enumerate(omegas):
        these = [r for r in rows if r["omega"] == omega]
        formula = frozen_system_function(model, h, omega)
        for i, (part, key) in enumerate((("real", "re"), ("imag", "im"))):
            ax = axes[i, j]
            ax.plot(h, getattr(formula, part), color="tab:red", lw=1.0, label="formula (30), interim model")
            pts = [(r["altitude_km"], r[f"emulator_{key}"]) for r in these if r[f"emulator_{key}"] is not None]
            ax.plot(*zip(*pts), "k+", ms=9, label="emulator, frozen board")
            calc = [(r["altitude_km"], r[f"calculated_{key}"], r["usable"]) for r in these]
            ax.plot([a for a, _, u in calc if u], [v for _, v, u in calc if u], "s", ms=5, mfc="none", color="tab:green", label="Table 1, calculated")
            ax.plot([a for a, _, u in calc if not u], [v for _, v, u in calc if not u], "x", ms=5, color="0.5", label="Table 1, calculated (unusable row)")
            comp = [(r["altitude_km"], r[f"computer_{key}"]) for r in these if r[f"computer_{key}"] is not None]
            if comp:
                ax.plot(*zip(*comp), "o", ms=5, mfc="none", color="tab:blue", label="Table 1, computer (REAC)")
            _limits(ax)
            # the usable rows set the scale; the unusable rows' calculated values may lie off it
            shown = [*getattr(formula, part), *(v for _, v in pts), *(v for _, v in comp), *(v for _, v, u in calc if u)]
            lo, hi = min(shown), max(shown)
            pad = max(0.12 * (hi - lo), 0.002)
            ax.set_ylim(lo - pad, hi + pad)
            ax.set_ylabel("Hr" if key == "re" else "Hi")
            ax.set_title(f"omega = {omega:g} rad/km", fontsize=9)
            if i == 1:
                ax.set_xlabel("altitude h* (km)")
        axes[0, j].legend(fontsize=6, loc="best")
    fig.suptitle("Table 1: frozen system function H_f(j omega, h*)")
    fig.tight_layout()
    path = folder / "table1.png"
    save_figure(fig, path)
    plt.close(fig)
    return path
