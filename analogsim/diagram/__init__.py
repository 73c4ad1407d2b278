"""Computer diagrams of boards, drawn with the period's symbols (``analogsim draw``).

The layout comes from the board's graph (:mod:`.layout`), the symbols from
:mod:`.symbols`; :func:`draw_board` puts them on a matplotlib figure and
saves it as SVG, PNG or PDF.  In the SVG every symbol is a group
``symbol-DESIGNATOR`` and every text is text (not outlines), so the
designators, settings and net names of a diagram can be searched and read
back.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

from ..io.output import headless_backend

headless_backend()  # (before pyplot is imported)
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from ..errors import AnalogsimError  # noqa: E402
from ..io.output import save_figure  # noqa: E402
from ..netlist.ir import Board  # noqa: E402
from .hints import Hint, placement_hints  # noqa: E402
from .labels import element_settings  # noqa: E402
from .layout import BIG_PT, EM, MARGIN, SMALL_PT, TITLE_PT, UNIT_INCHES, Layout, layout_board  # noqa: E402
from .symbols import draw_symbol  # noqa: E402

__all__ = ["draw_board", "diagram_svg", "render", "element_settings", "layout_board", "placement_hints", "Hint", "Layout", "FORMATS", "UNIT_INCHES"]

#: What ``analogsim draw -o`` writes, by suffix.
FORMATS = (".svg", ".png", ".pdf")
_BIG, _SMALL, _TITLE, _EM = BIG_PT, SMALL_PT, TITLE_PT, EM
# text stays text in an SVG; no random ids, so a diagram drawn twice is the same file
_RC = {"svg.fonttype": "none", "svg.hashsalt": "analogsim", "font.family": "DejaVu Sans"}


def _fit(text: str, room: float, size: float, smallest: float = 3.5) -> float:
    """A font size at which ``text`` fits in ``room`` diagram units."""
    need = len(text) * _EM * size / 72.0 / UNIT_INCHES
    return size if need <= room else max(smallest, size * room / need)


def render(board: Board, *, title: str | None = None):
    """The diagram of ``board`` on a new matplotlib figure: ``(figure, layout)``.
    The caller closes the figure (``matplotlib.pyplot.close``)."""
    layout = layout_board(board)
    with matplotlib.rc_context(_RC):
        fig = plt.figure(figsize=(layout.width * UNIT_INCHES, layout.height * UNIT_INCHES))
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_xlim(0.0, layout.width)
        ax.set_ylim(-layout.height, 0.0)
        ax.set_axis_off()
        _draw(ax, layout, element_settings(board), title if title is not None else board.title)
    return fig, layout


def draw_board(board: Board, path: str | Path | None = None, *, title: str | None = None):
    """Draw ``board``'s computer diagram; save it to ``path`` (.svg, .png, .pdf) if given.

    Returns the :class:`~analogsim.diagram.layout.Layout` (positions of every
    symbol and wire, in diagram units) and leaves no figure open."""
    if path is not None and Path(path).suffix.lower() not in FORMATS:
        raise AnalogsimError(f"-o {path}: a diagram is written as {', '.join(FORMATS)}")
    fig, layout = render(board, title=title)
    try:
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            with matplotlib.rc_context(_RC):
                save_figure(fig, path, metadata=_metadata(Path(path).suffix.lower()))
    finally:
        plt.close(fig)
    return layout


def diagram_svg(board: Board, *, title: str | None = None) -> str:
    """The diagram of ``board`` as the text of an SVG file (what a notebook shows of a board)."""
    from ..io.output import figure_bytes

    fig, _ = render(board, title=title)
    try:
        with matplotlib.rc_context(_RC):
            return figure_bytes(fig, "svg", metadata=_metadata(".svg")).decode("utf-8")
    finally:
        plt.close(fig)


def _metadata(suffix: str) -> dict:
    # no dates in the files: a diagram drawn twice is the same file
    if suffix == ".svg":
        return {"Date": None}
    if suffix == ".pdf":
        return {"CreationDate": None, "ModDate": None}
    return {}


def _draw(ax, layout: Layout, settings: dict, title: str) -> None:
    for seg in layout.segments:
        ax.add_line(Line2D([seg.x0, seg.x1], [seg.y0, seg.y1], color="black", lw=0.7, solid_capstyle="projecting"))
    for x, y in layout.dots:
        ax.add_patch(Circle((x, y), 0.045, facecolor="black", edgecolor="none"))
    for p in layout.placed.values():
        draw_symbol(ax, p.element, p.x, p.y, settings[p.designator], (_BIG, _SMALL))
        _net_label(ax, p, layout)
    for name, (x, y) in layout.pens.items():
        _pen(ax, name, x, y, layout.pen_box(name))
    if title:
        room = layout.width - 2 * MARGIN
        per_line = max(20, int(room / (_EM * _TITLE / 72.0 / UNIT_INCHES)))
        lines = textwrap.wrap(title, per_line)[:2]
        size = _TITLE if len(lines) < 2 or len(textwrap.wrap(title, per_line)) <= 2 else _TITLE * 0.8
        ax.text(MARGIN, -MARGIN * 0.6, "\n".join(lines), fontsize=size, ha="left", va="top")


def _net_label(ax, p, layout: Layout) -> None:
    net = p.element.output
    ox, oy = p.out()
    size = _fit(net, p.right - ox - 0.1, _SMALL)
    ax.text(ox + 0.06, oy + 0.05, net, fontsize=size, ha="left", va="bottom", style="italic")


def _pen(ax, name: str, x: float, y: float, where) -> None:
    """A recorder pen: a small chart box hung from the wire it records."""
    x0, y0, x1, y1 = where
    w, h = x1 - x0, y1 - y0
    box = Rectangle((x0, y0), w, h, facecolor="white", edgecolor="black", lw=0.7)
    box.set_gid(f"channel-{name}")
    ax.add_patch(box)
    ax.add_line(Line2D([x - 0.04, x + 0.02, x + 0.08, x + 0.14], [y - 0.2, y - 0.1, y - 0.22, y - 0.12], color="black", lw=0.5))
    ax.text(x + 0.2, y - h / 2, name, fontsize=_fit(name, w - 0.35, _SMALL * 0.9), ha="left", va="center")
