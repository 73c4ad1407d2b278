"""The problem, built and checked: variables, coefficients, and its right-hand side.

A :class:`Problem` is the unscaled system of ordinary differential
equations exactly as its file states it, in problem units.  It is
immutable; :meth:`Problem.with_params` gives a new one for a sweep.

The first-order state is laid out variable by variable, in declaration
order, each variable followed by its derivatives below its order::

    var x (order 2), var y (order 1)   →   state = [x, x', y]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Callable, Mapping

import numpy as np

from ..errors import Location, ProblemError
from ..expr import Expr
from .formula import Formula
from .names import call_name, derivative_name, prime_name
from .statements import Statement
from .tables import Table

__all__ = ["Independent", "Variable", "Function", "Output", "ResolvedSystem", "Problem", "derivative_unit"]


@dataclass(frozen=True)
class Independent:
    """The independent variable and the range the problem is solved over."""

    name: str
    unit: str
    start: float
    stop: float
    location: Location = field(default=Location(), compare=False, repr=False)


@dataclass(frozen=True, eq=False)
class Variable:
    """A dependent variable of order ``order`` (its eq gives derivative ``order``).

    ``maxima[k]`` is the estimated maximum of |derivative k| for k = 0 .. order
    (None where the file gives none); ``max`` is ``maxima[0]``.
    ``initial[k]`` is the initial value of derivative k, k = 0 .. order-1.
    """

    name: str
    unit: str
    order: int
    maxima: Mapping[int, float | None]
    initial: tuple[float, ...]
    location: Location = field(default=Location(), repr=False)

    def __post_init__(self):
        object.__setattr__(self, "maxima", MappingProxyType(dict(self.maxima)))
        object.__setattr__(self, "initial", tuple(float(x) for x in self.initial))

    @property
    def max(self) -> float | None:
        return self.maxima[0]

    def derivative_names(self) -> list[str]:
        """``['x', "x'", "x''"]``: derivatives 0 .. order, as written in files."""
        return [prime_name(self.name, k) for k in range(self.order + 1)]

    def state_names(self) -> list[str]:
        """Derivatives 0 .. order-1: this variable's part of the state."""
        return self.derivative_names()[:-1]


@dataclass(frozen=True, eq=False)
class Function:
    """A coefficient given by an expression of the independent variable.

    ``expr`` uses rewritten names (:mod:`.names`); ``formula`` keeps the text
    as written.
    """

    name: str
    argument: str
    expr: Expr
    formula: Formula
    location: Location = field(default=Location(), repr=False)


@dataclass(frozen=True, eq=False)
class Output:
    """An algebraic output (``output NAME = EXPR``): a function of the state, not a state.

    ``expr`` uses rewritten names (:mod:`.names`); ``formula`` keeps the text
    as written; ``max`` is the estimated maximum magnitude (None if not given).
    """

    name: str
    unit: str
    expr: Expr
    formula: Formula
    max: float | None = None
    location: Location = field(default=Location(), repr=False)


def derivative_unit(unit: str, independent_unit: str, order: int) -> str:
    """Unit of derivative ``order`` of a quantity in ``unit``: ``m``, ``m/s``, ``m/s^2`` ..."""
    if order == 0 or not independent_unit:
        return unit
    per = independent_unit if order == 1 else f"{independent_unit}^{order}"
    if "/" in independent_unit or "*" in independent_unit:
        per = f"({independent_unit})" if order == 1 else f"({independent_unit})^{order}"
    if not unit:
        return f"1/{per}"
    if "/" in unit or "*" in unit:
        return f"({unit})/{per}"
    return f"{unit}/{per}"


@dataclass(frozen=True, eq=False)
class ResolvedSystem:
    """What the right-hand side needs, resolved once per Problem."""

    n: int
    independent: str
    params: Mapping[str, float]
    state_keys: tuple[str, ...]  # rewritten names: x, x__d1, y
    calls: tuple[tuple[str, Callable], ...]  # (call name, env -> value), in dependency order
    chains: tuple[tuple[int, int], ...]  # (i, j): d state[i] = state[j]
    equations: tuple[tuple[int, Callable], ...]  # (i, env -> value): d state[i] = eq
    outputs: tuple[tuple[str, Callable], ...] = ()  # (output name, env -> value)


@dataclass(frozen=True, eq=False)
class Problem:
    """An unscaled problem in problem units, ready to solve or scale.

    Attributes
    ----------
    title : str
    independent : Independent
        name, unit, start, stop.
    params : Mapping[str, float]
        every param, evaluated (after overrides).
    variables : Mapping[str, Variable]
        in declaration order.
    equations : Mapping[str, Expr]
        variable name → expression of its highest derivative, with rewritten
        names (``x__d1`` for x', ``a0__call`` for a0(t); see
        :func:`analogsim.problem.names.split_name`).
    formulas : Mapping[str, Formula]
        variable name → the eq's right side as written, with its location.
    tables : Mapping[str, Table]
        name → table (unpacks as ``x, y``; ``.corners``; callable).
    functions : Mapping[str, Function]
    statements : tuple[Statement, ...]
        what the file said, in order; the problem is rebuilt from these.
    path : str
        the file (or ``"<string>"``).
    overrides : Mapping[str, float]
        params replaced by :meth:`with_params`.
    outputs : Mapping[str, Output]
        algebraic outputs (``output NAME = EXPR``), in declaration order.
    resolved : ResolvedSystem
        the right-hand side's compiled parts (:mod:`analogsim.problem.build`).
    """

    title: str
    independent: Independent
    params: Mapping[str, float]
    variables: Mapping[str, Variable]
    equations: Mapping[str, Expr]
    formulas: Mapping[str, Formula]
    tables: Mapping[str, Table]
    functions: Mapping[str, Function]
    statements: tuple[Statement, ...] = field(repr=False)
    path: str = "<string>"
    overrides: Mapping[str, float] = field(default_factory=dict)
    outputs: Mapping[str, Output] = field(default_factory=dict)
    resolved: ResolvedSystem | None = field(default=None, repr=False)

    def __post_init__(self):
        for name in ("params", "variables", "equations", "formulas", "tables", "functions", "overrides", "outputs"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    @property
    def location(self) -> Location:
        return Location(self.path)

    # -- the state -----------------------------------------------------------

    def state_names(self) -> list[str]:
        """The first-order state, e.g. ``['x', "x'", 'y']``."""
        return [name for v in self.variables.values() for name in v.state_names()]

    def state_keys(self) -> list[str]:
        """The state as rewritten names used inside ``equations``: ``['x', 'x__d1', 'y']``."""
        return [derivative_name(v.name, k) for v in self.variables.values() for k in range(v.order)]

    def trace_names(self) -> list[str]:
        """Every derivative 0 .. order of every variable: ``['x', "x'", "x''", 'y', "y'"]``."""
        return [name for v in self.variables.values() for name in v.derivative_names()]

    def state_index(self, name: str) -> int:
        """Position of ``name`` (``x`` or ``x'``) in the state vector."""
        names = self.state_names()
        if name not in names:
            raise ProblemError(f"no state {name!r}; the state is {', '.join(names)}", self.location)
        return names.index(name)

    def initial_state(self) -> np.ndarray:
        """Initial values, in :meth:`state_names` order."""
        return np.array([x for v in self.variables.values() for x in v.initial], dtype=float)

    def state_maxima(self) -> list[float | None]:
        """Estimated maxima of the state, in :meth:`state_names` order (None if not given)."""
        return [v.maxima[k] for v in self.variables.values() for k in range(v.order)]

    def units(self) -> dict[str, str]:
        """Unit of every trace name (``x``, ``x'`` ...) and of the independent variable."""
        ind = self.independent
        out = {ind.name: ind.unit}
        for v in self.variables.values():
            for k, name in enumerate(v.derivative_names()):
                out[name] = derivative_unit(v.unit, ind.unit, k)
        for o in self.outputs.values():
            out[o.name] = o.unit
        return out

    def output_values(self, t, y) -> dict[str, np.ndarray]:
        """Every output at ``t`` for the state ``y`` (shapes as :meth:`rhs`), by name."""
        system = self._require_system()
        if not system.outputs:
            return {}
        y = np.asarray(y, dtype=float)
        with np.errstate(all="ignore"):
            env = self._env(system, t)
            for key, row in zip(system.state_keys, y):
                env[key] = row
            shape = np.broadcast_shapes(y.shape[1:], np.shape(t))
            return {name: np.broadcast_to(np.asarray(fn(env), dtype=float), shape).copy() for name, fn in system.outputs}

    # -- coefficients --------------------------------------------------------

    def breakpoints(self) -> np.ndarray:
        """Table corners strictly inside the independent range, sorted: segment boundaries."""
        start, stop = self.independent.start, self.independent.stop
        corners = [c for t in self.tables.values() for c in t.corners if start < c < stop]
        return np.unique(np.array(corners, dtype=float))

    def coefficient(self, name: str, t):
        """Value of table or function ``name`` at ``t`` (float or array)."""
        system = self._require_system()
        if name not in self.tables and name not in self.functions:
            known = ", ".join([*self.tables, *self.functions]) or "none"
            raise ProblemError(f"no table or function {name!r} (there are: {known})", self.location)
        env = self._env(system, t)
        return env[call_name(name)]

    # -- the right-hand side -------------------------------------------------

    def rhs(self, t, y) -> np.ndarray:
        """Derivative of the state: ``dy/dt = f(t, y)``, in :meth:`state_names` order.

        ``y`` has shape ``(n,)`` or ``(n, k)`` (k states at once, as
        ``solve_ivp(..., vectorized=True)`` passes); ``t`` is a float or an
        array broadcasting against ``y[0]`` (e.g. shape ``(k,)``).  Usable as
        ``solve_ivp(problem.rhs, ...)``.
        """
        system = self._require_system()
        y = np.asarray(y, dtype=float)
        if y.ndim not in (1, 2) or y.shape[0] != system.n:
            raise ProblemError(
                f"state of shape {y.shape}, expected ({system.n},) or ({system.n}, k) for {', '.join(self.state_names())}",
                self.location,
            )
        with np.errstate(all="ignore"):
            env = self._env(system, t)
            for key, row in zip(system.state_keys, y):
                env[key] = row
            shape = (system.n,) + np.broadcast_shapes(y.shape[1:], np.shape(t))
            out = np.empty(shape)
            for i, j in system.chains:
                out[i] = y[j]
            for i, fn in system.equations:
                out[i] = fn(env)
        return out

    def _env(self, system: ResolvedSystem, t) -> dict:
        env = dict(system.params)
        env[system.independent] = t if isinstance(t, np.ndarray) else np.float64(t)  # numpy semantics, as the params
        with np.errstate(all="ignore"):
            for key, fn in system.calls:
                env[key] = fn(env)
        return env

    def _require_system(self) -> ResolvedSystem:
        if self.resolved is None:
            raise ProblemError("this Problem was built without its right-hand side", self.location)
        return self.resolved

    # -- variants ------------------------------------------------------------

    def with_params(self, **overrides: float) -> "Problem":
        """A new Problem with the named params replaced by numbers.

        Params computed from a replaced one are recomputed; so are ranges,
        maxima and initial values that use it.

        Raises
        ------
        ProblemError
            for a name that is not a param, or a value that is not a finite number.
        """
        from .build import build_problem  # build imports this module

        merged = {**self.overrides, **overrides}
        return build_problem(self.statements, self.path, merged)
