"""Batched runs: one board, many values of a param, one vectorized solve.

The machine of the period ran a parameter study one run at a time; the
emulator stacks the runs side by side in one state vector (``n`` states ×
``m`` members) and integrates them together.  Settings that depend on the
swept param become arrays in the generated right-hand side (see
``compile_board(..., sweep=...)``); everything else is shared.

Overloads are found as the solver's events find them -- a sign change of
``|v| - 1`` between two solver steps, then the root on the dense output --
for every watched output of every member at once.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .check import SettingResolver, resolve_params
from .compile import CompiledBoard, compile_board
from .errors import RunError
from .guard import RunGuard
from .netlist.ir import Board
from .result import Overload
from .run import DEFAULT_SOLVER, OVERLOAD_TOLERANCE

__all__ = ["SweepResult", "sweep_board", "parse_sweep", "Progress"]


@dataclass
class SweepResult:
    """``traces[channel]`` has shape (members, samples), machine units."""

    param: str
    values: np.ndarray
    t: np.ndarray
    traces: dict[str, np.ndarray]
    overloads: list[list[Overload]]
    scales: dict[str, float] = field(default_factory=dict)
    board_path: str | None = None

    @property
    def final(self) -> dict[str, np.ndarray]:
        return {name: v[:, -1] for name, v in self.traces.items()}

    def to_dict(self) -> dict:
        return {
            "board": self.board_path,
            "param": self.param,
            "values": self.values.tolist(),
            "t_end": float(self.t[-1]),
            "final": {k: v.tolist() for k, v in self.final.items()},
            "overloads": [[o.to_dict() for o in member] for member in self.overloads],
        }


class Progress:
    """A progress line on stderr for long runs, at most twice a second."""

    def __init__(self, label: str, total: float, enabled: bool = True, stream=None):
        self.label, self.total, self.enabled = label, total, enabled
        self.stream = stream or sys.stderr
        self.start = self.last = time.monotonic()
        self.shown = False

    def update(self, t: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 0.5 or now - self.start < 1.0:
            return
        self.last = now
        self.shown = True
        pct = 100.0 * min(max(t / self.total, 0.0), 1.0) if self.total > 0 else 100.0
        self.stream.write(f"\r{self.label}: {pct:5.1f}% of {self.total:g} s machine time")
        self.stream.flush()

    def done(self) -> None:
        if self.shown:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self.start:.1f} s{' ' * 20}\n")
            self.stream.flush()


def parse_sweep(text: str) -> tuple[str, np.ndarray]:
    """``NAME=START:STOP:N`` -> (name, values)."""
    name, sep, rng = text.partition("=")
    parts = rng.split(":")
    try:
        if not sep or len(parts) != 3:
            raise ValueError
        start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise RunError(f"--sweep {text!r}: expected NAME=START:STOP:N") from None
    if n < 1 or n > 100_000 or not (np.isfinite(start) and np.isfinite(stop)):
        raise RunError(f"--sweep {text!r}: N must be 1 to 100000 and the ends finite")
    return name.strip(), np.linspace(start, stop, n)


def _member_initial_state(compiled: CompiledBoard, board: Board, base: dict, param: str, values: np.ndarray) -> np.ndarray:
    n, m = compiled.n_states, len(values)
    x = np.zeros((n, m))
    drivers = set(board.drivers())
    for j, v in enumerate(values):
        resolver = SettingResolver(board, resolve_params(board, {**base, param: v}), drivers)
        for i, el in enumerate(compiled.state_elements):
            net, number = resolver.net_or_number(el, "ic")
            if net is None:
                x[i, j] = number
    if compiled.ic_nets:
        nets = compiled.nets(0.0, x)
        for i, k in compiled.ic_nets.items():
            x[i] = np.broadcast_to(nets[k], (m,))
    return x


def _segments(board: Board, profile, base: dict, param: str, values: np.ndarray, t1: float) -> list[float]:
    """Breakpoint crossing times; the same for every member unless the time base depends on the param."""
    probes = {float(values[0]), float(values[-1])}
    found = []
    for v in probes:
        c = compile_board(board, profile=profile, params={**base, param: v})
        found.append(tuple(c.segment_times(0.0, c.initial_state(), t1)))
    if len(set(found)) == 1:
        return list(found[0])
    times: set[float] = set()
    for v in values:
        c = compile_board(board, profile=profile, params={**base, param: float(v)})
        times.update(c.segment_times(0.0, c.initial_state(), t1))
    return sorted(times)


def sweep_board(
    board: Board,
    param: str,
    values,
    until: float | None = None,
    profile=None,
    params: dict | None = None,
    samples: int = 1001,
    progress: bool = False,
    **solver,
) -> SweepResult:
    """Run ``board`` once for every value of ``param``, all members in one solve."""
    values = np.atleast_1d(np.asarray(values, dtype=float))
    base = dict(params or {})
    if param not in {p.name for p in board.params}:
        raise RunError(f"--sweep {param}: the board has no param {param!r} (params: {', '.join(p.name for p in board.params) or 'none'})")
    compiled = compile_board(board, profile=profile, params=base, sweep={param: values})
    if until is None:
        if board.operate is None:
            raise RunError("the board has no `operate` time; give --until")
        if param in board.operate.names:
            raise RunError(f"the operate time depends on the swept param {param!r}; give --until")
        until = board.operate.value(compiled.params)
    m, n = len(values), compiled.n_states
    x0 = _member_initial_state(compiled, board, base, param, values)
    hint = {k: v for k, v in compiled.solver_hint.items() if k == "method"}  # the real machine's stiff lags
    options = {**DEFAULT_SOLVER, **hint, **{k: v for k, v in solver.items() if v is not None}}
    guard = RunGuard.from_options(compiled, options)  # step-count, wall-time, divergence guards (analogsim.guard)
    guard.members = m
    bounds = [0.0, *_segments(board, profile, base, param, values, until), until]
    grid = np.linspace(0.0, until, max(int(samples), 2))
    meter = Progress(f"sweep of {param} ({m} members)", until, progress)
    rhs = compiled.rhs_batch

    def fun(t, y):
        meter.update(t)
        return rhs(t, y)

    ts, ys, steps = [np.array([0.0])], [x0.reshape(-1, 1)], []
    y = x0.reshape(-1)
    for ta, tb in zip(bounds, bounds[1:]):
        inside = grid[(grid > ta) & (grid <= tb)]
        if inside.size == 0 or inside[-1] != tb:
            inside = np.append(inside, tb)
        with guard.solving(ta, tb):
            sol = solve_ivp(fun, (ta, tb), y, t_eval=inside, dense_output=True, events=guard.events([]), **options)
        if sol.status < 0:
            raise RunError(f"the batched solve stopped at t={sol.t[-1] if sol.t.size else ta:g} s: {sol.message}")
        ts.append(sol.t)
        ys.append(sol.y)
        steps.append(sol.sol)
        y = sol.y[:, -1]
    meter.done()
    t = np.concatenate(ts)
    Y = np.concatenate(ys, axis=1)  # (n*m, S)
    values_at = _nets_over(compiled, t, Y, n, m)  # (nets, m, S)
    traces, scales = {}, {}
    index = {name: k for k, name in enumerate(compiled.net_names)}
    channels = board.channels or [type("C", (), {"name": nm, "net": nm, "scale": 1.0})() for nm in compiled.net_names]
    for ch in channels:
        traces[ch.name] = values_at[index[ch.net]]
        scales[ch.name] = ch.scale
    overloads = _overloads(compiled, t, values_at, steps, n, m)
    return SweepResult(param, values, t, traces, overloads, scales, board.path)


def _nets_over(compiled: CompiledBoard, t: np.ndarray, Y: np.ndarray, n: int, m: int) -> np.ndarray:
    X = Y.reshape(n, m, -1).transpose(0, 2, 1)  # (n, S, m): per-member constants broadcast on the last axis
    nets = compiled.nets(t[:, None], X)
    shape = (t.size, m)
    return np.array([np.broadcast_to(v, shape) for v in nets], dtype=float).transpose(0, 2, 1)


def _overloads(compiled: CompiledBoard, t, values_at, steps, n: int, m: int) -> list[list[Overload]]:
    level = compiled.profile.overload
    out: list[list[Overload]] = [[] for _ in range(m)]
    # the solver's own step points join the samples, so a peak between samples is not missed
    step_t = np.unique(np.concatenate([s.ts for s in steps]))
    step_y = np.concatenate([_dense(steps, tt) for tt in np.array_split(step_t, max(1, step_t.size // 2000))], axis=1)
    at_steps = _nets_over(compiled, step_t, step_y, n, m)
    both_t = np.concatenate([t, step_t])
    order = np.argsort(both_t, kind="stable")
    tt = both_t[order]
    for designator, k in compiled.watched:
        vv = np.concatenate([values_at[k], at_steps[k]], axis=1)[:, order]  # (members, points)
        over = np.abs(vv) > level + OVERLOAD_TOLERANCE
        for j in np.nonzero(over.any(axis=1))[0]:  # only members whose lamp lit
            i = int(np.argmax(over[j]))
            first = float(tt[0]) if i == 0 else _root(compiled, steps, k, j, n, m, tt[i - 1], tt[i], level)
            p = int(np.argmax(np.abs(vv[j])))
            out[j].append(Overload(designator, compiled.net_names[k], first, float(vv[j, p]), float(tt[p])))
    for member in out:
        member.sort(key=lambda o: o.time)
    return out


def _dense(steps, t: np.ndarray) -> np.ndarray:
    """The stitched dense output of the segments at times ``t`` (a boundary belongs to the earlier segment)."""
    ends = np.array([s.ts[-1] for s in steps])
    which = np.minimum(np.searchsorted(ends, t, side="left"), len(steps) - 1)
    y = None
    for i in np.unique(which):
        mask = which == i
        vals = steps[i](t[mask])
        if y is None:
            y = np.empty((vals.shape[0], t.size))
        y[:, mask] = vals
    return y


def _root(compiled, steps, k, j, n, m, ta, tb, level) -> float:
    def g(tt):
        Y = _dense(steps, np.array([tt]))
        return abs(_nets_over(compiled, np.array([tt]), Y, n, m)[k, j, 0]) - level

    try:
        return float(brentq(g, ta, tb, xtol=1e-12))
    except ValueError:
        return float(tb)
