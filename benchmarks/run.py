"""analogsim's benchmarks: ratios measured in one process.

    python benchmarks/run.py [--json] [--repeats N] [--quick]

(a) the fig25 board against a hand-written numpy right-hand side of the same
    equations (same solver, tolerances and samples);
(b) the same diagram in bdsim and PathSim, and a Lorenz circuit in lucipy
    (when the optional `bench` extra is installed; see benchmarks/peers.py);
(c) a 50-frequency sweep batched into one solve against 50 sequential
    hand-written runs;
(d) a 2,000-member Monte Carlo ensemble of the wind filter over 0-20 km;
(e) compile time of a generated 60-amplifier board;
(f) peak memory of (c) and (d);
(g) a 20,000-member ensemble of the same board in blocks on 2 worker processes
    (`ensemble_20k_s`), the same on 1 (`parallel_speedup`: 1 against 2), and the
    peak memory of the 2-worker run: the proportional set size (PSS) of the
    parent and its workers together, sampled every 20 ms (a forked worker's
    pages shared with the parent are counted once).
(h) the control panel: a knob turned, the cycle run again and the scope redrawn
    (`knob_redraw_ms`, per gallery board; headless, on Agg, drawn by blitting).

Each figure is the median of repeated runs after a warm-up.  `--quick` runs
everything at a tiny size (the smoke test uses it).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import analogsim  # noqa: E402
from analogsim.record.wind_model import WindModel  # noqa: E402
from analogsim.compile import compile_board  # noqa: E402
from analogsim.runtime.sweep import sweep_board  # noqa: E402

SOLVER = {"method": "RK45", "rtol": 1e-8, "atol": 1e-10}
SAMPLES = 2001


def median_time(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def peak_memory_mb(fn) -> float:
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


# -- the hand-written reference: the scaled equations typed in directly ------------------
def _tables():
    m = WindModel.interim()
    hx = np.asarray(m.corners) / 20.0
    return hx, [np.asarray(m.values(k)) / s for k, s in (("a0", 0.05), ("a1", 0.1), ("b0", 0.01), ("b1", 0.01))]


def fig25_handwritten():
    """Equations (36)-(37) at omega = 0.1 in machine units, 1 km per second, from 2 km (the fig25 board's set-up)."""
    hx, (A0, A1, B0, B1) = _tables()
    interp = np.interp

    def rhs(t, y):
        h, hr, dhr, hi, dhi = y
        a0, a1, b0, b1 = interp(h, hx, A0), interp(h, hx, A1), interp(h, hx, B0), interp(h, hx, B1)
        ddhr = (-0.5 * dhr + 0.2 * hi) * a1 - (a0 - 0.2) * hr + dhi + b0
        ddhi = -(0.5 * dhi + 0.2 * hr) * a1 - (a0 - 0.2) * hi - dhr + 0.1 * b1
        return np.array([0.05, 0.25 * dhr, 0.2 * ddhr, 0.25 * dhi, 0.2 * ddhi])

    y0 = [0.1, 0.0, 0.003912515100054776 / 0.05, 0.0, 0.0]
    t_eval = np.linspace(0.0, 18.0, SAMPLES)
    return lambda: solve_ivp(rhs, (0.0, 18.0), y0, t_eval=t_eval, **SOLVER)


def sweep_handwritten(omega: float):
    """The sweep board's equations for one omega (0 to 20 km, zero-state start)."""
    hx, (A0, A1, B0, B1) = _tables()
    interp = np.interp

    def rhs(t, y):
        h, hr, dhr, hi, dhi = y
        a0, a1, b0, b1 = interp(h, hx, A0), interp(h, hx, A1), interp(h, hx, B0), interp(h, hx, B1)
        ddhr = -0.05 * a1 * dhr + omega * dhi - 0.1 * a0 * hr + 2 * omega**2 * hr + 0.2 * omega * a1 * hi + 0.1 * b0
        ddhi = -0.05 * a1 * dhi - omega * dhr - 0.1 * a0 * hi + 2 * omega**2 * hi - 0.2 * omega * a1 * hr + 0.1 * omega * b1
        return np.array([0.05, 0.25 * dhr, 2.0 * ddhr, 0.25 * dhi, 2.0 * ddhi])

    y0 = [0.0, 0.0, 0.003912515100054776 / 0.05, 0.0, 0.0]
    t_eval = np.linspace(0.0, 20.0, SAMPLES)
    return solve_ivp(rhs, (0.0, 20.0), y0, t_eval=t_eval, **SOLVER)


# -- the measurements ------------------------------------------------------------------------
def bench_a(repeats: int) -> dict:
    board = analogsim.load(ROOT / "patchboards" / "fig25_system_function_w0p1.board")
    compiled = compile_board(board)
    hand = fig25_handwritten()

    def emulated():
        m = analogsim.runtime.run.Machine(compiled, samples=SAMPLES, **SOLVER)
        m.op(18.0)
        return m.result()

    r, h = emulated(), hand()
    diff = max(float(np.max(np.abs(np.interp(h.t, r.t, r.traces[c]) - h.y[i]))) for c, i in (("Hr", 1), ("Hi", 3)))
    ts_board = median_time(emulated, repeats)
    ts_full = median_time(lambda: board.run(samples=SAMPLES, **SOLVER), repeats)
    ts_hand = median_time(hand, repeats)
    return {
        "handwritten_s": ts_hand,
        "board_run_s": ts_board,
        "board_run_with_compile_s": ts_full,
        "ratio_vs_handwritten": ts_board / ts_hand,
        "max_diff_machine_units": diff,
    }


def bench_c(repeats: int, members: int) -> dict:
    board = analogsim.load(ROOT / "patchboards" / "sysfun_sweep.board")
    omegas = np.logspace(-3, 0, members)
    batched = lambda: sweep_board(board, "omega", omegas, samples=SAMPLES, **SOLVER)  # noqa: E731
    sequential = lambda: [sweep_handwritten(w) for w in omegas]  # noqa: E731
    rb, rs = batched(), sequential()
    diff = max(float(np.max(np.abs(np.interp(rs[j].t, rb.t, rb.traces["Hr"][j]) - rs[j].y[1]))) for j in range(members))
    tb = median_time(batched, repeats)
    ts = median_time(sequential, max(1, repeats // 2))
    return {
        "members": members,
        "batched_s": tb,
        "sequential_handwritten_s": ts,
        "sweep_speedup": ts / tb,
        "max_diff_machine_units": diff,
        "peak_memory_mb": peak_memory_mb(batched),
    }


def bench_d(repeats: int, members: int) -> dict:
    """The wind filter driven by its noise generator over 0-20 km, every member in one solve."""
    from analogsim.runtime.ensemble import run_ensemble

    board = analogsim.load(ROOT / "patchboards" / "wind_filter_0_20km.board")
    run = lambda: run_ensemble(board, members, samples=201, **SOLVER)  # noqa: E731
    result = run()
    return {
        "members": members,
        "machine_seconds": float(result.t[-1]),
        "km": [board.time.start, board.time.start + float(result.t[-1]) * board.time.per_second],
        "noise_samples": int(round(float(result.t[-1]) / 0.01)),
        "overloads": len(result.overloads),
        "ensemble_s": median_time(run, repeats),
        "peak_memory_mb": peak_memory_mb(run),
    }


class PeakMemory:
    """The largest total PSS (MB) of this process and its children while it is open."""

    def __init__(self, every: float = 0.02):
        import threading

        self.every, self.peak = every, 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    @staticmethod
    def _pss_kb(pid: int) -> int:
        try:
            with open(f"/proc/{pid}/smaps_rollup") as fh:
                return next(int(line.split()[1]) for line in fh if line.startswith("Pss:"))
        except (OSError, StopIteration, ValueError):
            return 0

    @staticmethod
    def _children(pid: int) -> list[int]:
        out, todo = [], [pid]
        while todo:
            p = todo.pop()
            try:
                with open(f"/proc/{p}/task/{p}/children") as fh:
                    kids = [int(c) for c in fh.read().split()]
            except OSError:
                kids = []
            out += kids
            todo += kids
        return out

    def _watch(self) -> None:
        import os

        me = os.getpid()
        while not self._stop.is_set():
            total = sum(self._pss_kb(p) for p in [me, *self._children(me)])
            self.peak = max(self.peak, total / 1e3)
            self._stop.wait(self.every)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        return False


def bench_g(members: int, repeats: int) -> dict:
    """The 0-20 km wind filter, ``members`` noise records in blocks on 2 worker processes and on 1."""
    from analogsim.runtime.ensemble import run_ensemble

    board = analogsim.load(ROOT / "patchboards" / "wind_filter_0_20km.board")

    def run(workers):
        return run_ensemble(board, members, samples=201, workers=workers, **SOLVER)

    two = median_time(lambda: run(2), repeats)
    one = median_time(lambda: run(1), repeats)
    with PeakMemory() as memory:
        result = run(2)
    return {
        "members": members,
        "blocks": -(-members // 2048),
        "workers": 2,
        "ensemble_s": two,
        "one_worker_s": one,
        "parallel_speedup": one / two,
        "peak_memory_mb": memory.peak,
        "final_std_y": float(np.sqrt(result.variance("y")[-1])),
        "load_average": _load(),
    }


def _load():
    import os

    try:
        return list(os.getloadavg())
    except OSError:
        return None


def sixty_amplifier_board() -> str:
    """A ring of 20 coupled oscillators: 40 integrators, 20 inverters, 60 pots."""
    n = 20
    lines = ["title Twenty coupled oscillators (compile benchmark)", "operate 10"]
    for i in range(n):
        j = (i + 1) % n
        lines += [
            f"A{3 * i + 1} int v{i} x{i} c{i} ic=0",
            f"A{3 * i + 2} int -x{i} v{i} ic={-0.5 if i == 0 else 0}",
            f"A{3 * i + 3} inv x{i} -x{i}",
            f"P{3 * i + 1} pot c{i} -x{j} k=0.1",
            f"P{3 * i + 2} pot w{i} x{i} k=0.5",
            f"P{3 * i + 3} pot z{i} v{i} k=0.01",
            f"channel x{i} x{i}",
            f"channel w{i} w{i}",
            f"channel z{i} z{i}",
        ]
    return "\n".join(lines) + "\n"


def bench_e(repeats: int) -> dict:
    board = analogsim.loads(sixty_amplifier_board())
    amplifiers = sum(1 for el in board.elements if el.kind in ("int", "sum", "inv"))
    return {"amplifiers": amplifiers, "elements": len(board.elements), "compile_ms": 1e3 * median_time(lambda: compile_board(board), repeats)}


def bench_b(repeats: int) -> dict:
    try:
        import peers
    except ImportError:
        return {}
    out = {}
    for name in ("bdsim_fig25", "pathsim_fig25", "lucipy_lorenz"):
        fn = getattr(peers, name, None)
        if fn is None:
            continue
        result = fn(repeats=repeats)
        if result:
            out[name] = result
    return out


def _knob_redraw(name: str, repeats: int) -> dict:
    """One gallery board's panel: the median time of a knob turned on its slider, to the
    scope redrawn; and the last trace against a fresh run with that setting."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analogsim.demos import demo_board
    from analogsim.runtime.panel import Panel
    from analogsim.runtime.run import run_board

    panel = Panel(demo_board(name))
    figure = panel.figure
    figure.canvas.draw()  # the window's first full draw: the screen saved for blitting
    knob = panel.knobs[0] if panel.knobs else None
    if knob is None:  # no pot and no param: the cycle run again, as REP does
        turn = panel.rerun
        what = "no knob: the cycle run again (REP)"
    else:
        slider = panel.view.sliders[knob.name]
        start = float(slider.val)
        other = start * 0.99 if start else knob.step * 10  # (a small turn, two settings in turn)
        flip = {"at": start}

        def turn():
            flip["at"] = other if flip["at"] == start else start
            slider.set_val(flip["at"])

        what = f"knob {knob.name}"
    seconds = median_time(turn, repeats)
    # the cycle alone, as a plain run of the board already compiled: what the knob's redraw adds is the rest
    from analogsim.runtime.options import operate_time
    from analogsim.runtime.run import Machine

    compiled = compile_board(panel.knob_board, params=panel.overrides)
    until = operate_time(panel.knob_board, compiled)

    def cycle():
        machine = Machine(compiled, samples=panel.samples, **panel.solver)
        machine.op(until, samples=panel.samples)
        machine.result()

    run_seconds = median_time(cycle, repeats)
    fresh = run_board(panel.knob_board, params=panel.overrides, samples=panel.samples, **panel.solver)
    diff = max(float(np.max(np.abs(panel.result.traces[c] - fresh.traces[c]))) for c in fresh.traces)
    plt.close(figure)
    return {"ms": 1e3 * seconds, "cycle_run_ms": 1e3 * run_seconds, "turned": what, "max_diff_vs_fresh_run": diff}


def bench_h(repeats: int, quick: bool) -> dict:
    from analogsim.demos import DEMOS

    names = list(DEMOS)[:2] if quick else list(DEMOS)
    return {name: _knob_redraw(name, repeats) for name in names}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    results = {
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "platform": platform.platform(), "cpus": _cpus()},
        "a": bench_a(repeats),
        "c": bench_c(repeats, 3 if args.quick else 50),
        "d": bench_d(repeats if not args.quick else 1, 20 if args.quick else 2000),
        "e": bench_e(repeats),
        "g": bench_g(300 if args.quick else 20_000, 1 if args.quick else min(repeats, 3)),
        "h": bench_h(repeats if not args.quick else 1, args.quick),
    }
    if not args.quick:
        results["b"] = bench_b(min(repeats, 5))
    summary = {
        "ratio_vs_handwritten": results["a"]["ratio_vs_handwritten"],
        "sweep_speedup": results["c"]["sweep_speedup"],
        "compile_ms": results["e"]["compile_ms"],
        "ensemble_s": (results["d"] or {}).get("ensemble_s"),
        "ensemble_20k_s": results["g"]["ensemble_s"],
        "parallel_speedup": results["g"]["parallel_speedup"],
        "ensemble_20k_peak_memory_mb": results["g"]["peak_memory_mb"],
    }
    for key, name in (("speedup_vs_bdsim", "bdsim_fig25"), ("speedup_vs_pathsim", "pathsim_fig25"), ("speedup_vs_lucipy", "lucipy_lorenz")):
        summary[key] = results.get("b", {}).get(name, {}).get(key)
    results.update(summary)
    results["knob_redraw_ms"] = {name: g["ms"] for name, g in results["h"].items()}
    results["knob_redraw_ms_max"] = max(results["knob_redraw_ms"].values())
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(_table(results))
    return 0


def _cpus() -> int:
    import os

    return os.cpu_count() or 0


def _table(r: dict) -> str:
    def f(x, spec=".3g"):
        return "n/a" if x is None else format(x, spec)

    rows = [
        ("(a) fig25 board vs hand-written RHS", f"{f(r['a']['board_run_s'] * 1e3)} ms vs {f(r['a']['handwritten_s'] * 1e3)} ms", f"ratio {f(r['ratio_vs_handwritten'])} (target ≤ 1.2)"),
        ("(b) vs bdsim", "", f"speedup {f(r['speedup_vs_bdsim'])} (target ≥ 30)"),
        ("(b) vs PathSim", "", f"speedup {f(r['speedup_vs_pathsim'])} (target ≥ 8)"),
        ("(b) vs lucipy (Lorenz)", "", f"speedup {f(r['speedup_vs_lucipy'])} (target ≥ 4)"),
        (f"(c) {r['c']['members']}-frequency sweep, batched vs sequential", f"{f(r['c']['batched_s'] * 1e3)} ms vs {f(r['c']['sequential_handwritten_s'] * 1e3)} ms", f"speedup {f(r['sweep_speedup'])} (target ≥ 10)"),
        ("(d) Monte Carlo ensemble", f"{f(r['ensemble_s'])} s" if r["ensemble_s"] is not None else "n/a", "target ≤ 2 s"),
        (f"(e) compile, {r['e']['amplifiers']} amplifiers", f"{f(r['compile_ms'])} ms", "target ≤ 50 ms"),
        ("(f) peak memory of (c)", f"{f(r['c']['peak_memory_mb'])} MB", ""),
        ("(f) peak memory of (d)", f"{f((r['d'] or {}).get('peak_memory_mb'))} MB", ""),
        (f"(g) {r['g']['members']}-member ensemble, 2 workers", f"{f(r['ensemble_20k_s'])} s", "target ≤ 8 s"),
        ("(g) 1 worker against 2", f"{f(r['g']['one_worker_s'])} s", f"speedup {f(r['parallel_speedup'])} (target ≥ 1.6)"),
        ("(g) peak memory (PSS, parent and workers)", f"{f(r['ensemble_20k_peak_memory_mb'])} MB", "target ≤ 300 MB"),
    ]
    rows += [(f"(h) panel knob redraw, {name}", f"{f(ms)} ms (the run alone {f(r['h'][name]['cycle_run_ms'])} ms)", "target ≤ 30 ms")
             for name, ms in r["knob_redraw_ms"].items()]
    width = max(len(a) for a, _, _ in rows)
    return "\n".join(f"{a:<{width}}  {b:<24} {c}" for a, b, c in rows)


if __name__ == "__main__":
    sys.exit(main())
