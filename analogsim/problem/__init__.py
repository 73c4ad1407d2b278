"""Problem files: the unscaled equations in problem units, and their exact digital solution.

A ``.problem`` file states a system of ordinary differential equations the
way an engineer writes it before scaling it for the machine (see
``docs/problem-format.md``)::

    independent t unit=s from=0 to=20
    param k = 4
    var x unit=m max=1
    init x = 0.5
    eq x'' = -0.4*x' - k*x

:func:`load_problem` reads one into a :class:`Problem`; :func:`solve_exact`
solves it digitally to a tight tolerance, as the reference every analog run
is compared against.  Importing the package registers the problem format
(``.problem``) with :mod:`analogsim.io.formats`.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import Location, ProblemError
from ..io.formats import PROBLEM, Format, register
from .build import build_problem
from .exact import ExactSolution, solve_exact
from .formula import Formula, parse_formula
from .grammar import FILE_EXTENSION, MAX_FILE_BYTES, STATEMENTS, rules_markdown
from .model import Function, Independent, Problem, Variable, derivative_unit
from .names import call_name, derivative_name, display_name, prime_name, split_name
from .parser import decode_problem_bytes, parse_statements, read_problem_text
from .tables import Table
from .writer import format_problem

__all__ = [
    "load_problem",
    "parse_problem",
    "Problem",
    "Variable",
    "Independent",
    "Function",
    "Table",
    "Formula",
    "ExactSolution",
    "solve_exact",
    "format_problem",
    "parse_formula",
    "derivative_name",
    "call_name",
    "split_name",
    "prime_name",
    "display_name",
    "derivative_unit",
    "STATEMENTS",
    "FILE_EXTENSION",
    "rules_markdown",
]


def load_problem(path: str | Path) -> Problem:
    """Read and check the problem file ``path``.

    Tables named with ``file=`` are read relative to the file's folder.

    Raises
    ------
    AnalogsimError
        (ParseError, ExpressionError or ProblemError) naming file, line and
        column, for anything wrong with the file or its tables.
    """
    text = read_problem_text(path)
    return parse_problem(text, str(path), base_dir=Path(path).parent)


def parse_problem(text: str | bytes, path: str = "<string>", *, base_dir: str | Path | None = None) -> Problem:
    """Check problem-file ``text`` and build its :class:`Problem`.

    ``path`` is used in error messages.  Tables named with ``file=`` are read
    relative to ``base_dir`` (default: the folder of ``path``, or the current
    folder for ``"<string>"``).
    """
    if isinstance(text, (bytes, bytearray)):
        text = decode_problem_bytes(bytes(text), path)
    if not isinstance(text, str):
        raise ProblemError(f"problem text must be str or bytes, not {type(text).__name__}", Location(path))
    if len(text) > MAX_FILE_BYTES or len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise ProblemError(f"problem text is longer than the {MAX_FILE_BYTES} bytes allowed", Location(path))
    statements = parse_statements(text, path, Path(base_dir) if base_dir is not None else None)
    return build_problem(statements, path)


def _runs(problem: Problem) -> Problem:
    problem.rhs(problem.independent.start, problem.initial_state())  # the built right-hand side runs
    return problem


def _write(problem: Problem, **options) -> str:
    return format_problem(problem)


register(
    Format(
        "problem",
        (FILE_EXTENSION,),
        PROBLEM,
        "problem file",
        read=load_problem,
        check=_runs,
        write=_write,
        as_board="a problem file: `analogsim scale` makes a board of it",
    )
)
