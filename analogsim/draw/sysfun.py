"""Pictures of system functions: the report's Bode family (its Figure 19), the 3-D
surface over frequency and time (its Figure 20), the decay of a start off the
closed form, and |H| and phase of the wind model against altitude.

Emulated values are drawn as markers or surfaces, the digital or closed-form
references as lines or wire frames beside them.  Headless (Agg); the file's
suffix picks the format (``.png``, ``.svg``, ``.pdf``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Sequence

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.output import save_figure  # noqa: E402

__all__ = [
    "decibels",
    "phase_degrees",
    "bode_family",
    "system_function_surface",
    "start_error_decay",
    "altitude_response",
    "altitude_family",
]


def decibels(H) -> np.ndarray:
    """``20 log10 |H|``."""
    return 20.0 * np.log10(np.abs(np.asarray(H)))


def phase_degrees(H, axis: int = -1) -> np.ndarray:
    """The phase of ``H`` in degrees, unwrapped along ``axis``."""
    return np.degrees(np.unwrap(np.angle(np.asarray(H)), axis=axis))


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path)
    plt.close(fig)
    return path


def bode_family(
    omegas: Sequence[float],
    emulated: Mapping[float, Sequence[complex]],
    closed: Callable[[np.ndarray, float], np.ndarray],
    path,
    *,
    title: str = "System function: Bode family",
    omega_unit: str = "rad/s",
) -> Path:
    """|H| (dB) and phase (degrees) against ω, one curve per time ``t``.

    ``emulated`` maps each ``t`` to the emulated ``H`` at ``omegas`` (markers);
    ``closed(omega_array, t)`` gives the reference drawn as lines.
    """
    omegas = np.asarray(omegas, dtype=float)
    fine = np.geomspace(omegas.min(), omegas.max(), 400)
    fig, (ax_mag, ax_ph) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 7.0))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(emulated)))
    for color, (t, values) in zip(colors, emulated.items()):
        ref = closed(fine, t)
        values = np.asarray(values)
        ax_mag.semilogx(fine, decibels(ref), color=color, lw=1.1, label=f"t = {t:g}")
        ax_ph.semilogx(fine, phase_degrees(ref), color=color, lw=1.1)
        ax_mag.semilogx(omegas, decibels(values), "o", ms=4, mfc="none", color=color)
        ax_ph.semilogx(omegas, phase_degrees(values), "o", ms=4, mfc="none", color=color)
    ax_mag.plot([], [], "o", mfc="none", color="0.3", label="emulator")
    ax_mag.plot([], [], "-", color="0.3", label="closed form")
    ax_mag.set_ylabel("|H| (dB)")
    ax_ph.set_ylabel("phase (degrees)")
    ax_ph.set_xlabel(f"omega ({omega_unit})")
    for ax in (ax_mag, ax_ph):
        ax.grid(True, which="both", color="0.9", lw=0.5)
    ax_mag.legend(fontsize=7, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def system_function_surface(
    omegas: Sequence[float],
    times: Sequence[float],
    emulated: np.ndarray,
    closed: Callable[[np.ndarray, np.ndarray], np.ndarray],
    path,
    *,
    title: str = "System function over frequency and time",
    omega_unit: str = "rad/s",
    time_label: str = "t (s)",
) -> Path:
    """|H| (dB) and phase as surfaces over ``log10 ω`` and ``t``.

    ``emulated[i, j]`` is the emulated ``H`` at ``omegas[i]``, ``times[j]``,
    drawn as a shaded surface; the closed form is the black wire frame.
    """
    omegas, times = np.asarray(omegas, dtype=float), np.asarray(times, dtype=float)
    W, T = np.meshgrid(np.log10(omegas), times, indexing="ij")
    ref = closed(10.0**W, T)
    fig = plt.figure(figsize=(12.0, 5.5))
    for i, (what, f, label) in enumerate((("|H|", decibels, "|H| (dB)"), ("phase", lambda h: phase_degrees(h, 0), "phase (degrees)"))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        ax.plot_surface(W, T, f(emulated), cmap="viridis", alpha=0.75, linewidth=0)
        ax.plot_wireframe(W, T, f(ref), color="k", lw=0.4, rstride=max(1, len(omegas) // 12), cstride=max(1, len(times) // 12))
        ax.set_xlabel(f"log10 omega ({omega_unit})")
        ax.set_ylabel(time_label)
        ax.set_zlabel(label)
        ax.set_title(f"{what}: emulator (surface), closed form (wire frame)", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def start_error_decay(
    t: np.ndarray,
    errors: Mapping[str, np.ndarray],
    a: float,
    predicted: Mapping[str, float],
    path,
    *,
    traces: Mapping[str, np.ndarray] | None = None,
    closed: np.ndarray | None = None,
    title: str = "Started off the closed form: the error decays like 1/(a + t)",
) -> Path:
    """``|H - H_closed|`` against ``t`` (log scale) for each start, with the
    predicted ``C/(a + t)`` dashed; below, ``(a + t)·|error|`` against its constant.
    With ``traces`` (label -> emulated H) a top panel shows Hr and Hi beside
    ``closed`` (the closed form at ``t``)."""
    t = np.asarray(t, dtype=float)
    rows = 3 if traces else 2
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(7.5, 2.6 * rows + 1.2))
    ax, ax2 = axes[-2], axes[-1]
    colors = plt.cm.tab10(np.arange(len(errors)))
    if traces:
        top = axes[0]
        if closed is not None:
            top.plot(t, np.real(closed), color="k", lw=1.0, ls="--", label="Hr, closed form (24)")
            top.plot(t, np.imag(closed), color="0.5", lw=1.0, ls="--", label="Hi, closed form (24)")
        for color, (label, H) in zip(colors, traces.items()):
            top.plot(t, np.real(H), color=color, lw=1.2, label=f"Hr, emulator, {label}")
            top.plot(t, np.imag(H), color=color, lw=1.2, ls=":", label=f"Hi, emulator, {label}")
        top.set_ylabel("H")
        top.grid(True, color="0.9", lw=0.5)
        top.legend(fontsize=6.5, ncol=2)
    for color, (label, err) in zip(colors, errors.items()):
        err = np.asarray(err)
        c = predicted[label]
        ax.semilogy(t, err, color=color, lw=1.2, label=f"emulator, {label}")
        ax.semilogy(t, c / (a + t), color=color, lw=0.9, ls="--", label=f"{c:.4g}/(a + t)")
        ax2.plot(t, err * (a + t), color=color, lw=1.2, label=f"emulator, {label}")
        ax2.axhline(c, color=color, lw=0.9, ls="--")
    ax.set_ylabel("|H - H_(24)|")
    ax2.set_ylabel("(a + t) |H - H_(24)|")
    ax2.set_xlabel("t (s)")
    for axis in (ax, ax2):
        axis.grid(True, which="both", color="0.9", lw=0.5)
    ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def altitude_response(
    h: np.ndarray,
    time_varying: Mapping[float, Mapping[str, np.ndarray]],
    frozen: Mapping[float, np.ndarray],
    path,
    *,
    reference: Mapping[float, tuple[np.ndarray, np.ndarray]] | None = None,
    title: str = "Wind model: system function against altitude",
    omega_unit: str = "rad/km",
) -> Path:
    """|H| and phase against altitude, one colour per ω: the time-varying system
    function from each start (``time_varying[ω][start]``, emulator, solid and
    dash-dotted), the frozen (30) (dashed), and optional reference points
    ``reference[ω] = (h_points, H_points)`` (circles)."""
    h = np.asarray(h, dtype=float)
    fig, (ax_mag, ax_ph) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 7.0))
    colors = plt.cm.tab10(np.arange(len(time_varying)))
    styles = ("-", "-.", ":")
    for color, (omega, starts) in zip(colors, time_varying.items()):
        F = np.asarray(frozen[omega])
        for style, (start, H) in zip(styles, starts.items()):
            H = np.asarray(H)
            ax_mag.plot(h, np.abs(H), color=color, lw=1.3, ls=style, label=f"omega = {omega:g} {omega_unit}, time-varying, {start} start")
            ax_ph.plot(h, phase_degrees(H), color=color, lw=1.3, ls=style)
        ax_mag.plot(h, np.abs(F), color=color, lw=1.0, ls="--", label=f"omega = {omega:g}, frozen (30)")
        ax_ph.plot(h, phase_degrees(F), color=color, lw=1.0, ls="--")
        if reference and omega in reference:
            hp, Hp = reference[omega]
            first = np.asarray(next(iter(starts.values())))
            # the reference's phase on the branch of the curve it belongs to
            near = np.interp(hp, h, phase_degrees(first))
            angle = np.degrees(np.angle(Hp))
            ax_mag.plot(hp, np.abs(Hp), "o", ms=4, mfc="none", color=color, label=f"omega = {omega:g}, from the weighting function (5)")
            ax_ph.plot(hp, angle + 360.0 * np.round((near - angle) / 360.0), "o", ms=4, mfc="none", color=color)
    ax_mag.set_ylabel("|H|")
    ax_ph.set_ylabel("phase (degrees)")
    ax_ph.set_xlabel("altitude h (km)")
    for ax in (ax_mag, ax_ph):
        ax.grid(True, color="0.9", lw=0.5)
    ax_mag.legend(fontsize=6.5)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def altitude_family(
    h: np.ndarray,
    families: Mapping[str, Mapping[str, np.ndarray]],
    path,
    *,
    title: str = "System function against altitude",
    full_scale: float | None = None,
) -> Path:
    """Hr (top) and Hi (bottom) against altitude, one column per family
    (``families[column title][curve label] = H``), one line per curve, with the
    ±``full_scale`` limits dashed."""
    h = np.asarray(h, dtype=float)
    fig, axes = plt.subplots(2, len(families), sharex=True, figsize=(5.0 * len(families), 6.5), squeeze=False)
    for j, (column, curves) in enumerate(families.items()):
        colors = plt.cm.tab10(np.arange(len(curves)))
        for color, (label, H) in zip(colors, curves.items()):
            H = np.asarray(H)
            axes[0, j].plot(h, H.real, color=color, lw=1.2, label=label)
            axes[1, j].plot(h, H.imag, color=color, lw=1.2)
        axes[0, j].set_title(column, fontsize=9)
        axes[1, j].set_xlabel("altitude h (km)")
        for i, ax in enumerate(axes[:, j]):
            if full_scale:
                for level in (-full_scale, full_scale):
                    ax.axhline(level, color="0.6", lw=0.6, ls="--")
            ax.grid(True, color="0.92", lw=0.5)
            ax.set_ylabel("Hr" if i == 0 else "Hi")
        axes[0, j].legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
