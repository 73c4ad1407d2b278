"""The fuzz of the command line's options: random valid and invalid option values
on random shipped boards and problems, and the rule every outcome must follow.

Each input is one command (``run``, ``check``, ``scale``, ``sysfun``,
``adjoint``, ``draw``) on a shipped file with a few of its options given
random values: most of them valid (numbers in range, known names, a writable
path), the rest not (not a number, NaN, infinities, 1e308 and 5e-324, out of
range, unknown names, a path 300 characters long, a folder that does not
exist, the file the command reads).  The command either succeeds or exits 2
with one ``error:`` line; no traceback, no numpy warning, no other exit
status, and no input runs past the :data:`WATCHDOG` (run budgets are given,
as a user in a hurry would, after the fuzzed options).  The draws come from
``random.Random(seed)``: the same inputs on every machine.
"""

from __future__ import annotations

import random
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from tests.fuzz.fuzzing import ROOT, Hang, cli, watchdog

#: Option inputs checked, by command, over the whole test session (printed at its end).
COUNTS: Counter = Counter()
#: The inputs that broke the rule, by what they did (printed with the counts).
BROKEN: Counter = Counter()
#: Seconds of processor time one command may take before it counts as over the budget (processor
#: time: a busy machine does not make a command over the budget).
WATCHDOG = 20.0


# the shipped files each command is fuzzed on (cheap to run, between them every kind of element)
BOARDS = [
    "harmonic_oscillator.board", "overload_demo.board", "damped_oscillator.board", "decay_chain.board",
    "van_der_pol.board", "bouncing_ball.board", "lorenz.board", "mass_spring_damper.board",
    "wind_filter_forward.board", "sysfun_sweep.board", "fig25_system_function_w0p1.board",
]
PROBLEMS = [
    "harmonic_oscillator.problem", "damped_oscillator.problem", "decay_chain.problem", "mass_spring_damper.problem",
    "system_function_w0p1.problem", "sysfun_sweep.problem",
    "euler_system_function.problem", "wind_shaping_filter.problem",
]
CHECKED = ["harmonic_oscillator.board", "damped_oscillator.board", "decay_chain.board", "mass_spring_damper.board"]
SYSFUN = ["wind_shaping_filter.problem", "system_function_w0p1.problem", "euler_system_function.problem"]
ADJOINT = [("wind_filter_forward.problem", "x", "y")]

BAD_NUMBERS = [
    "nan", "-nan", "inf", "-inf", "1e308", "-1e308", "1e309", "5e-324", "-5e-324", "1e-320", "0", "-0", "-1",
    "1e200", "-1e200", "abc", "", "1,5", "0x10", "1e", "9" * 400, "1_000", "--", "١", "1e-300",
]
BAD_WORDS = ["", "zz_unknown", "a" * 300, "-x", "x=", "=1", "x==1", "nan=1", "x=nan", "x=inf", "x=1e309", "é", "'"]


@dataclass
class Failure:
    args: list[str]
    detail: str

    def __str__(self) -> str:
        return f"analogsim {' '.join(self.args)}\n{self.detail}"


class OptionFuzz:
    """Draws option inputs and checks each."""

    def __init__(self, workspace: Path, seed: int = 0):
        self.ws = workspace
        self.rng = random.Random(seed)
        self.failures: list[Failure] = []
        self.outcomes: Counter = Counter()
        self.count = 0
        self.out = workspace / "out"
        self.out.mkdir(exist_ok=True)

    # -- values ---------------------------------------------------------------------------
    def number(self, lo: float, hi: float, good: float = 0.7, integer: bool = False) -> str:
        """A value in [lo, hi] (log-uniform where both are positive), else a bad one."""
        rng = self.rng
        if rng.random() < good:
            if lo > 0 and hi / lo > 100:
                value = lo * (hi / lo) ** rng.random()
            else:
                value = lo + (hi - lo) * rng.random()
            return str(int(round(value))) if integer else repr(value)
        return rng.choice(BAD_NUMBERS + [repr(hi * 10.0 ** rng.randint(1, 300)), repr(-abs(hi) * 3)])

    def output(self, suffix: str, reading: Path | None = None) -> str:
        """A path to write (most often a good one)."""
        rng = self.rng
        good = str(self.out / f"o{self.count}{suffix}")
        bad = [
            str(self.out / ("a" * 300 + suffix)), str(self.out / "missing" / f"x{suffix}"), str(self.out),
            str(self.out / f"o{suffix}.d" / ("b" * 250 + suffix)), "", str(self.out / "x.unknown"),
        ]
        if reading is not None:
            bad.append(str(reading))
        return good if rng.random() < 0.75 else rng.choice(bad)

    def word(self, good: list[str]) -> str:
        return self.rng.choice(good) if self.rng.random() < 0.7 else self.rng.choice(BAD_WORDS)

    def assignment(self, names: list[str]) -> str:
        if self.rng.random() < 0.7:
            return f"{self.rng.choice(names)}={self.number(-1.0, 1.0)}"
        return self.rng.choice(BAD_WORDS)

    def nonideal(self) -> str:
        rng = self.rng
        name = rng.choice(["bandwidth", "leakage", "absorption_tau", "finite_gain", "pot_loading", "absorption",
                           "drift", "servo_lag", "multiplier_error", "clipping", "dial", "all", "zz"])
        value = rng.choice(["on", "off", self.number(1e-3, 1e6, good=0.5), rng.choice(BAD_NUMBERS)])
        return f"{name}={value}" if name != "all" else value

    # -- the commands ---------------------------------------------------------------------
    def draw_args(self) -> list[str]:
        """One command line."""
        rng = self.rng
        # (shares by cost: a check or an adjoint board costs tens of runs)
        command = rng.choices(["run", "check", "scale", "sysfun", "adjoint", "draw"], [12, 1, 2, 2, 0.5, 1])[0]
        return getattr(self, f"_{command}")()

    def _some(self, options: dict, k: int | None = None) -> list[str]:
        """``k`` of the options (name -> value maker), each once."""
        names = self.rng.sample(sorted(options), k if k is not None else self.rng.randint(1, min(3, len(options))))
        out = []
        for name in names:
            out += [name, options[name]()]
        return out

    def _run(self) -> list[str]:
        board = self.ws / "patchboards" / self.rng.choice(BOARDS)
        csv = lambda: self.output(".csv", board)  # noqa: E731
        options = {
            "--until": lambda: self.number(0.01, 5.0),
            "--samples": lambda: self.number(2, 400, integer=True),
            "--diverge": lambda: self.number(1.0, 1e6),
            "--hold": lambda: f"{self.number(0.0, 2.0)}:{self.number(0.0, 1.0)}",
            "--set": lambda: self.assignment(["k", "omega", "zeta", "x0", "mu", "a"]),
            "--freeze": lambda: self.assignment(["x", "h", "y", "v"]),
            "--sweep": lambda: f"{self.word(['k', 'omega', 'mu'])}={self.number(0.1, 1)}:{self.number(0.1, 1)}:{self.number(2, 4, integer=True)}",
            "--ensemble": lambda: self.number(2, 4, integer=True),
            "--rep": lambda: f"{self.number(0.1, 2.0)}:{self.number(1, 3, integer=True)}:{self.number(0.0, 0.05)}",
            "--csv": csv,
            "--plot": lambda: self.output(self.rng.choice([".svg", ".png", ".xyz"]), board),
            "--profile": lambda: self.word(["ideal", "reac"]),
            "--nonideal": self.nonideal,
            "--method": lambda: self.word(["RK45", "DOP853", "Radau", "LSODA"]),
        }
        args = ["run", str(board), *self._some(options)]
        # the budget of a user in a hurry, last (so that it wins over a fuzzed one)
        short = [*(["--until", "2"] if "--until" not in args else []), *(["--samples", "50"] if "--samples" not in args else [])]
        return [*args, *short, "--quiet", "--max-steps", "3000", "--timeout", "5"]

    def _check(self) -> list[str]:
        board = self.ws / "patchboards" / self.rng.choice(CHECKED)
        options = {
            "--tolerance": lambda: self.number(1e-3, 10.0),
            "--set": lambda: self.assignment(["k", "omega", "zeta", "x0", "mu"]),
            "--profile": lambda: self.word(["ideal", "reac"]),
            "--nonideal": self.nonideal,
        }
        return ["check", str(board), *self._some(options)]

    def _scale(self) -> list[str]:
        problem = self.ws / "patchboards" / self.rng.choice(PROBLEMS)
        return ["scale", str(problem), "-o", self.output(".board", problem),
                *(["--time-scale", self.number(0.01, 100.0)] if self.rng.random() < 0.6 else [])]

    def _sysfun(self) -> list[str]:
        problem = self.ws / "patchboards" / self.rng.choice(SYSFUN)
        options = {
            "--time-scale": lambda: self.number(0.01, 100.0),
            "--start": lambda: self.word(["zero", "frozen"]),
            "--max": lambda: self.assignment(["H", "H'"]),
            "--init": lambda: self.assignment(["Hr", "Hi"]),
        }
        return ["sysfun", str(problem), "--omega", self.number(1e-3, 10.0), "-o", self.output(".board", problem),
                *(self._some(options) if self.rng.random() < 0.6 else [])]

    def _adjoint(self) -> list[str]:
        name, x, y = self.rng.choice(ADJOINT)
        problem = self.ws / "patchboards" / name
        options = {
            "--intensity": lambda: self.number(1e-3, 1e3),
            "--time-scale": lambda: self.number(0.1, 10.0),
            "--problem-out": lambda: self.output(".problem", problem),
        }
        return ["adjoint", str(problem), "--input", self.word([x]), "--output", self.word([y]),
                "-o", self.output(".board", problem), *(self._some(options) if self.rng.random() < 0.6 else [])]

    def _draw(self) -> list[str]:
        board = self.ws / "patchboards" / self.rng.choice(BOARDS[:6])
        return ["draw", str(board), "-o", self.output(self.rng.choice([".svg", ".svg", ".pdf", ".xyz"]), board),
                *(["--title", self.word(["a title", "x" * 40])] if self.rng.random() < 0.3 else [])]

    # -- the rule -------------------------------------------------------------------------
    def check(self, args: list[str]) -> None:
        self.count += 1
        COUNTS[args[0]] += 1
        start = time.process_time()
        try:
            with watchdog(WATCHDOG, processor=True):
                status, out, err, escaped = cli(*args)
        except Hang as hang:
            self._broke(args, "over the budget", str(hang))
            return
        took = time.process_time() - start
        if escaped or "Traceback" in out + err:
            self._broke(args, "tracebacks", escaped or err)
        elif "Warning" in err:
            self._broke(args, "warnings", err)
        elif status not in (0, 1, 2):
            self._broke(args, "other exit statuses", f"exit status {status!r}: {err}")
        elif status == 2 and not _one_error(err):
            self._broke(args, "exits 2 without one error line", repr(err))
        else:
            self.outcomes["refused" if status == 2 else "done"] += 1
            self.outcomes["slowest"] = max(self.outcomes["slowest"], int(took * 1000))

    def _broke(self, args: list[str], what: str, detail: str) -> None:
        BROKEN[what] += 1
        self.failures.append(Failure(args, f"{what}: {detail}"))

    def fuzz(self, n: int) -> None:
        for _ in range(n):
            self.check(self.draw_args())

    def report(self, limit: int = 6) -> str:
        shown = "\n\n".join(str(f) for f in self.failures[:limit])
        return f"{len(self.failures)} of {self.count} option inputs broke the rules:\n\n{shown}"


def _one_error(err: str) -> bool:
    """An exit 2 says why in one ``error:`` line (an argparse refusal: its usage, then the line);
    a board or problem with several errors has one line each, every one an ``error:`` line."""
    lines = [line for line in err.splitlines() if line.strip() and "warning:" not in line]
    if not lines:
        return False
    if lines[0].startswith("usage:"):
        return "error:" in lines[-1] and sum("error:" in line for line in lines) == 1
    return all("error:" in line for line in lines)


def workspace(tmp: Path) -> Path:
    """A copy of the shipped boards and problems to read (outputs go beside, into ``out/``)."""
    import shutil

    shutil.copytree(ROOT / "patchboards", tmp / "patchboards")
    return tmp
