"""The period's symbols, one per element kind: their size and ports (used by
the layout) and how they are drawn (matplotlib patches and text).

Coordinates are diagram units, the origin of a symbol at the middle of its
left edge, y upward.  Conventions of the computer diagrams of the period:

* amplifiers are triangles pointing the way the signal goes, the input gain
  written inside beside each input; an integrator carries a box on its back,
  its IC input entering the top of the box; a limiter shows its clipped
  characteristic;
* a coefficient potentiometer is a circle with its number inside and its
  setting beside it;
* multipliers (×) and function generators (a broken line) are boxes, as are
  comparators (a change-over contact) and anything else;
* references are small terminals marked +1 or -1 (±100 V).
"""

from __future__ import annotations

from dataclasses import dataclass

from matplotlib.lines import Line2D
from matplotlib.patches import PathPatch
from matplotlib.path import Path
from matplotlib.transforms import Affine2D

from ..netlist.writer import format_number

__all__ = ["Shape", "shape_of", "outline", "draw_symbol", "PORT_PITCH"]

#: Vertical distance between two inputs of an amplifier.
PORT_PITCH = 0.24
#: Width of an amplifier's triangle; of an integrator's box.
TRIANGLE = 1.0
IC_BOX = 0.36
POT_RADIUS = 0.3


@dataclass(frozen=True)
class Shape:
    """Size and ports of a symbol, relative to the middle of its left edge."""

    width: float
    height: float
    inputs: tuple[tuple[float, float], ...]  # one (dx, dy) per input, in input order
    output: tuple[float, float]
    ic: tuple[float, float] | None = None  # the IC terminal on top (integrators)


def _spread(n: int) -> list[float]:
    """Port offsets, top to bottom, symmetric about the symbol's axis."""
    return [PORT_PITCH * ((n - 1) / 2 - i) for i in range(n)]


def _amplifier_height(n: int) -> float:
    return max(1.0, PORT_PITCH * (n + 1) + 0.3)


def shape_of(el) -> Shape:
    kind, n = el.kind, len(el.inputs)
    if kind in ("sum", "lim", "inv"):
        h = _amplifier_height(n) if kind != "inv" else 0.8
        w = TRIANGLE if kind != "inv" else 0.8
        return Shape(w, h, tuple((0.0, dy) for dy in _spread(n)), (w, 0.0))
    if kind == "int":
        h = _amplifier_height(n)
        w = IC_BOX + TRIANGLE
        return Shape(w, h, tuple((0.0, dy) for dy in _spread(n)), (w, 0.0), ic=(IC_BOX / 2, h / 2))
    if kind == "pot":
        d = 2 * POT_RADIUS
        return Shape(d, d, ((0.0, 0.0),), (d, 0.0))
    if kind == "mul":
        return Shape(0.8, 0.8, ((0.0, 0.2), (0.0, -0.2)), (0.8, 0.0))
    if kind == "fgen":
        return Shape(1.0, 0.7, ((0.0, 0.0),), (1.0, 0.0))
    if kind == "ref":
        return Shape(0.6, 0.44, (), (0.6, 0.0))
    if kind == "cmp":
        return Shape(1.0, 0.9, tuple((0.0, dy) for dy in _spread(n)), (1.0, 0.0))
    h = max(0.7, PORT_PITCH * (n + 1))
    return Shape(1.0, h, tuple((0.0, dy) for dy in _spread(n)), (1.0, 0.0))


def _triangle(x0, y0, w, h):
    return [(x0, y0 + h / 2), (x0 + w, y0), (x0, y0 - h / 2)]


def _text(ax, x, y, s, size, gid=None, **kw):
    kw.setdefault("ha", "center")
    kw.setdefault("va", "center")
    t = ax.text(x, y, s, fontsize=size, family="DejaVu Sans", **kw)
    if gid:
        t.set_gid(gid)
    return t


def outline(el, x0: float, y0: float) -> Path:
    """The symbol's outline, one path (its pieces as sub-paths)."""
    shape = shape_of(el)
    w, h = shape.width, shape.height
    if el.kind in ("sum", "lim", "inv"):
        return Path(_triangle(x0, y0, w, h) + [(x0, y0 + h / 2)], closed=True)
    if el.kind == "int":
        box = Path.unit_rectangle().transformed(Affine2D().scale(IC_BOX, h).translate(x0, y0 - h / 2))
        tri = Path(_triangle(x0 + IC_BOX, y0, TRIANGLE, h) + [(x0 + IC_BOX, y0 + h / 2)], closed=True)
        return Path.make_compound_path(box, tri)
    if el.kind == "pot":
        return Path.circle((x0 + POT_RADIUS, y0), POT_RADIUS)
    return Path.unit_rectangle().transformed(Affine2D().scale(w, h).translate(x0, y0 - h / 2))


def draw_symbol(ax, el, x0: float, y0: float, settings: dict, fonts) -> None:
    """Draw ``el``'s symbol with its left edge's middle at (x0, y0); ``settings``
    holds the numbers to write (pot setting, IC, limits, table, reference sign).
    The outline is one patch with the gid ``symbol-DESIGNATOR``; the designator
    one text with the gid ``designator-DESIGNATOR``."""
    shape = shape_of(el)
    kind, w, h = el.kind, shape.width, shape.height
    patch = PathPatch(outline(el, x0, y0), facecolor="white", edgecolor="black", lw=1.0)
    patch.set_gid(f"symbol-{el.designator}")
    ax.add_patch(patch)
    if kind in ("sum", "lim"):
        name_at = (x0 + w * 0.5, y0)
    elif kind == "inv":
        name_at = (x0 + w * 0.4, y0)
    elif kind == "int":
        name_at = (x0 + IC_BOX + TRIANGLE * 0.4, y0)
    elif kind == "pot":
        name_at = (x0 + POT_RADIUS, y0)
    elif kind == "ref":
        name_at = (x0 + w / 2, y0 + h / 2 + 0.15)
    elif kind in ("mul", "cmp"):  # clear of the port letters on the left
        name_at = (x0 + w * 0.6, y0 + h * 0.22)
    else:
        name_at = (x0 + w / 2, y0 + h * 0.22)
    big, small = fonts
    _text(ax, *name_at, el.designator, small if kind == "ref" else big, f"designator-{el.designator}",
          weight="normal" if kind == "ref" else "bold")
    _decorate(ax, el, shape, x0, y0, settings, small)


def _decorate(ax, el, shape, x0, y0, settings, small):
    kind, w, h = el.kind, shape.width, shape.height
    if kind in ("sum", "lim", "int"):
        for (dx, dy), inp in zip(shape.inputs, el.inputs):
            _text(ax, x0 + 0.06, y0 + dy, format_number(inp.gain), small, ha="left")
    if kind == "int":
        ic = settings.get("ic")
        if ic is not None and not settings.get("ic_is_net"):
            ax.add_line(_line([x0 + IC_BOX / 2] * 2, [y0 + h / 2, y0 + h / 2 + 0.16]))
            _text(ax, x0 + IC_BOX / 2, y0 + h / 2 + 0.28, f"IC {ic}", small)
    elif kind == "lim":
        # under the triangle: the limiter's characteristic (flat, a slope, flat) and its limits
        cx, cy, s = x0 + 0.14, y0 - h / 2 - 0.17, 0.06
        ax.add_line(_line([cx - 2 * s, cx - s, cx + s, cx + 2 * s], [cy - s, cy - s, cy + s, cy + s], lw=0.8))
        _text(ax, cx + 0.2, cy, f"{settings.get('lo')} … {settings.get('hi')}", small, ha="left")
    elif kind == "pot":
        _text(ax, x0 + POT_RADIUS, y0 + POT_RADIUS + 0.17, settings.get("k", ""), small)
        ax.add_line(_line([x0 + POT_RADIUS] * 2, [y0 - POT_RADIUS, y0 - POT_RADIUS - 0.12]))
        ax.add_line(_line([x0 + POT_RADIUS - 0.1, x0 + POT_RADIUS + 0.1], [y0 - POT_RADIUS - 0.12] * 2))
    elif kind == "mul":
        _text(ax, x0 + w / 2, y0 - 0.14, "×", small * 1.6)
        for (dx, dy), port in zip(shape.inputs, ("x", "y")):
            _text(ax, x0 + 0.06, y0 + dy, port, small * 0.9, ha="left")
    elif kind == "fgen":
        xs = [x0 + w * f for f in (0.18, 0.38, 0.58, 0.82)]
        ys = [y0 - h * f for f in (0.36, 0.28, 0.06, 0.0)]
        ax.add_line(_line(xs, ys, lw=0.8))
        _text(ax, x0 + w / 2, y0 - h / 2 - 0.15, settings.get("table", ""), small)
    elif kind == "ref":
        _text(ax, x0 + w / 2, y0, settings.get("value", ""), small * 1.15, weight="bold")
    elif kind == "cmp":
        # the change-over contact: a blade from the output side to the a contact
        cx, cy = x0 + w * 0.55, y0 - h * 0.2
        ax.add_line(_line([cx + 0.22, cx - 0.18], [cy, cy + 0.12], lw=0.8))
        ax.add_line(_line([cx - 0.24, cx - 0.14], [cy + 0.12, cy + 0.12], lw=0.8))
        ax.add_line(_line([cx - 0.24, cx - 0.14], [cy - 0.1, cy - 0.1], lw=0.8))
        for (dx, dy), port in zip(shape.inputs, ("x", "a", "b")):
            _text(ax, x0 + 0.06, y0 + dy, port, small * 0.9, ha="left")
    elif kind not in ("sum", "int", "inv"):
        _text(ax, x0 + w / 2, y0 - h * 0.2, el.kind, small)


def _line(xs, ys, gid=None, lw=1.0):
    line = Line2D(xs, ys, color="black", lw=lw, solid_capstyle="butt")
    if gid:
        line.set_gid(gid)
    return line
