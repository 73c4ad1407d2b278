"""Recorder-style pictures of results, kept apart from the simulator.

Everything draws on a headless backend (Agg) and saves PNG, SVG or PDF.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

__all__ = ["strip_chart"]


def strip_chart(result, path: str | Path | None = None, channels=None, title: str | None = None):
    """Channels on a shared time axis in machine units, with the ±1 overload
    lines, and a red mark where each overload began."""
    names = list(channels or result.traces)
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.6 * len(names) + 0.8), squeeze=False)
    lamps = {o.net: o for o in result.overloads}
    nets_of = {}
    for name in names:
        for net, values in result.nets.items():
            if values is result.traces[name]:
                nets_of[name] = net
    for ax, name in zip(axes[:, 0], names):
        ax.plot(result.t, result.traces[name], lw=1.0, color="k")
        for level in (-1.0, 1.0):
            ax.axhline(level, color="0.6", lw=0.6, ls="--")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(name, rotation=0, ha="right", va="center")
        ax.grid(True, color="0.9", lw=0.5)
        over = lamps.get(nets_of.get(name))
        if over is not None:
            ax.axvline(over.time, color="red", lw=1.0)
            ax.annotate(f"overload {over.element}", (over.time, 1.05), color="red", fontsize=8)
    axes[-1, 0].set_xlabel("machine time (s)")
    fig.suptitle(title or (Path(result.board_path).name if result.board_path else "run"))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig
