"""The control panel's model: knobs, mode switch, overload lamps, the last cycle.

It holds no figure: :mod:`analogsim.draw.panel` draws it, and tests drive it
headless.  The board is compiled once, as a sweep of one member over every
knob (:func:`analogsim.compile.retune.retune` sets the dials anew in place), so
turning a knob re-runs the cycle without compiling the board again.  Each pot
becomes a param of its own (``k_P1``) whose formula is the pot's setting, so a
pot set from a problem param follows that param until its own knob is turned.

On a profile with the real machine's imperfections the board is realized for
each setting, its pots set under load one value at a time
(:mod:`analogsim.compile.real`): there every change compiles the board anew,
and the panel says so in its notes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..check import SettingResolver, check_board, errors_of, resolve_params
from ..compile import compile_board
from ..compile.members import fixed_settings, swept_and_derived
from ..compile.retune import retune
from ..elements import ELEMENTS
from ..errors import AnalogsimError, DiagnosticsError
from ..expr import CONSTANTS, parse_expr
from ..machine.profiles import Profile
from ..netlist.ir import Board, Param
from .options import operate_time
from .result import Result
from .run import Machine
from ..verify.budget import resolve_profile

__all__ = ["Knob", "Panel", "MODES", "DIAL_STEP", "SCOPE_SOLVER"]

#: The mode switch of the panel, in the order of its buttons.
MODES = ("IC", "OP", "HOLD", "REP")
#: The step a knob's dial is read to where the profile has none: the REAC's ten-turn dial, 4 digits.
DIAL_STEP = 1e-4
#: The solver of the scope's cycle: an oscilloscope shows a per mille at best, and the cycle must redraw at
#: once; 1e-8 keeps the trace that of a fresh run to 1e-12 although a fresh compile folds the linear
#: network (another order of the same sums: at 1e-6 the step control magnifies that to some 1e-12).
SCOPE_SOLVER = {"rtol": 1e-8, "atol": 1e-10}


@dataclass(frozen=True)
class Knob:
    """One slider of the panel: a pot's dial or a board param."""

    name: str  # what the operator calls it: a pot's designator, a param's name
    param: str  # the board param behind it (a pot's own: ``k_P1``)
    dial: bool  # a pot's dial (0 to 1, in the dial's steps), else a board param
    comment: str  # what it stands for: the pot's comment, the param's
    low: float
    high: float
    step: float  # the dial's resolution

    @property
    def format(self) -> str:
        """The dial's reading as a %-format: a pot to the digits of its steps, a param to 4 figures."""
        if not self.dial:
            return "%10.4g"  # (a fixed width: the reading is redrawn over the last)
        return f"%.{max(0, -math.floor(math.log10(self.step) + 1e-9))}f"


def _pot_param(board: Board, designator: str) -> str:
    taken = {p.name for p in board.params}
    name = f"k_{designator}"
    while name in taken:  # (a board param of that name already)
        name += "_"
    return name


def knob_board(board: Board) -> tuple[Board, list[tuple[str, str]]]:
    """``board`` with every pot's setting moved into a param of its own (its formula the
    setting as written); (designator, param) of each pot, in board order."""
    params, elements, pots = list(board.params), [], []
    for el in board.elements:
        dial = ELEMENTS[el.kind].dial_param
        if dial is not None and el.param(dial) is not None:
            name = _pot_param(board, el.designator)
            params.append(Param(name, parse_expr(el.param(dial), el.location), el.comment, el.location))
            el = replace(el, params=tuple((k, name if k == dial else v) for k, v in el.params))
            pots.append((el.designator, name))
        elements.append(el)
    return replace(board, params=tuple(params), elements=tuple(elements)), pots


def _given(param: Param) -> bool:
    """A param given as a number (``pi`` and ``e`` count as numbers), not computed from others."""
    return not (param.expr.names - CONSTANTS.keys())


def _param_range(value: float) -> tuple[float, float]:
    if value == 0:
        return -1.0, 1.0
    return (min(0.0, 2 * value), max(0.0, 2 * value))


class Panel:
    """The front panel of a patched machine in repetitive operation.

    ``set(name, value)`` turns a knob (a pot by designator, or a board param);
    ``press(mode)`` throws the mode switch; ``result`` is the last cycle (IC, then
    OP for the operate time or the repetitive period), ``lamps`` its overload lamps.
    ``figure`` draws the panel (:mod:`analogsim.draw.panel`), ``show()`` opens it."""

    def __init__(self, board: Board, profile: str | Profile | None = None, params: dict | None = None,
                 xy: tuple[str, str] | None = None, period: float | None = None, reset: float = 0.0,
                 samples: int = 401, **solver):
        if period is not None and not (math.isfinite(period) and period > 0 and 0 <= reset < period):
            raise AnalogsimError(f"repetitive period {period!r} with IC time {reset!r}: expected a positive period "
                                 "and 0 <= IC time < period (machine seconds)")
        self.board = board
        self.xy = tuple(xy) if xy else None
        self.period, self.reset = period, float(reset)
        self.samples = int(samples)
        self.solver = {**SCOPE_SOLVER, **{k: v for k, v in solver.items() if v is not None}}
        self.knob_board, pots = knob_board(board)
        self._pot_params = dict(pots)
        self.overrides: dict[str, float] = {}
        resolve_params(board, params)  # (an unknown param is said here)
        self.overrides.update({k: float(v) for k, v in (params or {}).items()})
        self.mode = "REP"
        self.modes = MODES
        self.notes: list[str] = []
        self._view = None
        self._listeners: list = []
        self._set_profile(profile)
        channels = list(self._result.traces)
        for name in self.xy or ():
            if name not in channels:
                raise AnalogsimError(f"xy {' '.join(self.xy)}: the board has no channel {name!r} (channels: {', '.join(channels)})")

    # -- set-up ----------------------------------------------------------------------------
    def _set_profile(self, profile) -> None:
        """Compile the board for ``profile`` once (a sweep of one member over every knob)."""
        self.profile = resolve_profile(self.knob_board, profile)
        kb = self.knob_board
        values = resolve_params(kb, self.overrides)
        resolver = SettingResolver(kb, values, set(kb.drivers()))
        self.knobs = self._knobs(kb, values, resolver)
        self.fixed = [p.name for p in self.board.params if _given(p) and p.name not in {k.param for k in self.knobs}]
        self._retunable = self.profile.nonideal is None
        self.notes = [n for n in self.notes if not n.startswith("profile ")]
        if self._retunable:
            sweep = {k.param: [values[k.param]] for k in self.knobs}
            self._compiled = compile_board(kb, profile=self.profile, params=self.overrides, sweep=sweep or None)
        else:
            self._compiled = None
            self.notes.append(f"profile {self.profile.name}: the real machine's board is realized for each setting "
                              "(its pots set under load, its imperfections built in), so each change compiles the board anew")
        if self.fixed:
            self.notes.append(f"params {', '.join(self.fixed)} are compiled into settings a knob cannot move "
                              "(a table, a gain): set them with params= or --set")
        self._run()

    def _knobs(self, kb: Board, values: dict, resolver: SettingResolver) -> list[Knob]:
        """A knob per pot and per board param given as a number that only pot settings and ICs read."""
        step = self.profile.pot_resolution or DIAL_STEP
        knobs = []
        for designator, param in self._pot_params.items():
            el = kb.element(designator)
            knobs.append(Knob(designator, param, True, el.comment, 0.0, 1.0, step))
        for p in self.board.params:
            if not _given(p) or fixed_settings(kb, resolver, swept_and_derived(kb, {p.name})):
                continue
            low, high = _param_range(values[p.name])
            knobs.append(Knob(p.name, p.name, False, p.comment, low, high, DIAL_STEP * (high - low)))
        return knobs

    # -- the controls ----------------------------------------------------------------------
    def knob(self, name: str) -> Knob:
        for k in self.knobs:
            if k.name == name or k.param == name:
                return k
        raise AnalogsimError(f"the panel has no knob {name!r} (knobs: {', '.join(k.name for k in self.knobs) or 'none'}"
                             + (f"; compiled in: {', '.join(self.fixed)}" if self.fixed else "") + ")")

    def value(self, name: str) -> float:
        """A knob's setting now (a pot whose setting is a formula: what the formula gives)."""
        return float(resolve_params(self.knob_board, self.overrides)[self.knob(name).param])

    def values(self) -> dict[str, float]:
        """Every knob's setting now, by name."""
        params = resolve_params(self.knob_board, self.overrides)
        return {k.name: float(params[k.param]) for k in self.knobs}

    def set(self, name: str, value: float) -> None:
        """Turn a knob: a pot by designator (its setting 0 to 1) or a board param; the cycle
        runs again from IC (in HOLD the trace stays as it was until the mode changes)."""
        knob = self.knob(name)
        value = float(value)
        if not math.isfinite(value):
            raise AnalogsimError(f"{name}: expected a finite setting, got {value!r}")
        trial = {**self.overrides, knob.param: value}
        errors = errors_of(check_board(self.knob_board, profile=self.profile, params=trial))
        if errors:  # a setting the machine cannot take (a pot above 1): refused, said
            raise DiagnosticsError(errors)
        before, self.overrides = self.overrides, trial
        if self.mode not in ("REP", "IC"):
            self._changed()
            return
        try:
            self._run()
        except AnalogsimError:  # (a run that fails leaves the knob where it was; the dials are set from it anew)
            self.overrides = before
            raise

    def press(self, mode: str) -> None:
        """Throw the mode switch: IC resets, OP runs one cycle, HOLD freezes the trace, REP re-runs at every change."""
        mode = mode.upper()
        if mode not in MODES:
            raise AnalogsimError(f"mode {mode!r}: expected one of {', '.join(MODES)}")
        self.mode = mode
        if mode != "HOLD":
            self._run()
        else:
            self._changed()

    def rerun(self) -> None:
        """One more cycle from IC with the settings as they are (what REP does over and over;
        on a profile without memory it repeats the last)."""
        if self.mode != "HOLD":
            self._run()

    def set_profile(self, profile) -> None:
        """Change the machine the board runs on (``ideal``, ``reac``, ...), keeping the settings."""
        self._set_profile(profile)

    # -- what it shows ---------------------------------------------------------------------
    @property
    def result(self) -> Result:
        """The last cycle, as the record of a run (in IC mode: the ICs alone)."""
        return self._result

    @property
    def lamps(self) -> dict[str, bool]:
        """Every amplifier's overload lamp (the outputs with a lamp): lit if it overloaded in the last cycle."""
        lit = {o.element for o in self._result.overloads}
        return {d: d in lit for d in self.amplifiers}

    @property
    def peaks(self) -> dict[str, float]:
        """The peak of every lit lamp's amplifier, machine units."""
        return {o.element: o.peak for o in self._result.overloads}

    def status(self) -> str:
        """The status line: the mode, the lit lamps with their peaks."""
        lit = ", ".join(f"{o.element} peak {o.peak:+.3f} at {o.peak_time:.3g} s" for o in self._result.overloads)
        return f"{self.mode}  {self.profile.name}  " + (f"OVERLOAD {lit}" if lit else "no overload")

    @property
    def view(self):
        """The panel drawn (:class:`analogsim.draw.panel.PanelView`: its sliders and buttons by name)."""
        if self._view is None:
            from ..draw.panel import PanelView

            self._view = PanelView(self)
        return self._view

    @property
    def figure(self):
        """The matplotlib figure of the panel (drawn on first use)."""
        return self.view.figure

    def close(self) -> None:
        """Close the panel's figure (if it was drawn)."""
        if self._view is not None:
            import matplotlib.pyplot as plt

            plt.close(self._view.figure)
            self._view = None

    def show(self) -> None:
        import matplotlib.pyplot as plt

        self.figure  # noqa: B018  (draws it)
        plt.show()

    def on_change(self, listener) -> None:
        """``listener()`` is called after every change of the result, a setting or the mode."""
        self._listeners.append(listener)

    # -- the cycle ---------------------------------------------------------------------------
    def _compiled_now(self):
        if self._retunable:
            return retune(self._compiled, self.overrides) if self._compiled.knobs is not None else self._compiled
        return compile_board(self.knob_board, profile=self.profile, params=self.overrides)

    def _run(self) -> None:
        compiled = self._compiled_now()
        order = {el.designator: i for i, el in enumerate(self.board.elements)}
        self.amplifiers = sorted((d for d, _ in compiled.watched), key=lambda d: order.get(d, len(order)))
        machine = Machine(compiled, samples=self.samples, **self.solver)
        if self.mode != "IC":
            until = (self.period - self.reset) if self.period else operate_time(self.knob_board, compiled)
            machine.op(until, samples=self.samples)
        self._result = machine.result()
        self._changed()

    def _changed(self) -> None:
        for listener in self._listeners:
            listener()
