"""analogsim against its peers: the same machine programs in bdsim, PathSim and lucipy.

    python benchmarks/peers.py [--repeats N]

Three measurements, each in this one process.  Every function returns a dict
of figures in seconds (the median of ``repeats`` runs after a warm-up run), or
``None`` when the peer is not installed (the optional ``bench`` extra):

``bdsim_fig25``, ``pathsim_fig25``
    The Figure 25 system-function board (``patchboards/fig25_system_function_w0p1.board``,
    equations (36)-(37) at omega = 0.1) built in the peer block for block: every element of the
    board becomes the peer's block of the same function (a reference a constant,
    a pot a gain, an inverter a gain of -1, a summer a sum of negated inputs, an
    integrator an integrator of gain -1, a multiplier a product, a function
    generator a lookup table held flat beyond its ends), wired net for net.
    The same 18 s of machine time, 2,001 output samples.
``lucipy_lorenz``
    lucipy's own Lorenz example circuit (its ``examples/simulated/lorenz.py``)
    run by lucipy's ``Simulation``, against the same circuit patched as
    ``benchmarks/lorenz_lucidac.board``, over 100 time units, 2,001 samples.
    For scale it also times the circuit's three equations typed in as a numpy
    right-hand side (``handwritten_s``).

Before anything is timed, both sides' traces are compared (``max_diff``,
machine units); a difference above :data:`GUARD` raises :class:`PeerMismatch`,
so a wrongly built diagram is never timed.

What is timed on each side is the run alone: the peer's diagram is built and
compiled once (bdsim ``compile()``, PathSim ``Simulation(...)``, lucipy
``Simulation(circuit)``), and so is the board (``compile_board``), which is
then run with a fresh ``Machine`` each time (IC, OP, the result with every net
and the overload log).  ``analogsim_with_compile_s`` is ``Board.run``, compile
included.  The contenders' runs are interleaved, each after a garbage
collection; wall-clock medians are the headline figures (``speedup_vs_*``),
medians of this process's CPU time are under ``cpu_s`` (``speedup_vs_*_cpu``),
as they are less disturbed by other work on a shared machine.

Solvers: analogsim, bdsim and lucipy all call ``scipy.integrate.solve_ivp``
with RK45, rtol 1e-8, atol 1e-10 (bdsim's default ``max_step = T/100`` is
lifted, so its steps are the solver's own).  PathSim has its own integrators;
the closest to RK45 is ``RKDP54`` -- the same Dormand-Prince 5(4) pair --
with ``tolerance_lte_rel=1e-8``, ``tolerance_lte_abs=1e-10`` (PathSim's error
norm is the maximum over the states where scipy's is the RMS, so it is the
stricter of the two).  PathSim has no dense output: its scope records every
accepted step (a 2,001-sample scope would force 2,001 steps); those are
compared with analogsim's samples through a cubic spline.  lucipy's simulator
always integrates all eight LUCIDAC integrators, five of them idle here; their
zero errors enter scipy's RMS error norm, which lets it take about 10 % fewer
steps than a three-state right-hand side at the same tolerances.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import io
import json
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import analogsim  # noqa: E402
from analogsim.check import SettingResolver  # noqa: E402
from analogsim.compile import compile_board  # noqa: E402
from analogsim.runtime.run import Machine  # noqa: E402

__all__ = ["bdsim_fig25", "pathsim_fig25", "lucipy_lorenz", "PeerMismatch", "GUARD"]

FIG25 = ROOT / "patchboards" / "fig25_system_function_w0p1.board"
LORENZ = HERE / "lorenz_lucidac.board"
SOLVER = {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}
SAMPLES = 2001
FIG25_SECONDS = 18.0

#: Lorenz run: 100 time units of lucipy's simulator (10 time units of the Lorenz
#: equations, 16 turns of the attractor); compared over the first 50 (8 turns):
#: later the chaos amplifies the two solvers' round-off towards the guard.
LORENZ_SECONDS = 100.0
LORENZ_COMPARED = 50.0

#: Largest difference of the traces (machine units) the comparison accepts.
GUARD = 1e-5


class PeerMismatch(RuntimeError):
    """A peer's diagram did not compute what the board computes: not timed."""


# -- timing ------------------------------------------------------------------------------
def _medians(fns: dict, repeats: int) -> dict:
    """Median wall-clock time of each function (``NAME``), and median CPU time of
    this process (under ``cpu_s``: less disturbed by other work on the machine).
    The runs are interleaved (a, b, a, b, ...) so that a change in the machine's
    load during the measurement falls on every contender alike.  Each function
    has had its warm-up run before."""
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(max(1, int(repeats))):
        for name, fn in fns.items():
            gc.collect()  # each contender pays for its own garbage, not the last one's
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
    out = {name: statistics.median(ts) for name, ts in wall.items()}
    out["cpu_s"] = {name: statistics.median(ts) for name, ts in cpu.items()}
    return out


def _analogsim_runs(board, seconds: float):
    """analogsim's two contenders: the run alone (compiled once), and ``Board.run``
    with its compile; returns them and the run's result (the warm-up of both)."""
    compiled = compile_board(board)

    def run():
        m = Machine(compiled, samples=SAMPLES, **SOLVER)
        m.op(seconds)
        return m.result()

    def run_with_compile():
        return board.run(until=seconds, samples=SAMPLES, **SOLVER)

    run_with_compile()
    return {"analogsim_s": run, "analogsim_with_compile_s": run_with_compile}, run()


def _guard(name: str, diff: float) -> None:
    if not diff <= GUARD:
        raise PeerMismatch(f"{name}: the peer's traces differ from the board's by {diff:.3g} machine units (guard {GUARD:g}); not timed")


# -- the board as a list of blocks ---------------------------------------------------------
@dataclass(frozen=True)
class _Block:
    """One board element, its settings resolved to numbers."""

    designator: str
    kind: str  # ref, pot, inv, sum, int, mul, fgen
    output: str
    inputs: tuple[tuple[str, float], ...]  # (net, input gain)
    value: float = 0.0  # reference value, pot setting, integrator IC
    xs: tuple[float, ...] = ()  # fgen breakpoints, held flat beyond the table's ends
    ys: tuple[float, ...] = ()


def blocks_of(board) -> list[_Block]:
    """The board's elements with numeric settings (the board is checked first).
    Pots take their exact settings: the translation is for the ``ideal`` profile."""
    compiled = compile_board(board)
    if compiled.profile.pot_resolution or compiled.profile.clip is not None:
        raise NotImplementedError(f"profile {compiled.profile.name!r}: only the ideal machine is translated to the peers")
    resolver = SettingResolver(board, compiled.params, set(board.drivers()))
    out = []
    for el in board.elements:
        inputs = tuple((i.net, float(i.gain)) for i in el.inputs)
        value, xs, ys = 0.0, (), ()
        if el.kind == "ref":
            value = resolver.number(el, "value")
        elif el.kind == "pot":
            value = resolver.number(el, "k")
        elif el.kind == "int":
            net, value = resolver.net_or_number(el, "ic")
            if net is not None:
                raise NotImplementedError(f"{el.designator}: an IC from a net is not translated to the peers")
        elif el.kind == "fgen":
            tb = board.table(el.param("table"))
            # The peers' lookup tables interpolate linearly but do not hold their end
            # values; an extra point far out on each side, at the end value, does.
            xs = (tb.x[0] - 1e3, *tb.x, tb.x[-1] + 1e3)
            ys = (tb.y[0], *tb.y, tb.y[-1])
        elif el.kind not in ("inv", "sum", "mul"):
            raise NotImplementedError(f"{el.designator}: kind {el.kind!r} is not translated to the peers")
        out.append(_Block(el.designator, el.kind, el.output, inputs, float(value), tuple(map(float, xs)), tuple(map(float, ys))))
    return out


# -- bdsim -----------------------------------------------------------------------------------
def _bdsim_diagram(blocks: list[_Block], probes: tuple[str, ...]):
    """The blocks as a bdsim diagram; returns (simulator, diagram, probe blocks)."""
    import bdsim

    sim = bdsim.BDSim(sysargs=False, graphics=False, animation=False, progress=False, quiet=True)
    bd = sim.blockdiagram()
    source, sink = {}, {}  # net -> the block driving it; designator -> the block its inputs enter
    for b in blocks:
        n = len(b.inputs)
        if b.kind == "ref":
            blk = bd.CONSTANT(b.value, name=b.designator)
        elif b.kind == "pot":
            blk = bd.GAIN(b.value, name=b.designator)
        elif b.kind == "inv":
            blk = bd.GAIN(-1.0, name=b.designator)
        elif b.kind == "sum":
            blk = bd.SUM("-" * n, name=b.designator)
        elif b.kind == "mul":
            blk = bd.PROD("**", name=b.designator)
        elif b.kind == "fgen":
            blk = bd.INTERPOLATE(x=b.xs, y=b.ys, name=b.designator)
        else:  # int: out = IC - integral of the sum of its inputs
            blk = bd.INTEGRATOR(x0=b.value, gain=-1.0, name=b.designator)
            if n != 1:
                sink[b.designator] = bd.SUM("+" * n, name=f"{b.designator}_in") if n else bd.CONSTANT(0.0, name=f"{b.designator}_in")
                bd.connect(sink[b.designator], blk)
        source[b.output] = blk
        sink.setdefault(b.designator, blk)
    for b in blocks:
        dst = sink[b.designator]
        for port, (net, gain) in enumerate(b.inputs):
            src = source[net]
            if gain != 1.0:  # an input resistor ratio: a gain block on the wire
                g = bd.GAIN(gain, name=f"{b.designator}_g{port + 1}")
                bd.connect(src, g)
                src = g
            bd.connect(src, dst[port])
    bd.compile(report=False, verbose=False)
    return sim, bd, [source[p] for p in probes]


def bdsim_fig25(repeats: int = 5) -> dict | None:
    """The fig25 diagram in bdsim against the board; ``None`` without bdsim."""
    try:
        import bdsim  # noqa: F401
    except ImportError:
        return None
    board = analogsim.load(FIG25)
    with contextlib.redirect_stdout(io.StringIO()):  # bdsim reports its block libraries on stdout
        sim, bd, (hr, hi) = _bdsim_diagram(blocks_of(board), ("Hr", "Hi"))
    dt = FIG25_SECONDS / (SAMPLES - 1)
    args = {"rtol": SOLVER["rtol"], "atol": SOLVER["atol"], "max_step": np.inf}

    def run():
        return sim.run(bd, T=FIG25_SECONDS, dt=dt, solver=SOLVER["method"], solver_args=dict(args), watch=[hr, hi])

    out = run()
    ours_fns, ours = _analogsim_runs(board, FIG25_SECONDS)
    t = np.asarray(out.t, dtype=float)
    diff = max(
        float(np.max(np.abs(np.asarray(out.y, dtype=float)[:, k] - np.interp(t, ours.t, ours.traces[ch]))))
        for k, ch in enumerate(("Hr", "Hi"))
    )
    _guard("bdsim fig25", diff)
    figures = _medians({"bdsim_s": run, **ours_fns}, repeats)
    return {
        **figures,
        "speedup_vs_bdsim": figures["bdsim_s"] / figures["analogsim_s"],
        "speedup_vs_bdsim_cpu": figures["cpu_s"]["bdsim_s"] / figures["cpu_s"]["analogsim_s"],
        "max_diff": diff,
        "samples": int(t.size),
        "blocks": len(bd.blocklist),
        "solver": "scipy solve_ivp RK45, rtol 1e-8, atol 1e-10, max_step unlimited",
    }


# -- PathSim ----------------------------------------------------------------------------------
def _pathsim_simulation(blocks: list[_Block], probes: tuple[str, ...]):
    """The blocks as a PathSim simulation with a scope on ``probes``; returns (simulation, scope)."""
    from pathsim import Connection, Simulation
    from pathsim.blocks import LUT1D, Adder, Amplifier, Constant, Integrator, Multiplier, Scope
    from pathsim.solvers import RKDP54

    made, source, sink = [], {}, {}
    wires = []
    for b in blocks:
        n = len(b.inputs)
        if b.kind == "ref":
            blk = Constant(b.value)
        elif b.kind == "pot":
            blk = Amplifier(b.value)
        elif b.kind == "inv":
            blk = Amplifier(-1.0)
        elif b.kind == "sum":
            blk = Adder("-" * n)
        elif b.kind == "mul":
            blk = Multiplier()
        elif b.kind == "fgen":
            blk = LUT1D(points=b.xs, values=b.ys)
        else:  # int: out = IC - integral of the sum of its inputs; PathSim's integrator has no gain
            blk = Integrator(b.value)
            front = Adder("-" * n) if n > 1 else Amplifier(-1.0) if n == 1 else Constant(0.0)
            made.append(front)
            wires.append(Connection(front, blk))
            sink[b.designator] = front
        made.append(blk)
        source[b.output] = blk
        sink.setdefault(b.designator, blk)
    for b in blocks:
        dst = sink[b.designator]
        for port, (net, gain) in enumerate(b.inputs):
            src = source[net]
            if gain != 1.0:
                g = Amplifier(gain)
                made.append(g)
                wires.append(Connection(src, g))
                src = g
            wires.append(Connection(src, dst[port]))
    scope = Scope(labels=list(probes))
    made.append(scope)
    wires += [Connection(source[p], scope[i]) for i, p in enumerate(probes)]
    sim = Simulation(
        made,
        wires,
        Solver=RKDP54,
        tolerance_lte_rel=SOLVER["rtol"],
        tolerance_lte_abs=SOLVER["atol"],
        log=False,
    )
    return sim, scope


def pathsim_fig25(repeats: int = 5) -> dict | None:
    """The fig25 diagram in PathSim (RKDP54) against the board; ``None`` without PathSim."""
    try:
        import pathsim  # noqa: F401
    except ImportError:
        return None
    from scipy.interpolate import CubicSpline

    board = analogsim.load(FIG25)
    sim, scope = _pathsim_simulation(blocks_of(board), ("Hr", "Hi"))

    def run():
        sim.run(FIG25_SECONDS, reset=True)
        return scope.read()

    t, data = run()
    ours_fns, ours = _analogsim_runs(board, FIG25_SECONDS)
    diff = max(
        float(np.max(np.abs(np.asarray(data[i], dtype=float) - CubicSpline(ours.t, ours.traces[ch])(t))))
        for i, ch in enumerate(("Hr", "Hi"))
    )
    _guard("PathSim fig25", diff)
    figures = _medians({"pathsim_s": run, **ours_fns}, repeats)
    return {
        **figures,
        "speedup_vs_pathsim": figures["pathsim_s"] / figures["analogsim_s"],
        "speedup_vs_pathsim_cpu": figures["cpu_s"]["pathsim_s"] / figures["cpu_s"]["analogsim_s"],
        "max_diff": diff,
        "steps": int(np.size(t)) - 1,
        "blocks": len(sim.blocks),
        "solver": "PathSim RKDP54 (Dormand-Prince 5(4)), tolerance_lte_rel 1e-8, tolerance_lte_abs 1e-10",
    }


# -- lucipy -----------------------------------------------------------------------------------
def _lucipy_lorenz_circuit():
    """lucipy's Lorenz example circuit (``examples/simulated/lorenz.py``):
    x' = sigma (y - x), y' = x (rho - z) - y, z' = x y - beta z, on LUCIDAC's
    negating integrators with a = 1, b = 2.8, c = 2.666/10.  Returns the circuit
    and the integrators' indices of x, y, z."""
    from lucipy import Circuit

    a, b, c = 1.0, 2.8, 2.666 / 10
    lor = Circuit()
    mx, my, mz = lor.int(ic=0.1), lor.int(), lor.int()
    xz, xy = lor.mul(), lor.mul()
    lor.connect(mx, xz.a)
    lor.connect(mz, xz.b)
    lor.connect(mx, xy.a)
    lor.connect(my, xy.b)
    lor.connect(my, mx, weight=-a)
    lor.connect(mx, mx, weight=a)
    lor.connect(mx, my, weight=-b)
    lor.connect(xz, my, weight=-5)
    lor.connect(my, my, weight=0.1)
    lor.connect(xy, mz, weight=5)
    lor.connect(mz, mz, weight=c)
    return lor, (mx.id, my.id, mz.id)


def _lorenz_handwritten(t_eval):
    """The circuit's equations in machine units typed in directly (for scale: what a
    hand-written right-hand side costs with the same solver)."""
    from scipy.integrate import solve_ivp

    def rhs(t, s):
        x, y, z = s
        return np.array([y - x, 2.8 * x + 5.0 * x * z - 0.1 * y, -5.0 * x * y - 0.2666 * z])

    return lambda: solve_ivp(rhs, (0.0, LORENZ_SECONDS), [-0.1, 0.0, 0.0], t_eval=t_eval, **SOLVER)


def lucipy_lorenz(repeats: int = 5) -> dict | None:
    """lucipy's Lorenz circuit in its ``Simulation`` against ``lorenz_lucidac.board``; ``None`` without lucipy."""
    try:
        from lucipy import Simulation
    except ImportError:
        return None
    circuit, ids = _lucipy_lorenz_circuit()
    sim = Simulation(circuit)  # k0 = 10,000 per second: one time unit is 100 us of LUCIDAC time
    t_eval = np.linspace(0.0, LORENZ_SECONDS, SAMPLES)

    def run():
        return sim.solve_ivp(LORENZ_SECONDS, t_eval=t_eval, **SOLVER)

    res = run()
    if res.status != 0:
        raise PeerMismatch(f"lucipy Lorenz: the solver failed: {res.message}")
    board = analogsim.load(LORENZ)
    ours_fns, ours = _analogsim_runs(board, LORENZ_SECONDS)
    hand = _lorenz_handwritten(t_eval)
    hand()

    def diff_until(t_end):
        window = t_eval <= t_end + 1e-12
        return max(
            float(np.max(np.abs(res.y[i][window] - np.interp(t_eval[window], ours.t, ours.nets[net]))))
            for i, net in zip(ids, ("X", "Y", "Z"))
        )

    diff = diff_until(LORENZ_COMPARED)
    _guard("lucipy Lorenz", diff)
    figures = _medians({"lucipy_s": run, **ours_fns, "handwritten_s": hand}, repeats)
    return {
        **figures,
        "speedup_vs_lucipy": figures["lucipy_s"] / figures["analogsim_s"],
        "speedup_vs_lucipy_cpu": figures["cpu_s"]["lucipy_s"] / figures["cpu_s"]["analogsim_s"],
        "lucipy_vs_handwritten": figures["lucipy_s"] / figures["handwritten_s"],
        "max_diff": diff,
        "compared_until": LORENZ_COMPARED,
        "max_diff_whole_run": diff_until(LORENZ_SECONDS),
        "run_until": LORENZ_SECONDS,
        "rhs_calls": int(res.nfev),
        "solver": "scipy solve_ivp RK45, rtol 1e-8, atol 1e-10 (lucipy Simulation.solve_ivp)",
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    out = {name: fn(repeats=args.repeats) for name, fn in (("bdsim_fig25", bdsim_fig25), ("pathsim_fig25", pathsim_fig25), ("lucipy_lorenz", lucipy_lorenz))}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
