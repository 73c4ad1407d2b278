"""What a diagram draws, in points of the output sheet (``analogsim draw --geometry``).

``{"sheet": [width, height], "elements": [{"name", "box": [x0, y0, x1, y1], "nets"}],
"pens": [{"name", "net", "box"}], "wires": [{"net", "points": [[x, y], ...]}],
"junctions": [[x, y], ...]}``: the origin at the sheet's top left corner, y
downward (as in the SVG); ``nets`` are the nets an element connects to.  A
wire is one orthogonal polyline of one net, and every drawn wire segment is
on one.  :mod:`.figures` computes the figures of a drawing from it.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import AnalogsimError
from ..io.output import write_text
from .layout import UNIT_INCHES, Layout, connections

__all__ = ["geometry", "write_geometry", "PT"]

#: Points of the sheet per diagram unit.
PT = UNIT_INCHES * 72.0


def _pt(x: float, y: float) -> list[float]:
    # diagram units have y upward from the sheet's top edge; the sheet's points go down
    return [round(x * PT, 3), round(-y * PT + 0.0, 3)]


def _box(x0: float, y0: float, x1: float, y1: float) -> list[float]:
    a, b = _pt(x0, y1), _pt(x1, y0)
    return a + b


def geometry(layout: Layout) -> dict:
    """The geometry of ``layout`` (see the module's doc)."""
    nets: dict[str, set[str]] = {d: {p.element.output} for d, p in layout.placed.items()}
    for net, _src, dst, _port in connections(layout.board):
        nets[dst].add(net)
    channels = {ch.name: ch.net for ch in layout.board.channels}
    return {
        "sheet": [round(layout.width * PT, 3), round(layout.height * PT, 3)],
        "elements": [
            {"name": d, "box": _box(*p.box()), "nets": sorted(nets[d])} for d, p in layout.placed.items()
        ],
        "pens": [{"name": name, "net": channels[name], "box": _box(*layout.pen_box(name))} for name in layout.pens],
        "wires": [{"net": w.net, "points": [_pt(x, y) for x, y in w.points]} for w in layout.wires],
        "junctions": [_pt(x, y) for x, y in layout.dots],
    }


def write_geometry(layout: Layout, path: str | Path) -> None:
    """Write the geometry of ``layout`` to ``path`` as JSON."""
    path = Path(path)
    if path.suffix.lower() != ".json":
        raise AnalogsimError(f"--geometry {path}: the geometry is written as .json")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(geometry(layout), indent=1) + "\n", what="geometry")
