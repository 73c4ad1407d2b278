"""Pictures of ``reproduce balloon``: the free modes, the Appendix II line and
the gust response, emulator beside the digital solutions.  Headless (Agg),
saved as PNG."""

from __future__ import annotations

from pathlib import Path

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.output import save_figure  # noqa: E402
from .balloon_model import free_mode_response  # noqa: E402

__all__ = ["free_modes_figure", "appendix2_figure", "gust_figure"]

_STYLE = {"coupled": ("tab:blue", "-"), "modal": ("tab:orange", "--")}


def _finish(fig, path: Path) -> Path:
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def free_modes_figure(free: dict, plot_dir) -> Path:
    """theta1, theta2 of each board released in each mode shape (four periods
    shown), with the exact free oscillation dotted.  ``free`` maps
    ``(kind, mode)`` to :class:`analogsim.record.balloon.FreeRun`."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5))
    for mode, ax in zip((0, 1), axes):
        shown = None
        for (kind, m), run in sorted(free.items()):
            if m != mode:
                continue
            shown = 4.0 * run.period
            inside = run.t <= shown
            color, ls = _STYLE[kind]
            for i, lw in ((0, 1.4), (1, 0.9)):
                ax.plot(run.t[inside], run.theta[i][inside], color=color, ls=ls, lw=lw,
                        label=f"{kind} board, theta{i + 1}")
        if shown is not None:
            t = np.linspace(0.0, shown, 97)
            exact = np.degrees(free_mode_response(None, mode, np.radians(1.0), t).q)
            for i in (0, 1):
                ax.plot(t, exact[i], "k.", ms=3, label="exact" if i == 0 else None)
        periods = ", ".join(f"{k} {r.period:.4f} s, ratio {r.ratio:+.4f}" for (k, m), r in sorted(free.items()) if m == mode)
        ax.set_title(f"mode {mode + 1} released from theta1 = 1 deg: {periods}", fontsize=8)
        ax.set_ylabel("angle (deg)")
        ax.grid(True, color="0.92", lw=0.5)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    return _finish(fig, folder / "balloon_free_modes.png")


def appendix2_figure(line: dict, plot_dir) -> Path:
    """The Appendix II line on both boards beside the closed form, and the
    error in % of full scale.  ``line`` maps kind to
    :func:`analogsim.record.balloon.appendix2_run` results."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5), gridspec_kw={"height_ratios": [2, 1]})
    for kind, run in line.items():
        color, ls = _STYLE[kind]
        for i in (0, 1):
            top.plot(run["t"], run["theta"][i], color=color, ls=ls, lw=1.3 if i == 0 else 0.8, label=f"{kind} board, theta{i + 1}")
            err = (run["theta"][i] - run["closed"][i]) / run["full_scale"][f"theta{i + 1}"] * 100.0
            bottom.plot(run["t"], err, color=color, ls=ls, lw=0.8, label=f"{kind}, theta{i + 1}")
    any_run = next(iter(line.values()))
    step = max(1, any_run["t"].size // 80)
    for i in (0, 1):
        top.plot(any_run["t"][::step], any_run["closed"][i][::step], "k.", ms=3, label="closed form" if i == 0 else None)
    top.set_ylabel("angle (deg)")
    top.set_title("Appendix II: x'' = -0.04 + 0.0002 t m/s^2 from rest", fontsize=9)
    bottom.set_ylabel("error (% of full scale)")
    bottom.set_xlabel("t (s)")
    for ax in (top, bottom):
        ax.grid(True, color="0.92", lw=0.5)
        ax.legend(fontsize=7, loc="best")
    return _finish(fig, folder / "balloon_appendix2.png")


def gust_figure(runs: dict, segment: int, plot_dir) -> Path:
    """One flight segment: the support acceleration, then theta1 and theta2 on
    both boards beside the exact response (dots) and the report's trapezoid
    rule (dotted line, at the record's samples).  ``runs`` maps kind to
    :func:`analogsim.record.balloon.gust_run` results."""
    folder = Path(plot_dir)
    folder.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8), gridspec_kw={"height_ratios": [1, 2, 2]})
    any_run = next(iter(runs.values()))
    axes[0].plot(any_run["t_record"], any_run["accel"], color="0.3", lw=0.8)
    axes[0].set_ylabel("support accel. (m/s^2)")
    axes[0].set_title(f"gust record, flight segment {segment}", fontsize=9)
    for i, ax in zip((0, 1), axes[1:]):
        for kind, run in runs.items():
            color, ls = _STYLE[kind]
            ax.plot(run["t"], run["theta"][i], color=color, ls=ls, lw=1.0, label=f"{kind} board")
        step = max(1, any_run["t"].size // 250)
        ax.plot(any_run["t"][::step], any_run["exact"][i][::step], "k.", ms=2, label="exact")
        ax.plot(any_run["t_record"], any_run["trapezoid"][i], color="tab:red", lw=0.6, ls=":", label="trapezoid rule (report's method)")
        ax.set_ylabel(f"theta{i + 1} (deg)")
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("flight time t (s)")
    for ax in axes:
        ax.grid(True, color="0.92", lw=0.5)
    return _finish(fig, folder / f"balloon_gust_segment{segment}.png")
