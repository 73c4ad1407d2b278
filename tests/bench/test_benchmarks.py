"""The benchmark script runs at a tiny size (so it cannot rot); speed is not asserted."""

from __future__ import annotations

import importlib.util
import json

from tests.support import ROOT


def test_benchmark_smoke(capsys):
    spec = importlib.util.spec_from_file_location("bench_run", ROOT / "benchmarks" / "run.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    assert bench.main(["--quick", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("ratio_vs_handwritten", "sweep_speedup", "compile_ms", "ensemble_20k_s", "parallel_speedup", "ensemble_20k_peak_memory_mb"):
        assert data[key] > 0
    # correctness guards: the timed runs computed the same thing as the hand-written ones
    assert data["a"]["max_diff_machine_units"] < 1e-5
    assert data["c"]["max_diff_machine_units"] < 1e-5
    assert data["e"]["amplifiers"] == 60
    assert data["knob_redraw_ms"] and all(ms > 0 for ms in data["knob_redraw_ms"].values())
    # the timed knob left the trace of a fresh run with that setting
    assert all(g["max_diff_vs_fresh_run"] < 1e-12 for g in data["h"].values())
