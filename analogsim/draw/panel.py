"""The control panel drawn: the oscilloscope, the knobs, the mode switch, the lamps.

Only matplotlib's own widgets (Slider, Button, RadioButtons), so the panel works
on any interactive backend (TkAgg, QtAgg; in Jupyter ``%matplotlib widget``) and
headless on Agg, where tests move its sliders with synthetic events.  The model
(:class:`analogsim.runtime.panel.Panel`) knows nothing of this figure; the view
listens to it and redraws only the artists that change.

This module does not import :mod:`analogsim.draw.plot`, which puts matplotlib
on the headless backend for the pictures written to files.
"""

from __future__ import annotations

import textwrap

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import to_hex
from matplotlib.patches import Circle, Rectangle
from matplotlib.transforms import IdentityTransform
from matplotlib.widgets import Button, RadioButtons, Slider

from ..errors import AnalogsimError
from ..machine.profiles import PROFILES

__all__ = ["PanelView"]

_LIT, _DARK = "#e8261c", "#3a3a3a"
_SCREEN, _TRACE = "#0b1a10", ("#6cff8c", "#ffd75e", "#7fd4ff", "#ff9ee0", "#c6ff6c", "#ffffff")
_ROW = 0.42  # inches per knob


def _blits(canvas) -> bool:
    """Whether ``canvas`` can save a region and draw over it (Agg and the interactive backends)."""
    return bool(getattr(canvas, "supports_blit", False)) and all(
        hasattr(canvas, name) for name in ("copy_from_bbox", "restore_region", "blit"))


class PanelView:
    """The figure of one panel; ``sliders`` and ``buttons`` by name, for tests and scripts."""

    def __init__(self, panel):
        self.panel = panel
        knobs = panel.knobs
        height = max(6.5, 1.4 + _ROW * len(knobs))
        self.figure = plt.figure(figsize=(13, height))
        self.figure.canvas.manager and self.figure.canvas.manager.set_window_title(
            f"analogsim panel: {panel.board.title or panel.board.path or 'board'}")
        self._inch = 1.0 / height  # one inch of the figure's height, in figure fractions
        self._syncing = False
        self._scope()
        self._lamps()
        self._switches()
        self.sliders: dict[str, Slider] = {}
        self.figure.text(0.60, 1.0 - 0.3 * self._inch, "knobs: the pots' dials and the board's params" if knobs else
                         "no pots or params to turn", fontsize=9)
        for row, knob in enumerate(knobs):
            self._slider(row, knob)
        self.message = ""
        self.status = self.figure.text(0.02, 0.012, "", family="monospace", fontsize=8.5)
        # what a knob changes is drawn over the saved screen (blitting), the rest only when all is drawn
        self._background = None
        self._dirty: set[str] = set()  # sliders moved since the screen was saved
        self._drawn: dict[str, float] = {}  # each slider's setting on the saved screen
        self._shown: dict[str, str] = {}  # each lamp's colour and the status line on the saved screen
        self._limits = None
        self.figure.canvas.mpl_connect("draw_event", self._saved)
        panel.on_change(self.update)
        self.update(full=True)

    # -- the parts ---------------------------------------------------------------------------
    def _scope(self) -> None:
        top = 1.0 - 0.55 * self._inch
        self.scope = ax = self.figure.add_axes((0.05, 0.36, 0.50, top - 0.36))
        ax.set_facecolor(_SCREEN)
        ax.grid(True, color="#1f4a2a", lw=0.6)
        for level in (-1.0, 1.0):
            ax.axhline(level, color="#8a3a3a", lw=0.7, ls="--")
            if self.panel.xy:
                ax.axvline(level, color="#8a3a3a", lw=0.7, ls="--")
        ax.set_ylim(-1.25, 1.25)
        board = self.panel.board
        ax.set_title(board.title or board.path or "board", fontsize=10, loc="left")
        if self.panel.xy:
            x, y = self.panel.xy
            ax.set_xlim(-1.25, 1.25)
            ax.set_xlabel(f"{x} (machine units)")
            ax.set_ylabel(f"{y} (machine units)")
            (line,) = ax.plot([], [], color=_TRACE[0], lw=1.1, animated=True)
            self.lines = {(x, y): line}
        else:
            names = list(self.panel.result.traces)
            self.lines = {n: ax.plot([], [], color=_TRACE[i % len(_TRACE)], lw=1.1, label=n, animated=True)[0]
                          for i, n in enumerate(names)}
            ax.set_xlabel("time in the cycle (machine s)")
            ax.set_ylabel("machine units")
            ax.legend(loc="upper right", fontsize=8, facecolor=_SCREEN, labelcolor="#dddddd", edgecolor="#1f4a2a")

    def _lamps(self) -> None:
        names = self.panel.amplifiers
        ax = self.lamp_axes = self.figure.add_axes((0.05, 0.17, 0.50, 0.11))
        ax.set_axis_off()
        ax.set_title("overload lamps", fontsize=9, loc="left")
        per_row = max(1, min(len(names), 16))
        rows = max(1, -(-len(names) // per_row))
        ax.set_xlim(0, per_row)
        ax.set_ylim(0, rows)
        self.lamp_patches: dict[str, Circle] = {}
        for i, name in enumerate(names):
            cx, cy = i % per_row + 0.5, rows - (i // per_row) - 0.55
            lamp = Circle((cx, cy), 0.22, color=_DARK, transform=ax.transData)
            ax.add_patch(lamp)
            net = self.panel.board.element(name).output
            ax.text(cx, cy - 0.34, f"{name}\n{net}", ha="center", va="top", fontsize=7)
            self.lamp_patches[name] = lamp
        ax.set_aspect("equal", adjustable="box", anchor="W")

    def _switches(self) -> None:
        self.buttons: dict[str, Button] = {}
        for i, mode in enumerate(self.panel.modes):
            ax = self.figure.add_axes((0.05 + 0.07 * i, 0.06, 0.06, 0.06))
            button = Button(ax, mode)
            button.on_clicked(lambda _event, m=mode: self._press(m))
            self.buttons[mode] = button
        # the machine the panel opened on (perhaps changed by --nonideal), and the shipped profiles
        self._profiles = {self.panel.profile.name: self.panel.profile}
        self._profiles.update((name, name) for name in PROFILES if name not in self._profiles)
        ax = self.figure.add_axes((0.34, 0.045, 0.10, 0.09))
        ax.set_title("profile", fontsize=8, loc="left")
        self.profiles = RadioButtons(ax, list(self._profiles), active=0)
        self.profiles.on_clicked(self._profile)

    def _slider(self, row: int, knob) -> None:
        top = 1.0 - (0.7 + _ROW * row) * self._inch
        ax = self.figure.add_axes((0.64, top - 0.16 * self._inch, 0.24, 0.16 * self._inch))
        comment = textwrap.shorten(knob.comment, 58, placeholder="…") if knob.comment else ""
        # (on the figure, not the slider's axes: a slider moved redraws its axes, not this)
        self.figure.text(0.64, top + 0.06 * self._inch, f"{knob.name}  {comment}", fontsize=7.5, va="bottom")
        slider = Slider(ax, knob.name, knob.low, knob.high, valinit=self._clamped(knob, self.panel.value(knob.name)),
                        valstep=knob.step if knob.dial else None, valfmt=knob.format)
        slider.label.set_fontsize(8)
        # the reading in a box of its own width, so that a new one covers the old on the saved screen
        slider.valtext.set_fontfamily("monospace")
        slider.valtext.set_bbox({"facecolor": "white", "edgecolor": "none", "pad": 1.5})
        slider.drawon = False  # (the view draws it: see redraw)
        slider.on_changed(lambda value, k=knob: self._turn(k, value))
        self.sliders[knob.name] = slider

    @staticmethod
    def _clamped(knob, value: float) -> float:
        return float(min(knob.high, max(knob.low, value)))

    # -- what the widgets do -------------------------------------------------------------------
    def _turn(self, knob, value: float) -> None:
        if self._syncing:
            return
        try:
            self.panel.set(knob.name, value)
            self.message = ""
        except AnalogsimError as err:  # a setting the machine cannot take: said, the knob put back
            self.message = str(err).splitlines()[0]
            self._sync()
            self._draw()

    def _press(self, mode: str) -> None:
        self.panel.press(mode)
        self._background = None  # the buttons' colours: drawn anew whole
        self.figure.canvas.draw_idle()

    def _profile(self, name: str) -> None:
        try:
            self.panel.set_profile(self._profiles[name])
            self.message = ""
        except AnalogsimError as err:
            self.message = str(err).splitlines()[0]
            self._draw()

    # -- redraw ------------------------------------------------------------------------------
    def update(self, full: bool = False) -> None:
        """Show the panel's last cycle, lamps, mode and knobs."""
        result = self.panel.result
        if self.panel.xy:
            (x, y), line = next(iter(self.lines.items()))
            line.set_data(result.traces[x], result.traces[y])
        else:
            for name, line in self.lines.items():
                line.set_data(result.t, result.traces[name])
            end = float(result.t[-1]) if result.t.size and result.t[-1] > 0 else 1.0
            if end != self._limits:
                self.scope.set_xlim(0.0, end)
                self._limits, full = end, True
        for name, lit in self.panel.lamps.items():
            if name in self.lamp_patches:
                self.lamp_patches[name].set_color(_LIT if lit else _DARK)
        for mode, button in self.buttons.items():
            color = "#f2c14e" if mode == self.panel.mode else "0.85"
            if button.color != color:
                button.color = button.hovercolor = color
                button.ax.set_facecolor(color)
                full = True
        self._sync()
        self._draw(full)

    def _sync(self) -> None:
        """Every slider at its knob's setting (a pot set from a param follows it)."""
        self._syncing = True
        try:
            values = self.panel.values()
            for knob in self.panel.knobs:
                slider = self.sliders[knob.name]
                value = self._clamped(knob, values[knob.name])
                if not np.isclose(slider.val, value, rtol=0, atol=1e-15):
                    slider.set_val(value)
                if slider.val != self._drawn.get(knob.name, slider.valinit):
                    self._dirty.add(knob.name)
        finally:
            self._syncing = False

    def _animated(self):
        """What every redraw draws anew: the traces (the rest is painted into the saved screen when it changes)."""
        return list(self.lines.values())

    def _on_screen(self) -> dict[str, str]:
        return {**{name: to_hex(lamp.get_facecolor()) for name, lamp in self.lamp_patches.items()},
                "": self.status.get_text()}

    def _saved(self, event) -> None:
        """After a full draw: the screen without what moves, saved (where the canvas can blit);
        then what moves drawn over it, on whatever drew the rest (a window, a file)."""
        canvas = event.canvas
        if canvas is self.figure.canvas and _blits(canvas):
            self._background = canvas.copy_from_bbox(self.figure.bbox)
            self._drawn = {name: slider.val for name, slider in self.sliders.items()}
            self._shown = self._on_screen()
            self._dirty.clear()
        for artist in self._animated():
            artist.draw(event.renderer)

    def _draw(self, full: bool = False) -> None:
        notes = "  |  ".join(self.panel.notes)
        self.status.set_text("  ".join(s for s in (self.panel.status(), self.message, notes) if s))
        self.redraw(full)

    def _anew(self, artist, x0: float, y0: float, x1: float, y1: float) -> None:
        """``artist`` drawn over its old self: its place (display pixels) painted over first."""
        eraser = Rectangle((x0, y0), x1 - x0, y1 - y0, transform=IdentityTransform(),
                           facecolor=self.figure.get_facecolor(), edgecolor="none")
        eraser.set_figure(self.figure)
        self.figure.draw_artist(eraser)
        self.figure.draw_artist(artist)

    def _slider_anew(self, slider) -> None:
        """A moved slider (its axes has no background of its own; the handle reaches past the track's ends)."""
        box = slider.ax.get_window_extent()
        pad = 6.0 * self.figure.dpi / 72.0
        left = min(box.x0 - pad, slider.label.get_window_extent(self.figure.canvas.get_renderer()).x0 - 1.0)  # (the label too)
        self._anew(slider.ax, left, box.y0, box.x1 + pad, box.y1)

    def _paint_changes(self) -> bool:
        """The moved sliders, the lamps that changed and a new status line painted into the
        saved screen; whether anything was."""
        shown = self._on_screen()
        changed = [key for key, value in shown.items() if self._shown.get(key) != value]
        for name in self._dirty:
            self._slider_anew(self.sliders[name])
            self._drawn[name] = self.sliders[name].val
        for key in changed:
            if key:  # a lamp: a circle and a pixel round it
                box = self.lamp_patches[key].get_window_extent()
                self._anew(self.lamp_patches[key], box.x0 - 1.5, box.y0 - 1.5, box.x1 + 1.5, box.y1 + 1.5)
            else:  # the status line: the strip along the bottom, up to a line and a half above its foot
                top = self.status.get_position()[1] * self.figure.bbox.height + 1.5 * self.status.get_fontsize() * self.figure.dpi / 72
                self._anew(self.status, 0.0, 0.0, self.figure.bbox.width, top)
        painted = bool(self._dirty or changed)
        self._dirty.clear()
        self._shown = shown
        return painted

    def redraw(self, full: bool = False) -> None:
        """The knobs moved, the traces and lamps drawn over the saved screen (all of it
        drawn anew where the canvas cannot blit, or when the screen itself changed)."""
        canvas = self.figure.canvas
        if full or self._background is None or not _blits(canvas):
            canvas.draw_idle()
            return
        canvas.restore_region(self._background)
        if self._paint_changes():  # what changed, painted into the saved screen, which is saved again
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        for artist in self._animated():
            self.figure.draw_artist(artist)
        canvas.blit(self.figure.bbox)
