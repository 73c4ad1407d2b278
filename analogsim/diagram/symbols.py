"""The period's symbols: their size and ports (used by the layout) and how they
are drawn (matplotlib patches and text).

A kind names its symbol's shape (``ElementRule.symbol.shape``); :data:`SHAPES`
holds a drawer for each shape this module knows, and a shape it does not know
is drawn by the generic :class:`Box`, a labelled box with the element's inputs
and output.  Coordinates are diagram units, the origin of a symbol at the
middle of its left edge, y upward.  Conventions of the computer diagrams of
the period:

* amplifiers are triangles pointing the way the signal goes, the input gain
  written inside beside each input (a high-gain amplifier, whose feedback runs
  through other elements, marked ∞); an integrator carries a box on its back,
  its IC input entering the top of the box; a limiter shows its clipped
  characteristic;
* a coefficient potentiometer is a circle with its number inside and its
  setting beside it;
* multipliers (×) and function generators (a broken line) are boxes, as are
  relay comparators (a change-over contact) and anything else;
* references are small terminals marked +1 or -1 (±100 V);
* a servo resolver is a box with its rotor, a transport delay one with e^(-sτ);
* a track-and-hold is an amplifier with its holding capacitor on its back and
  the relay's contact in its input line.
"""

from __future__ import annotations

from dataclasses import dataclass

from matplotlib.lines import Line2D
from matplotlib.patches import PathPatch
from matplotlib.path import Path
from matplotlib.transforms import Affine2D

from ..elements import ELEMENTS
from ..netlist.writer import format_number

__all__ = ["Shape", "Box", "SHAPES", "drawer_of", "shape_of", "margins_of", "IC_HOOK", "outline", "draw_symbol", "PORT_PITCH"]

#: Room for a line of small text beside an outline; for the settings written under it.
TEXT_ROOM = 0.08
SETTINGS_ROOM = 0.3
#: Vertical distance between two inputs of an amplifier.
PORT_PITCH = 0.24
#: Width of an amplifier's triangle; of an integrator's box.
TRIANGLE = 1.0
IC_BOX = 0.36
#: How far above an integrator a patched IC's wire turns down into its IC terminal.
IC_HOOK = 0.25
POT_RADIUS = 0.3


@dataclass(frozen=True)
class Shape:
    """Size and ports of a symbol, relative to the middle of its left edge."""

    width: float
    height: float
    inputs: tuple[tuple[float, float], ...]  # one (dx, dy) per input, in input order
    output: tuple[float, float]
    ic: tuple[float, float] | None = None  # the IC terminal on top (integrators)


def _spread(n: int, pitch: float = PORT_PITCH) -> list[float]:
    """Port offsets, top to bottom, symmetric about the symbol's axis."""
    return [pitch * ((n - 1) / 2 - i) for i in range(n)]


def _ports(n: int, pitch: float = PORT_PITCH) -> tuple[tuple[float, float], ...]:
    return tuple((0.0, dy) for dy in _spread(n, pitch))


def _amplifier_height(n: int) -> float:
    return max(1.0, PORT_PITCH * (n + 1) + 0.3)


def _triangle(x0, y0, w, h):
    return [(x0, y0 + h / 2), (x0 + w, y0), (x0, y0 - h / 2)]


def _rectangle(x0, y0, w, h) -> Path:
    return Path.unit_rectangle().transformed(Affine2D().scale(w, h).translate(x0, y0 - h / 2))


def _text(ax, x, y, s, size, gid=None, **kw):
    kw.setdefault("ha", "center")
    kw.setdefault("va", "center")
    t = ax.text(x, y, s, fontsize=size, family="DejaVu Sans", **kw)
    if gid:
        t.set_gid(gid)
    return t


def _line(xs, ys, gid=None, lw=1.0):
    line = Line2D(xs, ys, color="black", lw=lw, solid_capstyle="butt")
    if gid:
        line.set_gid(gid)
    return line


def _input_marks(ax, el, shape: Shape, x0, y0, small) -> None:
    """Beside each input, inside the symbol: its gain, or else its port's name."""
    rule = ELEMENTS[el.kind]
    if rule.gains:
        for (dx, dy), inp in zip(shape.inputs, el.inputs):
            _text(ax, x0 + 0.06, y0 + dy, format_number(inp.gain), small, ha="left")
    elif rule.ports:
        for (dx, dy), port in zip(shape.inputs, rule.ports):
            _text(ax, x0 + 0.06, y0 + dy, port, small * 0.9, ha="left")


class Box:
    """The generic symbol, and the base of the others: a box with the inputs on
    its left, the output on its right, the designator in its upper half and the
    kind's label (its name, if it has none) in the lower; settings underneath."""

    #: the designator in the small font, not bold (a reference's, above its terminal)
    small_designator = False

    def shape(self, el) -> Shape:
        n = len(el.inputs)
        return Shape(1.0, max(0.7, PORT_PITCH * (n + 1)), _ports(n), (1.0, 0.0))

    def outline(self, shape: Shape, x0: float, y0: float) -> Path:
        return _rectangle(x0, y0, shape.width, shape.height)

    def margins(self, shape: Shape, text: str | None) -> tuple[float, float]:
        """The room (above, below) the outline that the symbol's writing takes."""
        return (TEXT_ROOM, SETTINGS_ROOM if text else TEXT_ROOM)

    def name_at(self, shape: Shape, x0: float, y0: float) -> tuple[float, float]:
        return (x0 + shape.width / 2, y0 + shape.height * 0.22)

    def decorate(self, ax, el, shape: Shape, x0, y0, text, small) -> None:
        _input_marks(ax, el, shape, x0, y0, small)
        _text(ax, x0 + shape.width / 2, y0 - shape.height * 0.2, ELEMENTS[el.kind].symbol.label or el.kind, small)
        self.settings(ax, shape, x0, y0, text, small)

    def settings(self, ax, shape: Shape, x0, y0, text, small) -> None:
        """The settings text, under the symbol."""
        if text:
            _text(ax, x0 + shape.width / 2, y0 - shape.height / 2 - 0.15, text, small)


class Amplifier(Box):
    """A summing amplifier: a triangle, the input gains inside."""

    def shape(self, el) -> Shape:
        n = len(el.inputs)
        return Shape(TRIANGLE, _amplifier_height(n), _ports(n), (TRIANGLE, 0.0))

    def outline(self, shape, x0, y0):
        return Path(_triangle(x0, y0, shape.width, shape.height) + [(x0, y0 + shape.height / 2)], closed=True)

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width * 0.5, y0)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _input_marks(ax, el, shape, x0, y0, small)
        self.settings(ax, shape, x0, y0, text, small)


class HighGain(Amplifier):
    """A high-gain amplifier: the triangle with no feedback of its own, marked ∞ (its gain)."""

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width * 0.4, y0 + 0.1)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _text(ax, x0 + shape.width * 0.4, y0 - 0.16, ELEMENTS[el.kind].symbol.label, small * 1.5)
        super().decorate(ax, el, shape, x0, y0, text, small)


class Inverter(Amplifier):
    """A sign changer: a smaller triangle, nothing written beside its input."""

    def shape(self, el) -> Shape:
        return Shape(0.8, 0.8, _ports(len(el.inputs)), (0.8, 0.0))

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width * 0.4, y0)


class Limiter(Amplifier):
    """A summer with a feedback limiter: under the triangle, its characteristic
    (flat, a slope, flat) and its limits."""

    def margins(self, shape, text):
        return (TEXT_ROOM, SETTINGS_ROOM)

    def settings(self, ax, shape, x0, y0, text, small):
        cx, cy, s = x0 + 0.14, y0 - shape.height / 2 - 0.17, 0.06
        ax.add_line(_line([cx - 2 * s, cx - s, cx + s, cx + 2 * s], [cy - s, cy - s, cy + s, cy + s], lw=0.8))
        _text(ax, cx + 0.2, cy, text or "", small, ha="left")


class Integrator(Box):
    """An integrator: the IC box on the back of the triangle, the IC written on top."""

    def shape(self, el) -> Shape:
        n = len(el.inputs)
        h = _amplifier_height(n)
        w = IC_BOX + TRIANGLE
        return Shape(w, h, _ports(n), (w, 0.0), ic=(IC_BOX / 2, h / 2))

    def outline(self, shape, x0, y0):
        h = shape.height
        box = _rectangle(x0, y0, IC_BOX, h)
        tri = Path(_triangle(x0 + IC_BOX, y0, TRIANGLE, h) + [(x0 + IC_BOX, y0 + h / 2)], closed=True)
        return Path.make_compound_path(box, tri)

    def name_at(self, shape, x0, y0):
        return (x0 + IC_BOX + TRIANGLE * 0.4, y0)

    def margins(self, shape, text):
        # the IC written on top; a patched IC's wire comes in from above instead
        return (0.4 if text is not None else IC_HOOK + 0.1, TEXT_ROOM)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        h = shape.height
        _input_marks(ax, el, shape, x0, y0, small)
        if text is not None:
            ax.add_line(_line([x0 + IC_BOX / 2] * 2, [y0 + h / 2, y0 + h / 2 + 0.16]))
            _text(ax, x0 + IC_BOX / 2, y0 + h / 2 + 0.28, text, small)


class Potentiometer(Box):
    """A coefficient potentiometer: a circle, its setting above, grounded below."""

    def shape(self, el) -> Shape:
        d = 2 * POT_RADIUS
        return Shape(d, d, _ports(len(el.inputs)), (d, 0.0))

    def outline(self, shape, x0, y0):
        return Path.circle((x0 + POT_RADIUS, y0), POT_RADIUS)

    def name_at(self, shape, x0, y0):
        return (x0 + POT_RADIUS, y0)

    def margins(self, shape, text):
        return (0.3, 0.17)  # the setting above, the ground below

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _text(ax, x0 + POT_RADIUS, y0 + POT_RADIUS + 0.17, text or "", small)
        ax.add_line(_line([x0 + POT_RADIUS] * 2, [y0 - POT_RADIUS, y0 - POT_RADIUS - 0.12]))
        ax.add_line(_line([x0 + POT_RADIUS - 0.1, x0 + POT_RADIUS + 0.1], [y0 - POT_RADIUS - 0.12] * 2))


class Multiplier(Box):
    """A multiplier: a box with its label (×) and its ports' names."""

    def shape(self, el) -> Shape:
        return Shape(0.8, 0.8, _ports(len(el.inputs), 0.4), (0.8, 0.0))

    def name_at(self, shape, x0, y0):  # clear of the port names on the left
        return (x0 + shape.width * 0.6, y0 + shape.height * 0.22)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _text(ax, x0 + shape.width / 2, y0 - 0.14, ELEMENTS[el.kind].symbol.label, small * 1.6)
        _input_marks(ax, el, shape, x0, y0, small)
        self.settings(ax, shape, x0, y0, text, small)


class Function(Box):
    """A diode function generator: a box with a broken line, its table's name below."""

    def shape(self, el) -> Shape:
        return Shape(1.0, 0.7, _ports(len(el.inputs)), (1.0, 0.0))

    def decorate(self, ax, el, shape, x0, y0, text, small):
        w, h = shape.width, shape.height
        xs = [x0 + w * f for f in (0.18, 0.38, 0.58, 0.82)]
        ys = [y0 - h * f for f in (0.36, 0.28, 0.06, 0.0)]
        ax.add_line(_line(xs, ys, lw=0.8))
        _text(ax, x0 + w / 2, y0 - h / 2 - 0.15, text or "", small)


class Reference(Box):
    """A reference terminal: its value (with its sign) inside, the designator above."""

    small_designator = True

    def shape(self, el) -> Shape:
        return Shape(0.6, 0.44, _ports(len(el.inputs)), (0.6, 0.0))

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width / 2, y0 + shape.height / 2 + 0.15)

    def margins(self, shape, text):
        return (0.26, TEXT_ROOM)  # the designator above

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _text(ax, x0 + shape.width / 2, y0, text or "", small * 1.15, weight="bold")


class Relay(Multiplier):
    """A relay comparator: a box with its change-over contact, a blade from the
    output side to the a contact, and its ports' names."""

    def shape(self, el) -> Shape:
        return Shape(1.0, 0.9, _ports(len(el.inputs)), (1.0, 0.0))

    def decorate(self, ax, el, shape, x0, y0, text, small):
        cx, cy = x0 + shape.width * 0.55, y0 - shape.height * 0.2
        ax.add_line(_line([cx + 0.22, cx - 0.18], [cy, cy + 0.12], lw=0.8))
        ax.add_line(_line([cx - 0.24, cx - 0.14], [cy + 0.12, cy + 0.12], lw=0.8))
        ax.add_line(_line([cx - 0.24, cx - 0.14], [cy - 0.1, cy - 0.1], lw=0.8))
        _input_marks(ax, el, shape, x0, y0, small)
        self.settings(ax, shape, x0, y0, text, small)


class TrackHold(Integrator):
    """A track-and-hold: an amplifier with a box on its back, where the relay's
    contact opens the input line; its holding capacitor drawn across it above,
    its label under it."""

    def shape(self, el) -> Shape:
        n = len(el.inputs)
        h = _amplifier_height(n)
        w = IC_BOX + TRIANGLE
        return Shape(w, h, _ports(n), (w, 0.0))

    def decorate(self, ax, el, shape, x0, y0, text, small):
        h, w = shape.height, shape.width
        _input_marks(ax, el, shape, x0, y0, small)
        cx, cy = x0 + IC_BOX / 2, y0 - h * 0.36
        ax.add_line(_line([cx - 0.12, cx + 0.1], [cy, cy + 0.1], lw=0.8))  # the open contact
        top, mid = y0 + h / 2 + 0.14, x0 + IC_BOX + TRIANGLE * 0.5
        ax.add_line(_line([cx, cx, mid - 0.04], [y0 + h / 2, top, top], lw=0.8))  # the capacitor's leads
        ax.add_line(_line([mid + 0.04, w + x0 - 0.06, w + x0 - 0.06], [top, top, y0 + 0.04], lw=0.8))
        for dx in (-0.04, 0.04):  # its plates
            ax.add_line(_line([mid + dx] * 2, [top - 0.09, top + 0.09], lw=0.8))
        _text(ax, x0 + w / 2, y0 - h / 2 - 0.15, ELEMENTS[el.kind].symbol.label, small)


class Resolver(Box):
    """A servo resolver: a box with the rotor (a circle, its shaft at an angle)
    and the ports' names; which winding and the angle range underneath."""

    def shape(self, el) -> Shape:
        return Shape(1.0, 0.9, _ports(len(el.inputs), 0.4), (1.0, 0.0))

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width * 0.62, y0 + shape.height * 0.26)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        cx, cy, r = x0 + shape.width * 0.62, y0 - shape.height * 0.14, 0.17
        ax.add_patch(PathPatch(Path.circle((cx, cy), r), facecolor="none", edgecolor="black", lw=0.8))
        ax.add_line(_line([cx, cx + 0.8 * r], [cy, cy + 0.6 * r], lw=0.8))
        _input_marks(ax, el, shape, x0, y0, small)
        self.settings(ax, shape, x0, y0, text, small)


class Delay(Box):
    """A transport delay: a box with its transfer function e^(-sτ), its delay underneath."""

    def shape(self, el) -> Shape:
        return Shape(1.1, 0.7, _ports(len(el.inputs)), (1.1, 0.0))

    def name_at(self, shape, x0, y0):
        return (x0 + shape.width / 2, y0 + shape.height * 0.2)

    def decorate(self, ax, el, shape, x0, y0, text, small):
        _text(ax, x0 + shape.width / 2, y0 - shape.height * 0.18, ELEMENTS[el.kind].symbol.label, small * 1.1)
        self.settings(ax, shape, x0, y0, text, small)


#: shape name (``ElementRule.symbol.shape``) -> its drawer
SHAPES: dict[str, Box] = {
    "box": Box(),
    "amplifier": Amplifier(),
    "inverter": Inverter(),
    "limiter": Limiter(),
    "integrator": Integrator(),
    "potentiometer": Potentiometer(),
    "multiplier": Multiplier(),
    "function": Function(),
    "reference": Reference(),
    "relay": Relay(),
    "track-hold": TrackHold(),
    "resolver": Resolver(),
    "high-gain": HighGain(),
    "delay-line": Delay(),
}


def drawer_of(el) -> Box:
    """The drawer of ``el``'s symbol; the generic box for a shape not in :data:`SHAPES`."""
    return SHAPES.get(ELEMENTS[el.kind].symbol.shape, SHAPES["box"])


def shape_of(el) -> Shape:
    return drawer_of(el).shape(el)


def margins_of(el, text: str | None) -> tuple[float, float]:
    """The room (above, below) ``el``'s outline that its writing takes, ``text`` its settings."""
    drawer = drawer_of(el)
    return drawer.margins(drawer.shape(el), text)


def outline(el, x0: float, y0: float) -> Path:
    """The symbol's outline, one path (its pieces as sub-paths)."""
    drawer = drawer_of(el)
    return drawer.outline(drawer.shape(el), x0, y0)


def draw_symbol(ax, el, x0: float, y0: float, text: str | None, fonts) -> None:
    """Draw ``el``'s symbol with its left edge's middle at (x0, y0); ``text`` is
    its settings as written on the diagram (None: none to write).  The outline
    is one patch with the gid ``symbol-DESIGNATOR``; the designator one text
    with the gid ``designator-DESIGNATOR``."""
    drawer = drawer_of(el)
    shape = drawer.shape(el)
    patch = PathPatch(drawer.outline(shape, x0, y0), facecolor="white", edgecolor="black", lw=1.0)
    patch.set_gid(f"symbol-{el.designator}")
    ax.add_patch(patch)
    big, small = fonts
    _text(ax, *drawer.name_at(shape, x0, y0), el.designator, small if drawer.small_designator else big,
          f"designator-{el.designator}", weight="normal" if drawer.small_designator else "bold")
    drawer.decorate(ax, el, shape, x0, y0, text, small)
