"""The fuzz harness: a mutation corpus made from every shipped input file, and
the rule every outcome must follow.

Seeds are the files of the project's input folders (``patchboards/``,
``examples/``, ``benchmarks/``) whose suffix a loader of
format of :mod:`analogsim.io.formats` reads on its own (:data:`LOADERS`), plus the CSV tables they name; the
corpus is built when the tests run, so new boards, problems and formats join
it by existing.  Each mutant is written into a copy of the seed's folder (so
its tables, blocks and problem resolve as the seed's do) and handed to
:func:`check_input`:

* the loader either returns (a valid board, problem ...) or raises an
  ``AnalogsimError`` naming a file and line -- any other exception is a
  failure, kept with its input for the report;
* ``analogsim lint`` (and, for loadable boards, ``analogsim run`` under tight
  run guards) exits 0, 1 or 2 with no traceback.

A watchdog (SIGALRM) turns an input that hangs into a failure.
"""

from __future__ import annotations

import io
import os
import random
import re
import shutil
import signal
import traceback
from collections import Counter
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path

from analogsim.cli import main
from analogsim.errors import AnalogsimError, DiagnosticsError
from analogsim.io.formats import Format, format_for, formats

#: The formats read on their own, each fuzzed with its full check; a table is fuzzed through the files naming it.
LOADERS = [f for f in formats() if f.standalone]


def loader_for(path) -> Format | None:
    """The format that reads ``path`` on its own; None for a table or an unknown suffix."""
    fmt = format_for(path)
    return fmt if fmt is not None and fmt.standalone else None


ROOT = Path(__file__).resolve().parents[2]
SEED_FOLDERS = ("patchboards", "examples", "benchmarks")

#: Inputs checked, by kind of input, over the whole test session (printed at its end).
COUNTS: Counter = Counter()

#: Seconds one input may take before it counts as a hang.
WATCHDOG = 20.0

# ---------------------------------------------------------------------------------------------
# the seeds


@dataclass(frozen=True)
class Seed:
    path: Path  # in the repository
    loader: Format | None  # None: a CSV table, fuzzed through the files that name it
    users: tuple[Path, ...] = ()  # for a CSV: the seeds that name it


def seeds() -> list[Seed]:
    """Every input file of the project's folders, and the CSV tables they name."""
    files = []
    for folder in SEED_FOLDERS:
        base = ROOT / folder
        if base.is_dir():
            files += sorted(p for p in base.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    loaded = [(p, loader_for(p)) for p in files]
    out = [Seed(p, ld) for p, ld in loaded if ld is not None]
    readers = list(out)
    for csv in (p for p in files if p.suffix.lower() == ".csv"):
        users = tuple(s.path for s in readers if s.path.parent == csv.parent and csv.name in _text(s.path))
        if users:
            out.append(Seed(csv, None, users))
    return out


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


# ---------------------------------------------------------------------------------------------
# mutations

NUMBERS = [
    "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e308", "-1e308", "1.7976931348623157e308", "1e309",
    "-1e309", "-0", "-0.0", "0", "0.0", "1e-320", "4.9e-324", "9" * 400, "9" * 5000, "1" + "0" * 39, "10**400",
    "9**9**9", "2**1e10", "1e999999", "0x1p3", "1_0", "+", "-", "1e", ".", "1.2.3", "\u0663", "\uff11",
    "1/0", "0/0", "-1", "-1e6", "1e6", "123456789012345678901234567890", "3.", ".5e-3",
]
NAMES = [
    "zz_unknown", "__class__", "__import__", "_x", "lambda", "import", "if", "None", "True", "sin", "pi",
    "e", "max", "title", "end", "table", "param", "eq", "var", "include", "channel", "A1", "P999", "a" * 300,
    "\uff58", "\u00e9", "x'", "-x", "x.y", "x*2", "x=1", "#", "x__d1", "eval", "open", "os", "sys",
]
EXPRESSIONS = [
    "__import__('os').system('true')", "x.__class__", "(1).__class__.__bases__[0]", "[1][0]", "lambda: 1",
    "9**9**9**9", "1e309", "(" * 300 + "1" + ")" * 300, "+".join(["1"] * 1200), "sin(" * 80 + "1" + ")" * 80,
    "open('/etc/passwd')", "globals()", "eval('1')", "exec('1')", "getattr(1, 'real')", "'text'", "f'{1}'",
    "1 if 1 else 0", "[x for x in (1,)]", "x == 1", "(yield)", "await x", "*x", "{1: 2}", "1j", "...",
    "sqrt(-1)", "log(0)", "exp(1000)", "1/0", "atan2(1)", "min(1, 2, 3)", "-" * 100 + "1",
]
PATHS = [
    "../outside.csv", "/etc/passwd", "../../../../etc/passwd", "loop.csv", "fifo.csv", "folder.csv", "missing.csv",
    "a/" * 2000 + "x.csv", "..", ".", "C:\\windows\\x.csv", "~/x.csv", "%2e%2e/x.csv", "link_out.csv",
]
ENCODINGS = ["utf-16", "utf-32", "latin-1", "cp1252", "utf-8-sig", "utf-16-be"]

_NUMBER = re.compile(r"(?<![\w.'])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")
_NAME = re.compile(r"(?<![\w'.])[A-Za-z_][A-Za-z0-9_]*")
_VALUE = re.compile(r"=\s*([^\s#]+)")
_FILE = re.compile(r"(file=|problem\s+|include\s+\S+\s+)(\S+)")


class Mutator:
    """Deterministic mutations of one file's bytes (``random.Random(seed)``)."""

    def __init__(self, rng: random.Random, splice: list[str]):
        self.rng = rng
        self.splice = splice  # lines of other corpus files
        self.ops = [
            (self.delete_line, 10), (self.duplicate_line, 8), (self.swap_lines, 8), (self.move_line, 4),
            (self.truncate, 6), (self.truncate_bytes, 3), (self.random_bytes, 4), (self.flip_byte, 4),
            (self.encoding, 3), (self.line_endings, 3), (self.control, 3),
            (self.number, 16), (self.name, 12), (self.expression, 8), (self.path, 5), (self.splice_line, 6),
            (self.empty, 1), (self.repeat_file, 1), (self.long_line, 1), (self.many_lines, 0.3),
        ]
        self.weights = [w for _, w in self.ops]

    def mutate(self, data: bytes) -> tuple[bytes, list[str]]:
        done = []
        for _ in range(1 + min(int(self.rng.expovariate(1.2)), 4)):
            op = self.rng.choices(self.ops, self.weights)[0][0]
            data = op(data)
            done.append(op.__name__)
        return data, done

    # -- helpers
    def _lines(self, data: bytes) -> list[bytes]:
        return data.split(b"\n")

    def _pick(self, seq):
        return seq[self.rng.randrange(len(seq))] if seq else None

    def _sub_match(self, text: str, pattern: re.Pattern, replacement: str, group: int = 0) -> str:
        matches = list(pattern.finditer(text))
        if not matches:
            return text
        m = self._pick(matches)
        return text[: m.start(group)] + replacement + text[m.end(group):]

    def _text_op(self, data: bytes, fn) -> bytes:
        text = data.decode("utf-8", errors="surrogateescape")
        return fn(text).encode("utf-8", errors="surrogateescape")

    # -- line-level
    def delete_line(self, data):
        lines = self._lines(data)
        if len(lines) > 1:
            del lines[self.rng.randrange(len(lines))]
        return b"\n".join(lines)

    def duplicate_line(self, data):
        lines = self._lines(data)
        i = self.rng.randrange(len(lines))
        lines.insert(i, lines[i])
        return b"\n".join(lines)

    def swap_lines(self, data):
        lines = self._lines(data)
        i, j = self.rng.randrange(len(lines)), self.rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
        return b"\n".join(lines)

    def move_line(self, data):
        lines = self._lines(data)
        line = lines.pop(self.rng.randrange(len(lines)))
        lines.insert(self.rng.randrange(len(lines) + 1), line)
        return b"\n".join(lines)

    def splice_line(self, data):
        lines = self._lines(data)
        lines.insert(self.rng.randrange(len(lines) + 1), self._pick(self.splice).encode("utf-8", "surrogateescape"))
        return b"\n".join(lines)

    def truncate(self, data):
        return data[: self.rng.randrange(len(data) + 1)]

    def truncate_bytes(self, data):  # cut inside a line, maybe inside a UTF-8 sequence
        return data[: max(0, len(data) - self.rng.randrange(1, 8))]

    def empty(self, data):
        return self._pick([b"", b"\n", b"   \n\t\n", b"#\n", "\ufeff".encode()])

    def repeat_file(self, data):
        return data * self.rng.choice([2, 3])

    def long_line(self, data):
        lines = self._lines(data)
        i = self.rng.randrange(len(lines))
        lines[i] = lines[i] + b" " + self.rng.choice([b"x", b"x*2", b"1", b"k=1"]) * self.rng.choice([300, 3000, 30000])
        return b"\n".join(lines)

    def many_lines(self, data):
        lines = self._lines(data)
        line = self._pick([ln for ln in lines if ln.strip()] or [b"x"])
        return b"\n".join(lines + [line] * 5100)

    # -- bytes and encodings
    def random_bytes(self, data):
        i = self.rng.randrange(len(data) + 1)
        return data[:i] + self.rng.randbytes(self.rng.randrange(1, 24)) + data[i:]

    def flip_byte(self, data):
        if not data:
            return data
        i = self.rng.randrange(len(data))
        return data[:i] + bytes([data[i] ^ (1 << self.rng.randrange(8))]) + data[i + 1:]

    def encoding(self, data):
        text = data.decode("utf-8", errors="replace")
        enc = self.rng.choice(ENCODINGS)
        return text.encode(enc, errors="replace")

    def line_endings(self, data):
        return self.rng.choice([data.replace(b"\n", b"\r\n"), data.replace(b"\n", b"\r"), data.replace(b" ", b"\t")])

    def control(self, data):
        chars = ["\x00", "\x0b", "\x0c", "\x1b", "\x7f", "\u0085", "\u2028", "\u2029", "\u00a0", "\u200b", "\ufeff", "\ud800"]
        ch = self.rng.choice(chars).encode("utf-8", "surrogatepass")
        i = self.rng.randrange(len(data) + 1)
        return data[:i] + ch + data[i:]

    # -- tokens
    def number(self, data):
        return self._text_op(data, lambda t: self._sub_match(t, _NUMBER, self.rng.choice(NUMBERS)))

    def name(self, data):
        return self._text_op(data, lambda t: self._sub_match(t, _NAME, self.rng.choice(NAMES)))

    def expression(self, data):
        return self._text_op(data, lambda t: self._sub_match(t, _VALUE, self.rng.choice(EXPRESSIONS), group=1))

    def path(self, data):
        return self._text_op(data, lambda t: self._sub_match(t, _FILE, self.rng.choice(PATHS), group=2))


# ---------------------------------------------------------------------------------------------
# the checking of one input


@dataclass
class Failure:
    kind: str
    seed: str
    mutations: list[str]
    detail: str
    data: bytes = field(repr=False, default=b"")

    def __str__(self) -> str:
        return f"[{self.kind}] seed {self.seed} after {'+'.join(self.mutations)}:\n{self.detail}"


class Hang(Exception):
    pass


@contextmanager
def watchdog(seconds: float, processor: bool = False):
    """An input that takes longer than ``seconds`` raises :class:`Hang`: seconds of wall time,
    or (``processor``) of processor time, which a busy machine does not stretch."""
    if not hasattr(signal, "setitimer"):
        yield
        return
    if processor:
        signum, timer, what = signal.SIGPROF, signal.ITIMER_PROF, " of processor time"
    else:
        signum, timer, what = signal.SIGALRM, signal.ITIMER_REAL, ""

    def fire(signum, frame):
        raise Hang(f"no outcome after {seconds:g} s{what}")

    old = signal.signal(signum, fire)
    signal.setitimer(timer, seconds)
    try:
        yield
    finally:
        signal.setitimer(timer, 0)
        signal.signal(signum, old)


_DIAG = re.compile(r"^(?P<path>.+?):(?P<line>\d+)(?::\d+)?: (error|warning): \S")
_WHOLE_FILE = re.compile(r"^(?P<path>[^:]+(?::[^:\d][^:]*)*): (error|warning): \S")


def error_problem(err: AnalogsimError) -> str | None:
    """Why an error does not name a file and line (None when it does)."""
    problems = []
    errors = [d for d in err.diagnostics if d.severity == "error"] if isinstance(err, DiagnosticsError) else [err]
    for e in errors:
        loc = e.location
        if not loc.path:
            problems.append(f"no file in {str(e)!r}")
        elif loc.line is None and not _whole_file(str(e)) and not loc.path.endswith(".json"):
            problems.append(f"no line in {str(e)!r}")
        if "\n" in e.message:
            problems.append(f"a message of several lines: {e.message!r}")
    return "; ".join(problems) or None


#: Errors about a file as a whole (it cannot be read, is too big, is not text): no line to name.
WHOLE_FILE_ERRORS = (
    "no such", "not found", "is a folder", "is not a regular file", "is not a file", "cannot read", "bytes, more than",
    "more than the", "lies outside", "cannot resolve", "is empty", "has no rows", "NUL", "not UTF-8", "absolute paths",
    "empty or invalid file name", "this command reads", "a problem file", "this is a", "empty problem file",
    "empty board",
    # a run's own limits and failures are about the run (the element responsible is named in the text)
    "solver steps", "wall-time limit", "the solver stopped", "diverged", "became",
)


def _whole_file(message: str) -> bool:
    return any(key in message for key in WHOLE_FILE_ERRORS) or bool(_POINTER.search(message))


#: A JSON file's errors name the place by JSON pointer (``/M0/elements[4]``) rather than by line.
_POINTER = re.compile(r"\.json: error: .*?(?<![\w/])/(?:[A-Za-z]\w*|\d+)")


def located(line: str) -> bool:
    """Whether one printed diagnostic names its file and line (or is about the whole file).

    A JSON configuration (LUCIDAC) has no statement lines: its diagnostics name
    the file and the element or JSON pointer they are about."""
    whole = _WHOLE_FILE.match(line)
    return bool(_DIAG.match(line) or (whole and (_whole_file(line) or whole.group("path").endswith(".json"))))


@contextmanager
def parser_built_once():
    """``analogsim.cli.main`` with its argument parser built once (building it
    costs more than linting a small board; parsing with it leaves it as it was)."""
    from analogsim import cli as module

    original = module.build_parser
    parser = original()
    module.build_parser = lambda: parser
    try:
        yield
    finally:
        module.build_parser = original


def cli(*args) -> tuple[object, str, str, str | None]:
    """``analogsim ARGS`` in-process: (status, stdout, stderr, traceback of an escaped exception)."""
    out, err = io.StringIO(), io.StringIO()
    escaped = None
    with redirect_stdout(out), redirect_stderr(err):
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:
            status = exc.code
        except Hang:
            raise
        except BaseException:  # noqa: BLE001 - exactly what the fuzz run hunts for
            status, escaped = None, traceback.format_exc()
    return status, out.getvalue(), err.getvalue(), escaped


class Workspace:
    """A copy of the seed folders in a temporary folder, with traps beside the seeds
    (a FIFO, a symlink loop, a folder, a link out of the folder)."""

    def __init__(self, tmp: Path):
        self.root = tmp
        for folder in SEED_FOLDERS:
            src = ROOT / folder
            if src.is_dir():
                shutil.copytree(src, tmp / folder, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
        (tmp / "outside.csv").write_text("x,y\n0,0\n1,1\n")
        for d in {p.parent for p in tmp.rglob("*") if p.is_file()}:
            self._traps(d)

    def _traps(self, d: Path) -> None:
        try:
            if hasattr(os, "mkfifo") and not (d / "fifo.csv").exists():
                os.mkfifo(d / "fifo.csv")
            if not (d / "loop.csv").is_symlink():
                os.symlink("loop.csv", d / "loop.csv")
            (d / "folder.csv").mkdir(exist_ok=True)
            if not (d / "link_out.csv").is_symlink():
                os.symlink(self.root / "outside.csv", d / "link_out.csv")
        except OSError:
            pass

    def place(self, seed: Path) -> Path:
        return self.root / seed.relative_to(ROOT)


class FuzzRun:
    """Feeds mutants to the loaders and collects every broken rule."""

    def __init__(self, workspace: Workspace, seed: int = 0, lint_every: int = 1, run_every: int = 1):
        self.ws = workspace
        self.rng = random.Random(seed)
        self.lint_every = lint_every
        self.run_every = run_every
        self.failures: list[Failure] = []
        self.outcomes: Counter = Counter()
        self.count = 0
        self.loadable = 0
        splice = []
        for s in seeds():
            splice += _text(s.path).splitlines()
        self.mutator = Mutator(self.rng, splice or ["x"])

    def fuzz_seed(self, seed: Seed, n: int) -> None:
        original = seed.path.read_bytes()
        for _ in range(n):
            data, ops = self.mutator.mutate(original)
            # every mutant goes to a new file (rewriting one file in place is slow on some disks)
            fresh = self.ws.place(seed.path).with_name(f"_fuzz{self.count}{seed.path.suffix}")
            fresh.write_bytes(data)
            if seed.loader is not None:
                self.check(seed.loader, fresh, seed.path.name, ops, data)
                fresh.unlink()
            else:  # a CSV: put in place of the table, read through a file that names it
                os.replace(fresh, self.ws.place(seed.path))
                user = seed.users[self.rng.randrange(len(seed.users))]
                self.check(loader_for(user), self.ws.place(user), f"{seed.path.name} via {user.name}", ops, data)
        if seed.loader is None:
            fresh = self.ws.place(seed.path).with_name("_fuzz_original.csv")
            fresh.write_bytes(original)
            os.replace(fresh, self.ws.place(seed.path))

    def check(self, loader: Format, path: Path, seed: str, ops: list[str], data: bytes) -> None:
        """One input: ``analogsim lint`` (every ``lint_every``-th), the loader's full
        check (for the inputs lint passes or did not see), and for every
        ``run_every``-th loadable board ``analogsim run`` under tight guards."""
        self.count += 1
        COUNTS[loader.name] += 1
        try:
            with watchdog(WATCHDOG):
                linted = None
                if self.count % self.lint_every == 0:
                    linted = self._cli(["lint", path], seed, ops, data)
                ok = False
                if linted in (None, 0, 1):
                    ok = self._load(loader, path, seed, ops, data)
                else:
                    self.outcomes["refused"] += 1
                if ok and loader.runs:
                    self.loadable += 1
                    if self.loadable % self.run_every == 0:
                        COUNTS["runs"] += 1
                        args = ["run", path, "--max-steps", "3000", "--samples", "20", "--until", "2", "--timeout", "5"]
                        self._cli(args, seed, ops, data)
        except Hang as hang:
            self.failures.append(Failure("hang", seed, ops, str(hang), data))

    def _load(self, loader, path, seed, ops, data) -> bool:
        try:
            loader.load(str(path))
        except AnalogsimError as err:
            self.outcomes["refused"] += 1
            problem = error_problem(err)
            if problem:
                self.failures.append(Failure("no file:line", seed, ops, problem, data))
            return False
        except Hang:
            raise
        except BaseException:  # noqa: BLE001
            self.failures.append(Failure("exception", seed, ops, traceback.format_exc(limit=-12), data))
            return False
        self.outcomes["valid"] += 1
        return True

    def _cli(self, args, seed, ops, data):
        """The command's exit status (None if it broke a rule)."""
        status, out, err, escaped = cli(*args)
        if not escaped and "RuntimeWarning" in err:
            self.failures.append(Failure(f"a numpy warning from `{args[0]}`", seed, ops, err, data))
            return None
        if escaped or "Traceback" in out + err:
            self.failures.append(Failure(f"traceback from `{args[0]}`", seed, ops, escaped or err, data))
            return None
        if status not in (0, 1, 2):
            self.failures.append(Failure(f"`{args[0]}` exit status {status!r}", seed, ops, err, data))
            return None
        lines = out.splitlines() if args[0] == "lint" else err.splitlines() if status == 2 else []
        for line in lines:
            if not located(line):
                self.failures.append(Failure(f"`{args[0]}` line without file:line", seed, ops, line, data))
                return None
        return status

    def report(self, limit: int = 5) -> str:
        shown = "\n\n".join(str(f) for f in self.failures[:limit])
        return f"{len(self.failures)} of {self.count} fuzzed inputs broke the rules:\n\n{shown}"


def budget(seed_list: list[Seed], total: int) -> dict[Path, int]:
    """Mutants per seed: ``total`` shared out, fewer for big files (their inputs
    cost more to read), at least 8 each."""
    cost = {}
    for s in seed_list:
        read = [s.path, *s.users] if s.loader is None else [s.path]
        for f in list(read):  # the tables (and other files) each read names beside it
            text = _text(f)
            read += [g for g in f.parent.iterdir() if g.is_file() and g != f and g.name in text]
        cost[s.path] = max(sum(f.stat().st_size for f in set(read)), 500) ** 0.8
    weight = {p: 1.0 / c for p, c in cost.items()}
    scale = total / sum(weight.values())
    return {p: max(8, int(round(w * scale))) for p, w in weight.items()}
