"""The compiled board: what the runtime needs to run a board, grouped by what it is for."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..elements.history import Histories
from ..elements.modes import ModeLock
from ..machine.profiles import Profile
from ..netlist.ir import Board, Element

__all__ = ["Batch", "CompiledBoard", "Functions", "Knobs", "MachineModes", "StateLayout", "Timing"]


@dataclass(frozen=True)
class StateLayout:
    """The nets in schedule order and the states (the integrators) with their ICs."""

    net_names: list[str]
    states: list[Element]  # the element behind each state, in state order
    ic_numbers: dict[int, float]  # state index -> its IC, where that is a number
    ic_nets: dict[int, int]  # state index -> the net index its IC comes from

    @property
    def n_states(self) -> int:
        return len(self.states)

    def net_index(self, name: str) -> int:
        return self.net_names.index(name)

    def initial_state(self, nets: Callable) -> np.ndarray:
        """IC mode: every integrator takes its IC (numbers first, then IC nets read with ``nets(t, x)``)."""
        x = np.zeros(self.n_states)
        for i, v in self.ic_numbers.items():
            x[i] = v
        if self.ic_nets:
            values = nets(0.0, x)
            for i, k in self.ic_nets.items():
                x[i] = values[k]
        return x


@dataclass(frozen=True)
class Functions:
    """The generated functions of ``source`` (``_nets``, ``_rhs``, ``_rhs_batch``).

    In a sweep or an ensemble ``rhs`` and ``nets_point`` are member 0's; ``nets``
    is member 0's too in an ensemble, and every member's in a sweep."""

    source: str
    rhs: Callable  # f(t, x) -> dx/dt for one state x of shape (n,)
    nets_point: Callable  # every net's value for one state, with the scalar helpers (fast)
    nets: Callable  # every net's value; x may be (n,), (n, m) or a trajectory
    rhs_batch: Callable  # f(t, y) with y the (n*m,) ravel of an (n, m) batch of unrelated states


@dataclass(frozen=True)
class Batch:
    """The per-instant batch functions of a sweep's or an ensemble's compile.

    The nets that are the same for every member (``shared``) are floats in
    them.  ``rhs`` assumes what the sweep and the ensemble give it: the states
    that do not depend on the member start equal in every member (they then
    stay equal, their derivatives being one float for all)."""

    source: str  # the text of _nets_batch, _rhs_batch and _nets_members
    rhs: Callable  # f(t, y), y the (n*members,) ravel of (n, members), at one instant t
    nets: Callable  # f(t, x) at one instant t for x of shape (n, members)
    members: Callable  # f(t, x) at many instants: t (P, 1), x (n, P, members); a shared net may be (P, 1)
    shared: frozenset[int]  # net indices of the nets every member shares
    ensemble: int | None  # members of an ensemble compile, else None (a sweep)
    noise: bool  # the members differ in their noise records (an ensemble of a board with noise generators)


@dataclass(frozen=True)
class Timing:
    """What machine time does to the nets: where the solver must stop."""

    affine_nets: frozenset[int]  # nets constant or affine in machine time (time bases)
    rates: np.ndarray  # dx/dt of the integrators whose inputs are constant, else 0
    corners: list[tuple[int, tuple[float, ...]]]  # (net index, breakpoints) of each input with corners
    sources: list[Callable]  # more segment boundaries: f(t0, t1) -> times in (t0, t1) (noise samples)


@dataclass(frozen=True)
class MachineModes:
    """The right-hand sides of the modes other than OP (the real machine's).

    None: nothing moves in HOLD, and in IC nothing but the integrators, which
    jump to their ICs."""

    hold: Callable | None = None  # f(t, x) in HOLD: integrator inputs disconnected
    reset: Callable | None = None  # f(t, x) in IC: integrators held at their ICs


@dataclass(frozen=True)
class Knobs:
    """The settings of a sweep's compile that can be set anew without compiling again
    (:func:`analogsim.compile.retune.retune`): each per-member constant of a pot's dial,
    the array every batch namespace shares and the one-state namespace holding member 0's."""

    settings: dict[str, tuple[Element, str]]  # constant name -> (element, setting)
    arrays: dict[str, np.ndarray]  # constant name -> its values, one per member (shared, set in place)
    one_state: dict  # the globals of the one-state code


@dataclass
class CompiledBoard:
    """A board ready to run: generated functions, state layout, watched outputs."""

    board: Board
    profile: Profile
    params: dict[str, float]
    freeze: dict[str, float]
    layout: StateLayout
    functions: Functions
    timing: Timing
    watched: list[tuple[str, int]]  # (designator, net index) of every output with an overload lamp
    batch: Batch | None = None  # a sweep's or an ensemble's compile only
    # the switch positions of the comparators and limiters, which the one-state code reads and
    # the runtime locks between switching instants (None: the board has no switching element)
    modes: ModeLock | None = None
    mode_rhs: MachineModes = field(default_factory=MachineModes)
    # the pasts of the transport delays, which their code reads and the runtime records
    # (None: the board has no delay)
    histories: Histories | None = None
    solver_hint: dict = field(default_factory=dict)  # solver settings the set-up needs (e.g. stiff lags)
    notes: list[str] = field(default_factory=list)  # said in every result of this board
    knobs: Knobs | None = None  # a sweep's compile: its dials, to be set anew (analogsim.compile.retune)

    # -- the most used parts, by their own names
    @property
    def net_names(self) -> list[str]:
        return self.layout.net_names

    @property
    def state_elements(self) -> list[Element]:
        return self.layout.states

    @property
    def n_states(self) -> int:
        return self.layout.n_states

    def net_index(self, name: str) -> int:
        return self.layout.net_index(name)

    @property
    def source(self) -> str:
        return self.functions.source

    @property
    def rhs(self) -> Callable:
        return self.functions.rhs

    @property
    def nets(self) -> Callable:
        return self.functions.nets

    @property
    def nets_point(self) -> Callable:
        return self.functions.nets_point

    @property
    def rhs_batch(self) -> Callable:
        """f(t, y) for a batch: the members of a sweep or an ensemble, else unrelated states."""
        return self.batch.rhs if self.batch is not None else self.functions.rhs_batch

    def initial_state(self) -> np.ndarray:
        """IC mode: every integrator takes its IC (numbers first, then IC nets)."""
        # in a sweep, ``nets`` gives an IC net that depends on the swept param per member;
        # one state takes member 0's, as ``rhs`` does
        return self.layout.initial_state(self.functions.nets_point)

    def reset_state(self, x: np.ndarray) -> np.ndarray:
        """The state just after the IC relays close from state ``x`` (repetitive operation)."""
        return self.initial_state()

    def net_values(self, t, x) -> np.ndarray:
        """Every net's value: shape (n_nets,) for one state, (n_nets, m) for m states."""
        values = self.nets(t, x)
        out = np.empty((len(values),) + np.shape(x)[1:])
        for k, v in enumerate(values):
            out[k] = v  # constants broadcast along the samples
        return out

    def segment_times(self, t0: float, x0: np.ndarray, t1: float) -> list[float]:
        """Times in (t0, t1) at which a function generator driven by a time base
        passes one of its breakpoints (and the sources' times: noise samples).

        ``x0`` is one state (n,) or, for a sweep's compile, every member's (n, m):
        then each member's time base counts (the same times for all unless the
        time base depends on the swept param)."""
        timing = self.timing
        times: set[float] = set()
        for source in timing.sources:
            times.update(float(t) for t in source(t0, t1))
        if not timing.corners:
            return sorted(times)
        x0 = np.asarray(x0, dtype=float)
        if x0.ndim == 1:
            rates = timing.rates
        else:  # each member's constant rates (time bases), from the batch right-hand side
            affine = np.array([self.net_index(el.output) in timing.affine_nets for el in self.state_elements], dtype=bool)
            rates = np.asarray(self.rhs_batch(t0, x0.reshape(-1))).reshape(x0.shape) * affine[:, None]
        now = self.nets(t0, x0)
        ahead = self.nets(t0, x0 + rates)  # one second later, if affine
        for k, xs in timing.corners:
            if k not in timing.affine_nets:
                continue
            c0 = np.atleast_1d(np.asarray(now[k], dtype=float))
            c1 = np.atleast_1d(np.asarray(ahead[k], dtype=float)) - c0
            c0, c1 = np.broadcast_arrays(c0, c1)
            moving = c1 != 0
            for xb in xs:
                t = t0 + (xb - c0[moving]) / c1[moving]
                inside = (t > t0 + 1e-12) & (t < t1 - 1e-12)
                times.update(float(v) for v in np.unique(t[inside]))
        return sorted(times)
