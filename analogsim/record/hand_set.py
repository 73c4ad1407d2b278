"""A board set up by hand, many times over: one member per set-up, each with
its own setting errors and component tolerances, all run in one batch.

The model (``docs/record.md``, "What the REAC's own column says"):

* **pots**: an operator sets each dial to the coefficient ``k`` with an
  error of standard deviation ``sigma`` (dial units: the dial reads 0 to 1),
  and the dial then stands at the nearest step of its resolution:
  ``round(k + sigma·z)``, ``z`` standard normal, one per pot and member.  The
  REAC's pots were set under load, by reading their output, so the load on a
  wiper is part of that reading and not a separate error;
* **function generators**: a diode function generator's straight-line
  segments run between breakpoints whose values are set on pots as well, so
  every breakpoint value carries the same setting error (one ``z`` per
  breakpoint and member), and the output is the straight line between the
  two set breakpoints around the input;
* **resistors and capacitors**: each input resistor, feedback resistor and
  integrating capacitor is off its nominal value by a fraction drawn
  uniformly within its tolerance, so an input gain ``Rf/Ri`` (a summer's) or
  ``1/(Ri·C)`` (an integrator's) is off by the ratio;
* **multipliers**: a static gain error drawn uniformly within its tolerance;
* **the machine**: the ``reac`` profile's clipping and its static
  imperfections (finite amplifier gain, capacitor leakage, drift).  Its lags
  (amplifier bandwidth, servo lag, dielectric absorption) settle and cannot
  move a rest value, so they are left out; they would make the batch stiff.

Every member-dependent number ends up where a batch can give each member its
own value (:mod:`analogsim.runtime.sweep`): a pot's setting, or a frozen net
(the output of a function generator whose input is frozen).  A gain error on
an input fed by a pot that feeds nothing else is carried by that pot; on any
other input a trimming pot is patched in front of it, with the input's gain
raised by :data:`TRIM_HEADROOM` so that the trim can also raise the gain.
With the tolerances off the members are the ideal machine, and with
``sigma = 0`` as well every member is the board itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..check import SettingResolver, resolve_params
from ..compile import compile_board
from ..compile.real import Namer, realize
from ..elements import ELEMENTS
from ..elements.summer import SUMMER
from ..errors import BoardError
from ..expr import parse_expr
from ..machine.profiles import PROFILES, Profile
from ..netlist.ir import Board, Element, Input, Param
from ..runtime.batch import BatchSolve
from ..runtime.options import solver_settings

__all__ = ["Tolerances", "HandSet", "Settled", "TRIM_HEADROOM", "member_profile", "settle"]

#: A trimming pot's input gain is raised by this fraction, so the pot (which
#: only attenuates) can give the input anything within ±10 % of its gain.
TRIM_HEADROOM = 0.1
#: A member's rest: every integrator's rate below this (machine units per second), as in ``table1``.
REST_RATE = 1e-9
#: A member beyond this many machine units has diverged (a machine without clipping).
BLOW_UP = 1e3
#: Machine seconds between two looks at whether the members are at rest.
CHUNK = 100.0
#: Machine seconds between two looks at the members' amplifier outputs (for the overloads).
LOOK = 2.0
#: A member still moving this many times as long as half the members took to come to
#: rest is taken as not settling (a set-up oscillating at its clip, or too lightly damped).
PATIENCE = 2.0
#: Machine seconds after which a batch is stopped whatever its members do (as ``table1``).
MAX_TIME = 20000.0
#: The solver's relative tolerance: a rest value does not depend on how exactly the way there was followed.
RTOL = 1e-6


@dataclass(frozen=True)
class Tolerances:
    """Component tolerances of the hand-set machines: each value lies uniformly
    within ± this fraction of its nominal value (``None``: the ideal machine)."""

    resistor: float = 5e-4
    capacitor: float = 5e-4
    multiplier: float = 5e-3

    def describe(self) -> str:
        return (f"resistors within ±{self.resistor * 100:g} %, capacitors within ±{self.capacitor * 100:g} %, "
                f"multipliers' static gain error within ±{self.multiplier * 100:g} % (each uniform)")


def member_profile(tolerances: Tolerances | None) -> Profile:
    """The machine the members are set up on: the ``reac`` profile's clipping and
    static imperfections (its lags and pot loading out), or the ideal machine."""
    if tolerances is None:
        return PROFILES["ideal"]
    reac = PROFILES["reac"]
    static = replace(reac.nonideal, dial=False, pot_loading=None, set_under_load=False, bandwidth=None,
                     servo_lag=None, absorption=None, multiplier_error=None)
    return reac.with_(nonideal=static)


def _flat(profile: Profile) -> Profile:
    """What a realized board is compiled on: the clip level, no other limit."""
    ni = profile.nonideal
    clip = profile.clip if ni is not None and ni.clipping else None
    return Profile(name=profile.name, description=profile.description, clip=clip, overload=profile.overload)


def _table_param(rule) -> str | None:
    return next((spec.name for spec in rule.params if spec.kind == "table"), None)


def _uniform(rng, members: int, width: float) -> np.ndarray:
    return rng.uniform(-width, width, members)


@dataclass
class _Edges:
    """The gain factor of every amplifier input (designator, input index) and of every
    multiplier's output (its static error), one value per member."""

    inputs: dict[tuple[str, int], np.ndarray] = field(default_factory=dict)
    outputs: dict[str, np.ndarray] = field(default_factory=dict)


class HandSet:
    """``members`` hand-set copies of ``board``: their draws, and the board that
    gives each its own settings (:attr:`board`; the values from :meth:`sweep`)."""

    def __init__(self, board: Board, members: int, rng: np.random.Generator, tolerances: Tolerances | None):
        self.original = board
        self.members = int(members)
        self.tolerances = tolerances
        self.machine = member_profile(tolerances)
        self.profile = _flat(self.machine)
        self.resolution = self.machine.pot_resolution if tolerances is not None else None
        base = realize(board, self.machine).board if self.machine.nonideal is not None else board
        self._draw(base, rng)
        self.board = self._rewrite(base)

    # -- the draws ------------------------------------------------------------------------
    def _draw(self, base: Board, rng) -> None:
        """One standard normal per dial and per breakpoint of every function table, and the
        gain factors of the components (none with the tolerances off), in board order."""
        m, tol = self.members, self.tolerances
        self.z_dials = {el.designator: rng.standard_normal(m) for el in base.elements if ELEMENTS[el.kind].dial_param}
        self.z_tables = {tb.name: rng.standard_normal((m, len(tb.x))) for tb in base.tables}
        self.edges = _Edges()
        for el in self.original.elements if tol is not None else ():
            rule = ELEMENTS[el.kind]
            if rule.family == "amplifier" and el.inputs:
                if rule.integrates:  # 1/(Ri·C): the capacitor is the amplifier's own part
                    own = 1.0 / (1.0 + _uniform(rng, m, tol.capacitor))
                else:  # Rf/Ri: the feedback resistor is
                    own = 1.0 + _uniform(rng, m, tol.resistor)
                for i, _ in enumerate(el.inputs):
                    self.edges.inputs[(el.designator, i)] = own / (1.0 + _uniform(rng, m, tol.resistor))
            elif rule.family == "multiplier":
                self.edges.outputs[el.designator] = 1.0 + _uniform(rng, m, tol.multiplier)

    # -- the board ------------------------------------------------------------------------
    def _rewrite(self, base: Board) -> Board:
        """``base`` with every dial a param, each multiplier's error moved onto what reads
        it, and each input's gain factor carried by the pot (or function generator) that
        alone feeds it, or else by a trimming pot patched in front of it."""
        self.base = base
        self.tables = {tb.name: tb for tb in base.tables}
        self.held = {el.designator: el.output for el in base.elements  # function generator -> its frozen output
                     if _table_param(ELEMENTS[el.kind]) is not None and el.inputs}
        self.carried: dict[str, np.ndarray] = {}  # dial or function generator -> factor its output carries
        self.trims: dict[str, np.ndarray] = {}  # param of a trimming pot -> its setting
        readers = _readers(base)
        factors = self._multiplier_errors(readers)
        elements, extra = self._carry_or_trim(base, readers, factors)
        self._nominal = {el.designator: _number(base, el, ELEMENTS[el.kind].dial_param) for el in base.elements
                         if el.designator in self.z_dials}
        dialled = [_dialled(el) if el.designator in self._nominal else el for el in elements]
        params = [*base.params, *(Param(_param_name(d), parse_expr(repr(k))) for d, k in self._nominal.items()),
                  *(Param(name, parse_expr(repr(1.0 / (1.0 + TRIM_HEADROOM)))) for name in self.trims)]
        return replace(base, params=tuple(params), elements=tuple(dialled + extra))

    def _multiplier_errors(self, readers) -> dict[tuple[str, int], np.ndarray]:
        """The inputs' gain factors with each multiplier's static error on the inputs (or
        the pots) its output feeds."""
        factors = dict(self.edges.inputs)
        for d, gain in self.edges.outputs.items():
            for el, i in readers.get(self.original.element(d).output, ()):
                if (el.designator, i) in factors:
                    factors[(el.designator, i)] = factors[(el.designator, i)] * gain
                elif i >= 0 and ELEMENTS[el.kind].dial_param:
                    self.carried[el.designator] = self.carried.get(el.designator, 1.0) * gain
                else:
                    raise BoardError(f"{d} feeds {el.designator}, which has no input gain: its static error cannot be "
                                     "given to each member", el.location)
        return factors

    def _carry_or_trim(self, base: Board, readers, factors) -> tuple[list[Element], list[Element]]:
        """Every element, each input with a gain factor either carried upstream or trimmed;
        and the trimming pots."""
        drivers = base.drivers()
        namer = Namer(base)
        elements, trims = [], []
        for el in base.elements:
            if (el.designator, 0) not in factors:
                elements.append(el)
                continue
            inputs = list(el.inputs)
            for i, inp in enumerate(el.inputs[: len(self.original.element(el.designator).inputs)]):
                f = factors[(el.designator, i)]
                src = drivers.get(inp.net)
                if src is not None and len(readers.get(inp.net, ())) == 1 and (
                        ELEMENTS[src.kind].dial_param or src.designator in self.held):
                    self.carried[src.designator] = self.carried.get(src.designator, 1.0) * f
                    continue
                trim, net = namer.designator(el.designator, "T", "P"), namer.net(inp.net, f"trim{i}")
                self.trims[_param_name(trim)] = f / (1.0 + TRIM_HEADROOM)
                trims.append(Element(trim, _DIAL_RULE.kind, net, (Input(inp.net),), (("k", _param_name(trim)),),
                                     location=el.location))
                inputs[i] = replace(inp, net=net, gain=inp.gain * (1.0 + TRIM_HEADROOM))
            kind = el.kind if ELEMENTS[el.kind].gains else SUMMER.kind  # an inverter is a one-input summer
            elements.append(replace(el, kind=kind, inputs=tuple(inputs)))
        return elements, trims

    # -- one member's settings ------------------------------------------------------------
    def dial(self, value: np.ndarray) -> np.ndarray:
        """Settings as a dial takes them: within 0 to 1, at a step of its resolution."""
        if self.resolution:
            value = np.round(value / self.resolution) * self.resolution
        return np.clip(value, 0.0, 1.0)

    def sweep(self, sigmas, freeze: dict[str, float]) -> dict[str, np.ndarray]:
        """The settings of every machine at each setting error of ``sigmas`` on the board
        frozen at ``freeze``: params and held nets, one value per member, the members
        ordered machine fastest (member ``i·machines + j`` is machine ``j`` at ``sigmas[i]``)."""
        sigmas = np.atleast_1d(np.asarray(sigmas, dtype=float))
        sigma = np.repeat(sigmas, self.members)
        tile = sigmas.size
        out = {}
        for d, k in self._nominal.items():
            out[_param_name(d)] = self.dial(k + sigma * np.tile(self.z_dials[d], tile)) * _tiled(self.carried.get(d), tile)
        out.update({name: np.tile(f, tile) for name, f in self.trims.items()})
        if self.held:
            out.update(self._held(sigma, tile, freeze))
        return out

    def _held(self, sigma: np.ndarray, tile: int, freeze: dict[str, float]) -> dict[str, np.ndarray]:
        """The frozen outputs of the function generators: the straight line between the
        two set breakpoints around the frozen input, times the gain factor it carries."""
        nominal = compile_board(self.base, profile=self.profile, freeze=freeze)
        values = nominal.net_values(0.0, nominal.initial_state())
        exact = self.tolerances is None and not np.any(sigma)
        out = {}
        for d, net in self.held.items():
            el = self.base.element(d)
            if exact:  # the board itself: what its function generator gives
                line = np.full(sigma.size, float(values[nominal.net_index(net)]))
            else:
                tb = self.tables[el.param(_table_param(ELEMENTS[el.kind]))]
                x = float(values[nominal.net_index(el.inputs[0].net)])
                raw = np.asarray(tb.y, dtype=float)[None, :] + sigma[:, None] * np.tile(self.z_tables[tb.name], (tile, 1))
                if self.resolution:
                    raw = np.round(raw / self.resolution) * self.resolution
                line = np.array([np.interp(x, tb.x, row) for row in np.clip(raw, -1.0, 1.0)])
            out[net] = line * _tiled(self.carried.get(d), tile)
        return out


#: The rule whose elements trim an input (a potentiometer).
_DIAL_RULE = next(rule for rule in ELEMENTS.values() if rule.dial_param and not rule.gains)


def _tiled(factor, tile: int):
    return 1.0 if factor is None else np.tile(factor, tile)


def _dialled(el: Element) -> Element:
    """``el`` with its dial set from its param (:func:`_param_name`)."""
    key = ELEMENTS[el.kind].dial_param
    return replace(el, params=tuple((k, _param_name(el.designator) if k == key else v) for k, v in el.params))


def _param_name(designator: str) -> str:
    return f"set_{designator}"


def _number(board: Board, el: Element, key: str) -> float:
    return float(SettingResolver(board, resolve_params(board, {}), set(board.drivers())).number(el, key))


def _readers(board: Board) -> dict[str, list[tuple[Element, int]]]:
    """Net -> every (element, input index) that reads it, an IC taken from it counting."""
    out: dict[str, list[tuple[Element, int]]] = {}
    nets = set(board.drivers())
    for el in board.elements:
        for i, inp in enumerate(el.inputs):
            out.setdefault(inp.net, []).append((el, i))
        if ELEMENTS[el.kind].integrates and el.param("ic") in nets:
            out.setdefault(el.param("ic"), []).append((el, -1))
    return out


@dataclass
class Settled:
    """Where every member came to rest: its readings of the channels (problem units),
    whether it rested (``rest``), rested with an amplifier at the clip (``saturated``),
    diverged, or overloaded on the way; and the machine time the batch ran."""

    readings: dict[str, np.ndarray]
    rest: np.ndarray
    saturated: np.ndarray
    diverged: np.ndarray
    overloaded: np.ndarray
    machine_time: float

    @property
    def settled(self) -> np.ndarray:
        """The members that came to rest on a reading: at rest, nothing at the clip."""
        return self.rest & ~self.saturated & ~self.diverged


def settle(board: Board, profile: Profile, freeze: dict[str, float], sweep: dict[str, np.ndarray],
           max_time: float = MAX_TIME, patience: float = PATIENCE, channels=("Hr", "Hi")) -> Settled:
    """Run every member of ``board`` (``sweep``: its settings) frozen at ``freeze`` until
    each is at rest or has diverged; or until ``max_time`` machine seconds, or ``patience``
    times as long as it took half the members to come to rest, have passed."""
    if not sweep:
        raise BoardError("a batch of hand-set members needs their settings (a sweep of at least one setting)")
    compiled = compile_board(board, profile=profile, freeze=freeze, sweep=sweep)
    m = len(next(iter(sweep.values())))
    n = compiled.n_states
    options, guard = solver_settings(compiled, {"max_steps": 0, "diverge": 0, "rtol": RTOL}, hints=("method",), members=m)
    # no lamps: a member's peaks are looked at once a machine second (a lamp's exact instant
    # for each of a thousand members would cost more than the runs)
    watched = [k for _, k in compiled.watched]
    # the watched outputs are recorded at the samples (the solve keeps no states there)
    solve = BatchSolve(compiled.batch.rhs, compiled.batch.members, n, m, [], compiled.profile.overload, options,
                       guard, watched, compiled)
    y = np.repeat(compiled.initial_state()[:, None], m, axis=1).reshape(-1)
    shared = np.array([compiled.net_index(el.output) in compiled.batch.shared for el in compiled.state_elements], bool)
    solve.look(np.array([0.0]), y[:, None])  # (the ICs: recorded as a sample is)
    peak = _drained_peaks(solve, m)
    diverged = np.zeros(m, bool)
    t, half = 0.0, None
    while True:
        x = y.reshape(n, m)
        size = np.max(np.abs(x[~shared]), axis=0, initial=0.0)
        blown = ~np.isfinite(size) | (size > BLOW_UP)
        if blown.any():  # off the machine: its integrators reset, its reading none
            diverged |= blown
            x[np.ix_(~shared, blown)] = 0.0
        rate = np.max(np.abs(compiled.batch.rhs(t, y).reshape(n, m)), axis=0, initial=0.0)
        rest = (rate < REST_RATE) & ~diverged
        if half is None and np.count_nonzero(rest) * 2 >= m:
            half = max(t, CHUNK)
        if (rest | diverged).all() or t >= max_time or (half is not None and t >= patience * half):
            break
        samples = t + np.arange(LOOK, CHUNK + 0.5 * LOOK, LOOK)
        run = solve.solve(t, t + CHUNK, y, samples, ())
        peak = np.maximum(peak, _drained_peaks(solve, m))
        y, t = np.ascontiguousarray(run.y_end), t + CHUNK
    nets = compiled.batch.nets(t, y.reshape(n, m))
    clip = compiled.profile.clip
    saturated = np.zeros(m, bool)
    for k in watched if clip is not None else ():
        saturated |= np.abs(np.broadcast_to(nets[k], (m,))) >= clip - 1e-9
    scale = {ch.name: (ch.net, float(ch.scale)) for ch in board.channels}
    readings = {name: np.broadcast_to(nets[compiled.net_index(scale[name][0])], (m,)) * scale[name][1] for name in channels}
    return Settled(readings, rest, saturated & rest, diverged, peak > compiled.profile.overload, t)


def _drained_peaks(solve: BatchSolve, m: int) -> np.ndarray:
    """The largest |output| of any watched amplifier of each member over the samples the
    batch recorded since the last look, which it then lets go."""
    _, recorded = solve.drain()  # (watched, members, samples)
    return np.abs(recorded).max(axis=(0, 2)) if recorded.size else np.zeros(m)
