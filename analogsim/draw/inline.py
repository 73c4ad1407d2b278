"""What a notebook shows of a board and of a result: the board's computer diagram
(``Board._repr_svg_``), a record's final values in problem units with its overloads
and a small strip chart (``Result._repr_html_``).

Display never raises: a board that cannot be drawn shows its text, a record whose
chart cannot be drawn shows its table alone.  The strip chart is drawn on a figure
of its own (no pyplot), so the notebook's backend is left as it is.
"""

from __future__ import annotations

import base64

import numpy as np

from ..io.html import escape, html_table, html_text
from ..io.output import figure_bytes

__all__ = ["board_svg", "result_html", "MAX_CHART_CHANNELS"]

#: The channels the small strip chart shows at most (the table lists every one).
MAX_CHART_CHANNELS = 6
#: The members of a sweep or an ensemble drawn on the chart at most.
_MAX_MEMBERS = 20


def board_svg(board) -> str | None:
    """The computer diagram of ``board`` as SVG text; None where it cannot be drawn
    (the notebook then shows the board's text, ``Board._repr_pretty_``)."""
    try:
        from ..diagram import diagram_svg

        return diagram_svg(board)
    except Exception:  # noqa: BLE001  (display never raises: the text is shown instead)
        return None


def _number(v) -> str:
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        return f"{float(a):.6g}"
    return f"{a.min():.6g} to {a.max():.6g}"  # one per member


def _rows(result) -> list[list[str]]:
    rows = []
    for name, trace in result.traces.items():
        trace = np.asarray(trace, dtype=float)
        scale = result.scales.get(name, 1.0)
        peak = float(np.max(np.abs(trace))) if trace.size else float("nan")
        final = trace[..., -1] if trace.size else np.nan
        rows.append([name, result.variables.get(name, name), _number(final * scale), result.units.get(name, ""),
                     _number(final), f"{peak:.4g}"])
    return rows


def _chart(result) -> str:
    """A small strip chart of the first channels as an inline PNG ('' if it cannot be drawn)."""
    from matplotlib.figure import Figure

    names = list(result.traces)[:MAX_CHART_CHANNELS]
    if not names or np.size(result.t) < 2:
        return ""
    fig = Figure(figsize=(6.0, 0.75 * len(names) + 0.45), dpi=72)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    lit = {o.net for o in result.overloads}
    for ax, name in zip(axes, names):
        trace = np.asarray(result.traces[name], dtype=float)
        ax.plot(result.t, trace.T if trace.ndim == 1 else trace[:_MAX_MEMBERS].T, lw=0.8, color="k")
        for level in (-1.0, 1.0):
            ax.axhline(level, color="0.6", lw=0.5, ls="--")
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel(name, rotation=0, ha="right", va="center", fontsize=8,
                      color="#c0392b" if result.channel_nets.get(name) in lit else "k")
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel("machine seconds", fontsize=8)
    fig.subplots_adjust(left=0.14, right=0.98, top=0.97, bottom=0.45 / (0.75 * len(names) + 0.45) + 0.05, hspace=0.15)
    png = figure_bytes(fig, "png")
    return f'<img src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}"/>'


def result_html(result) -> str:
    """A record in a notebook: what it is of, each channel's final value in problem units
    (and machine units) with its peak, the lit overload lamps, the notes, a strip chart."""
    try:
        what = getattr(result, "what", "run")
        members = f", {result.members} members" if result.members else ""
        problem = result.problem_t
        head = (f"<b>{escape(what)} of {escape(str(result.board_path or 'a board'))}</b> "
                f"({escape(result.profile)} profile{members}; machine time {float(result.t[0]):g} to "
                f"{float(result.t[-1]):g} s, problem time {float(problem[0]):g} to {float(problem[-1]):g} "
                f"{escape(result.time_unit)})")
        table = html_table(["channel", "variable", "final", "unit", "final (machine units)", "peak |v| (machine units)"],
                           _rows(result))
        lamps = ("<p><b>overload lamps lit:</b></p><ul>" + "".join(f"<li>{escape(str(o))}</li>" for o in result.overloads)
                 + "</ul>") if result.overloads else "<p>no overload lamp lit</p>"
        notes = "".join(f"<p><i>note: {escape(n)}</i></p>" for n in result.notes)
    except Exception as err:  # noqa: BLE001  (display never raises)
        return html_text(f"{type(result).__name__} (cannot be shown as a table: {err})")
    try:
        chart = _chart(result)
    except Exception:  # noqa: BLE001  (the table alone)
        chart = ""
    return f"<div>{head}{table}{lamps}{notes}{chart}</div>"
