"""The oscilloscope of repetitive operation: every sweep of every channel
drawn over the one before, as the persistent screen showed them."""

from __future__ import annotations

from pathlib import Path

from ..io.output import save_figure
from .plot import plt

__all__ = ["scope_display"]


def scope_display(sweeps, path: str | Path | None = None, channels=None, title: str | None = None):
    """Each channel in its own panel, one trace per sweep (the first drawn
    faint, the last dark), machine units against the sweep's time."""
    if not sweeps:
        raise ValueError("no sweeps to display")
    names = list(channels or sweeps[0].traces)
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.6 * len(names) + 0.8), squeeze=False)
    n = len(sweeps)
    for ax, name in zip(axes[:, 0], names):
        for c, sweep in enumerate(sweeps):
            shade = 0.75 * (1.0 - (c + 1) / n) if n > 1 else 0.0
            ax.plot(sweep.t, sweep.traces[name], lw=0.9, color=str(shade))
        for level in (-1.0, 1.0):
            ax.axhline(level, color="0.6", lw=0.6, ls="--")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(name, rotation=0, ha="right", va="center")
        ax.grid(True, color="0.9", lw=0.5)
    axes[-1, 0].set_xlabel("time in the sweep (machine s)")
    fig.suptitle(title or f"repetitive operation, {n} sweeps" + (f": {Path(sweeps[0].board_path).name}" if sweeps[0].board_path else ""))
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig
