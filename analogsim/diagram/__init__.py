"""Computer diagrams of boards, drawn with the period's symbols (``analogsim draw``).

The layout comes from the board's graph (:mod:`.layout`), the symbols from
:mod:`.symbols`; :func:`draw_board` puts them on a matplotlib figure, the
wires hopping over one another where they cross (:mod:`.hops`), and saves it
as SVG, PNG (at :data:`DPI`) or PDF.  In the SVG every symbol is a group
``symbol-DESIGNATOR`` and every text is text (not outlines), so the
designators, settings and net names of a diagram can be searched and read
back.  What was drawn, in points of the sheet, is :func:`.geometry.geometry`;
its figures (crossings and the like) :func:`.figures.figures`.
"""

from __future__ import annotations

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
from .layout import BIG_PT, MARGIN, SMALL_PT, TITLE_PT, UNIT_INCHES, Layout, layout_board  # noqa: E402
from .hops import crossings, hopped  # noqa: E402
from .metrics import PEN_TEXT  # noqa: E402
from .symbols import draw_symbol  # noqa: E402

__all__ = ["draw_board", "diagram_svg", "render", "element_settings", "layout_board", "placement_hints", "Hint", "Layout", "FORMATS", "DPI", "UNIT_INCHES", "WIRE_PT"]

#: What ``analogsim draw -o`` writes, by suffix; the resolution of a PNG (7-pt text legible).
FORMATS = (".svg", ".png", ".pdf")
DPI = 200
#: The width of a wire (points).
WIRE_PT = 0.7
_BIG, _SMALL, _TITLE = BIG_PT, SMALL_PT, TITLE_PT
# text stays text in an SVG; no random ids, so a diagram drawn twice is the same file
_RC = {"svg.fonttype": "none", "svg.hashsalt": "analogsim", "font.family": "DejaVu Sans"}


def render(board: Board, *, title: str | None = None):
    """The diagram of ``board`` on a new matplotlib figure: ``(figure, layout)``.
    The caller closes the figure (``matplotlib.pyplot.close``)."""
    layout = layout_board(board, title)
    with matplotlib.rc_context(_RC):
        fig = plt.figure(figsize=(layout.width * UNIT_INCHES, layout.height * UNIT_INCHES))
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_xlim(0.0, layout.width)
        ax.set_ylim(-layout.height, 0.0)
        ax.set_axis_off()
        _draw(ax, layout, element_settings(board))
    return fig, layout


def draw_board(board: Board, path: str | Path | None = None, *, title: str | None = None, dpi: float = DPI):
    """Draw ``board``'s computer diagram; save it to ``path`` (.svg, .png at ``dpi``,
    .pdf) if given.

    Returns the :class:`~analogsim.diagram.layout.Layout` (positions of every
    symbol and wire, in diagram units) and leaves no figure open."""
    if path is not None and Path(path).suffix.lower() not in FORMATS:
        raise AnalogsimError(f"-o {path}: a diagram is written as {', '.join(FORMATS)}")
    fig, layout = render(board, title=title)
    try:
        if path is not None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            with matplotlib.rc_context(_RC):
                save_figure(fig, path, dpi=dpi, metadata=_metadata(Path(path).suffix.lower()))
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


def _draw(ax, layout: Layout, settings: dict) -> None:
    over = crossings(layout.wires)
    for i, wire in enumerate(layout.wires):
        xs, ys = hopped(wire.points, {j: x for (w, j), x in over.items() if w == i})
        line = Line2D(xs, ys, color="black", lw=WIRE_PT, solid_capstyle="projecting", solid_joinstyle="miter")
        line.set_gid(f"wire-{i}")
        ax.add_line(line)
    for x, y in layout.dots:
        ax.add_patch(Circle((x, y), 0.045, facecolor="black", edgecolor="none"))
    for p in layout.placed.values():
        draw_symbol(ax, p.element, p.x, p.y, settings[p.designator], (_BIG, _SMALL))
        _net_label(ax, p, layout)
    for name, (x, y) in layout.pens.items():
        _pen(ax, name, x, y, layout.pen_box(name))
    if layout.title:
        ax.text(MARGIN, -MARGIN * 0.6, "\n".join(layout.title), fontsize=_TITLE, ha="left", va="top", linespacing=1.2)


def _net_label(ax, p, layout: Layout) -> None:
    net = p.element.output
    ox, oy = p.out()
    if p.turned:  # its output on the left
        ax.text(ox - 0.06, oy + 0.05, net, fontsize=_SMALL, ha="right", va="bottom", style="italic")
    else:
        ax.text(ox + 0.06, oy + 0.05, net, fontsize=_SMALL, ha="left", va="bottom", style="italic")


def _pen(ax, name: str, x: float, y: float, where) -> None:
    """A recorder pen: a small chart box hung from the wire it records."""
    x0, y0, x1, y1 = where
    w, h = x1 - x0, y1 - y0
    box = Rectangle((x0, y0), w, h, facecolor="white", edgecolor="black", lw=0.7)
    box.set_gid(f"channel-{name}")
    ax.add_patch(box)
    ax.add_line(Line2D([x - 0.04, x + 0.02, x + 0.08, x + 0.14], [y - 0.2, y - 0.1, y - 0.22, y - 0.12], color="black", lw=0.5))
    ax.text(x + PEN_TEXT, y - h / 2, name, fontsize=_SMALL * 0.9, ha="left", va="center")
