"""The examples that end every subcommand's ``--help``: two or three each, in order, run as
written from a checkout's root (a test runs them all)."""

from __future__ import annotations

import argparse

__all__ = ["EXAMPLES", "add_examples"]

#: command -> (command line, what it does)
EXAMPLES: dict[str, list[tuple[str, str]]] = {
    "run": [
        ("analogsim run patchboards/overload_demo.board", "final values; A1 overloads at t = 4.60517 s"),
        ("analogsim run patchboards/damped_oscillator.board --csv damped.csv --plot damped.png", "every sample, in problem units"),
        ("analogsim run patchboards/overload_demo.board --fail-on-overload", "exits 3: a lamp lit"),
    ],
    "lint": [
        ("analogsim lint patchboards/*", "every shipped file: exit 0 clean, 1 warnings, 2 errors"),
        ("analogsim lint patchboards/mass_spring_damper.problem", "a problem file before scaling it"),
    ],
    "check": [
        ("analogsim check patchboards/harmonic_oscillator.board", "PASSED within 0.1% of full scale"),
        ("analogsim check patchboards/fig25_system_function_w0p1.board --json", "error per variable, as JSON"),
    ],
    "scale": [
        ("analogsim scale patchboards/mass_spring_damper.problem -o msd.board", "the worked example of docs/scaling.md"),
        ("analogsim scale patchboards/harmonic_oscillator.problem -o h/h.board --time-scale 2", "two problem seconds a machine second"),
    ],
    "tables": [
        ("analogsim tables --check", "scaling_tables/ up to date with patchboards/"),
        ("analogsim tables patchboards/harmonic_oscillator.board --out tables", "one board's table into tables/"),
    ],
    "reproduce": [
        ("analogsim reproduce list", "the reproducible results"),
        ("analogsim reproduce table1", "Table 1 beside the report's columns"),
        ("analogsim reproduce euler --json --plot figures", "every field as JSON, and the figures in figures/"),
    ],
    "sysfun": [
        ("analogsim sysfun patchboards/wind_shaping_filter.problem --omega 0.1 -o sf/sf.board", "a system-function board"),
        ("analogsim sysfun patchboards/wind_shaping_filter.problem --omega 0.01 --start frozen -o sf/frozen.board",
         "starting on the frozen system function (Figure 30)"),
    ],
    "import": [
        ("analogsim import examples/interop/lorenz.dda -o lorenz.board --profile reac", "a DDA program, patched for the REAC"),
        ("analogsim import examples/interop/lorenz.json -o lucidac.board", "a LUCIDAC circuit"),
    ],
    "export": [
        ("analogsim export patchboards/harmonic_oscillator.board --to dda", "a board as a DDA program"),
        ("analogsim export patchboards/harmonic_oscillator.board --to dda -o h.dda", "... into a file"),
    ],
    "adjoint": [
        ("analogsim adjoint patchboards/wind_filter_forward.problem --input x --output y -o adj/adj.board",
         "the adjoint board"),
        ("analogsim run adj/adj.board --set h1=7", "sigma2: the variance at 7 km"),
    ],
    "potset": [
        ("analogsim potset patchboards/fig25_system_function_w0p1.board --profile reac", "dials set under load"),
        ("analogsim potset patchboards/damped_oscillator.board --json", "the same as JSON"),
    ],
    "draw": [
        ("analogsim draw patchboards/bouncing_ball.board -o ball.svg", "the computer diagram"),
        ("analogsim draw patchboards/fig25_system_function_w0p1.board -o fig25.png", "Figure 25, as a PNG"),
    ],
    "panel": [
        ("analogsim panel patchboards/damped_oscillator.board --save panel.png", "the front panel, drawn into a file (a window without --save)"),
        ("analogsim panel patchboards/van_der_pol.board --xy x x_d1 --save vdp-panel.png", "the X-Y scope, drawn into a file"),
    ],
    "demo": [
        ("analogsim demo list", "the gallery"),
        ("analogsim demo lorenz --plot pictures", "with its diagram and X-Y plot"),
    ],
}


def add_examples(parser: argparse.ArgumentParser, command: str) -> None:
    """End ``parser``'s help with the command's examples (after any epilog it has)."""
    lines = ["examples:"]
    for line, what in EXAMPLES.get(command, ()):
        lines += [f"  {line}", f"      {what}"]
    parser.epilog = "\n\n".join(part for part in (parser.epilog, "\n".join(lines)) if part)
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
