"""Recorder-style pictures of results, kept apart from the simulator: the
strip-chart recorder (channels on a shared time axis), the X-Y plotter (one
channel against another), and, for frequency responses, Bode families and
3-D surfaces.

Everything draws on a headless backend (Agg) and saves PNG, SVG or PDF (the
file's suffix picks the format).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import AnalogsimError  # noqa: E402
from ..io.output import save_figure  # noqa: E402

__all__ = ["strip_chart", "recorder_panels", "xy_plot", "bode_plot", "surface_plot"]


def strip_chart(result, path: str | Path | None = None, channels=None, title: str | None = None):
    """Channels on a shared time axis in machine units, with the ±1 overload
    lines, and a red mark where each overload began; each strip says what one
    machine unit stands for (``machine units; 1 = 0.25 m``), the title is the board's."""
    names = list(channels or result.traces)
    fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.6 * len(names) + 0.8), squeeze=False)
    lamps = {o.net: o for o in result.overloads}
    nets_of = {name: _channel_net(result, name) for name in names}
    for ax, name in zip(axes[:, 0], names):
        trace = np.asarray(result.traces[name])
        # a sweep's or an ensemble's record: every member's trace on the channel's strip
        ax.plot(result.t, trace.T, lw=1.0 if trace.ndim == 1 else 0.6, color="k")
        for level in (-1.0, 1.0):
            ax.axhline(level, color="0.6", lw=0.6, ls="--")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(_axis_label(result, name).replace("  (", "\n("), rotation=0, ha="right", va="center", fontsize=8)
        ax.grid(True, color="0.9", lw=0.5)
        over = lamps.get(nets_of.get(name))
        if over is not None:
            ax.axvline(over.time, color="red", lw=1.0)
            ax.annotate(f"overload {over.element}", (over.time, 1.05), color="red", fontsize=8)
    axes[-1, 0].set_xlabel(time_label(result))
    fig.suptitle(textwrap.fill(title or getattr(result, "title", "") or (Path(result.board_path).name if result.board_path else "run"), 80))
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
        plt.close(fig)
    return fig


def recorder_panels(panels, path: str | Path | None = None, *, title: str = "", full_scale: float | None = None,
                    columns: int = 4, xlabel: str = "machine time (s)"):
    """Recorder sheets side by side, one panel per run: each panel a dict with
    ``title``, ``t`` and ``traces`` (label -> values), and optionally ``targets``
    (label -> the value the trace should settle on, drawn dashed in its colour);
    the ±``full_scale`` limits dotted."""
    panels = list(panels)
    rows = max(1, -(-len(panels) // columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 2.4 * rows + 0.8), squeeze=False)
    colors = ("k", "tab:blue", "tab:red", "tab:green")
    for ax, panel in zip(axes.flat, panels):
        for color, (label, values) in zip(colors, panel["traces"].items()):
            ax.plot(panel["t"], values, color=color, lw=0.9, label=label)
            target = panel.get("targets", {}).get(label)
            if target is not None:
                ax.axhline(target, color=color, lw=0.6, ls="--")
        for level in (-full_scale, full_scale) if full_scale else ():
            ax.axhline(level, color="0.6", lw=0.6, ls=":")
        ax.grid(True, color="0.92", lw=0.5)
        ax.set_title(panel["title"], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_xlabel(xlabel, fontsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    if panels:
        axes.flat[0].legend(fontsize=7, loc="best")
    fig.suptitle(textwrap.fill(title, 110), fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


# -- the X-Y plotter, Bode families, surfaces --------------------------------------------------
def _channel_net(result, name: str) -> str | None:
    """The net a channel records (the trace arrays are the nets' own)."""
    if name in getattr(result, "channel_nets", {}):
        return result.channel_nets[name]
    for net, values in result.nets.items():
        if values is result.traces[name]:
            return net
    return None


def _axis_label(result, name: str) -> str:
    scale, unit = result.scales.get(name, 1.0), result.units.get(name, "")
    return f"{name}  (machine units; 1 = {scale:g} {unit})".replace(" )", ")")


def time_label(result) -> str:
    """The time axis: machine seconds, and the problem's time they stand for when it differs."""
    if result.time_is_machine_time:
        return "machine time (s)"
    start = f"{result.time_start:g} + " if result.time_start else ""
    return f"machine time (s); problem time = {start}{result.time_per_second:g} {result.time_unit} per s"


def _finish(fig, path):
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        save_figure(fig, path)
        plt.close(fig)
    return fig


def xy_plot(result, x: str, y: str, path: str | Path | None = None, title: str | None = None):
    """An X-Y plotter's sheet: channel ``y`` against channel ``x`` in machine
    units on the ±1 square (full scale dashed), the pen's start marked, and a
    red cross where an overload lamp of either channel lit."""
    for name in (x, y):
        if name not in result.traces:
            raise AnalogsimError(f"no channel {name!r} to plot (channels: {', '.join(result.traces)})")
    xs, ys = result.traces[x], result.traces[y]
    fig, ax = plt.subplots(figsize=(6.2, 6.2))
    ax.plot(xs, ys, lw=0.8, color="k")
    ax.plot(xs[:1], ys[:1], "o", ms=4, mfc="white", mec="k", label="start")
    square = [-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1]
    ax.plot(*square, color="0.6", lw=0.6, ls="--")
    lamps = {o.net: o for o in result.overloads}
    for name in (x, y):
        over = lamps.get(_channel_net(result, name))
        if over is not None:
            k = int(np.searchsorted(result.t, over.time))
            k = min(k, len(result.t) - 1)
            ax.plot(xs[k], ys[k], "x", color="red", ms=8, mew=1.5)
            ax.annotate(f"overload {over.element}", (xs[k], ys[k]), color="red", fontsize=8, xytext=(4, 4), textcoords="offset points")
    lim = max(1.25, 1.05 * float(np.nanmax(np.abs(np.concatenate([xs, ys]))))) if len(xs) else 1.25
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel(_axis_label(result, x))
    ax.set_ylabel(_axis_label(result, y))
    ax.grid(True, color="0.9", lw=0.5)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(textwrap.fill(title or (Path(result.board_path).name if result.board_path else "X-Y plot"), 64), fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)


def bode_plot(omega, responses, path: str | Path | None = None, *, references=None, omega_unit: str = "rad/s", title: str = "Bode diagram"):
    """A Bode family: |H| in dB and the phase in degrees against log ω, one
    curve per member of ``responses`` (label -> complex values at ``omega``).
    ``references`` (label -> complex values at ``omega``), if given, are drawn
    as lines and the responses as markers beside them."""
    omega = np.asarray(omega, dtype=float)
    fig, (mag, ph) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6.5))
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(1, len(responses))))
    style = dict(marker="o", ms=4, mfc="none", ls="none") if references else dict(lw=1.1)
    for colour, (label, H) in zip(colours, responses.items()):
        H = np.asarray(H, dtype=complex)
        mag.semilogx(omega, 20 * np.log10(np.abs(H)), color=colour, label=str(label), **style)
        ph.semilogx(omega, np.degrees(np.unwrap(np.angle(H))), color=colour, **style)
    for colour, (label, H) in zip(colours, (references or {}).items()):
        H = np.asarray(H, dtype=complex)
        mag.semilogx(omega, 20 * np.log10(np.abs(H)), color=colour, lw=1.0)
        ph.semilogx(omega, np.degrees(np.unwrap(np.angle(H))), color=colour, lw=1.0)
    mag.set_ylabel("|H| (dB)")
    ph.set_ylabel("phase (degrees)")
    ph.set_xlabel(f"omega ({omega_unit})")
    for ax in (mag, ph):
        ax.grid(True, which="both", color="0.9", lw=0.5)
    mag.legend(fontsize=7, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    return _finish(fig, path)


def surface_plot(x, y, z, path: str | Path | None = None, *, xlabel: str = "x", ylabel: str = "y", zlabel: str = "z", title: str = "", reference=None):
    """A 3-D surface ``z[i, j]`` over ``x[i]``, ``y[j]``; ``reference`` (the same
    shape), if given, drawn over it as a black wire frame."""
    x, y, z = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    if z.shape != (x.size, y.size):
        raise AnalogsimError(f"surface values of shape {z.shape}: expected ({x.size}, {y.size}), one per x and y")
    X, Y = np.meshgrid(x, y, indexing="ij")
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    ax.plot_surface(X, Y, z, cmap="viridis", alpha=0.8, linewidth=0)
    if reference is not None:
        ax.plot_wireframe(X, Y, np.asarray(reference, dtype=float), color="k", lw=0.4)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_zlabel(zlabel)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _finish(fig, path)
