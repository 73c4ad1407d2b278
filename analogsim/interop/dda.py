"""Bernd Ulmann's traditional DDA language, read into a board and written from one.

A DDA program is a list of assignments ``name = element(arguments)`` in any
order (the syntax is a subset of Python's, so it is read with :mod:`ast` --
parsed, never executed -- and every node checked against a whitelist).  The
elements and their meaning follow anabrid's PyAnalog (``dda/dsl.py``,
``dda/computing_elements.py``; docs/interop.md gives the rule of each):

``const(c)``            a constant
``neg(a)``              ``-a``                               -> a sign changer (``inv``)
``sum(a, b, ...)``      ``-(a + b + ...)``                   -> a summer
``int(a, ..., dt, ic)`` output ``ic`` at t = 0, ``d/dt = -(a + ...)``  -> an integrator
``mult(a, b, ...)``     ``a·b·...``                          -> a multiplier; a constant factor
                                                                is a coefficient (pot, input gain)
``div(a, c)``           ``a / c`` for a constant ``c``       -> a coefficient
``div(a, b)``, ``sqrt(a)`` ``a / b`` by a signal, ``√a``      -> a high-gain amplifier with a multiplier
                                                                in its feedback (``z·b``, ``z·z``)
``sin(a)``, ``cos(a)``  the sine and cosine of ``a`` radians  -> a servo resolver (``res``), a constant
                                                                factor of ``a`` its range; ``mult(r, sin(a))``
                                                                excites its rotor with ``r``

Time is the program's ``t``: ``dt`` is the step of a DDA simulator, so with one
``dt`` throughout every integrator has unit rate in t (as PyAnalog's SciPy
simulation has it); an integrator whose ``dt`` differs from the first
integrator's integrates ``dt_i/dt_1`` times as fast (as its C++ simulation,
which steps every integrator by its own ``dt``, has it).

Every named variable that is a signal is a net and a recorder channel of the
same name; anonymous terms are nets ``name.1``, ``name.2``...; inverted nets are
``-name``; constants come from the reference buses.

:func:`write_dda` writes a board as a DDA program.  Comments ``# analogsim: ...``
carry what DDA cannot say (designators, net names, formulas, headers,
channels); :func:`read_dda` uses them when present and checks each formula
against the number in the code, so a program edited after export still means
what its code says.
"""

from __future__ import annotations

import ast
import io
import keyword
import math
import re
import sys
import tokenize
from dataclasses import dataclass, field
from pathlib import Path

from ..check import SettingResolver, check_board, errors_of, resolve_params
from ..elements import ELEMENTS
from ..errors import (
    AnalogsimError,
    DiagnosticsError,
    ExpressionError,
    Location,
    ParseError,
)
from ..expr import parse_expr, parse_source
from ..io.files import read_text
from ..netlist import grammar as g
from ..netlist.ir import Board
from ..netlist.parser import split_words
from ..netlist.writer import format_number
from .build import CircuitBuilder, Statement

__all__ = ["read_dda", "load_dda", "write_dda", "looks_like_dda", "SUPPORTED", "UNSUPPORTED", "MARK"]

#: DDA elements with a counterpart on the emulated machines.
SUPPORTED = ("const", "neg", "sum", "int", "mult", "div", "sqrt", "sin", "cos")
#: DDA elements (PyAnalog's list and the older Perl dda2c) that the machines lack.
UNSUPPORTED = (
    "funcgen", "dead_upper", "dead_lower", "min", "max", "lt", "le", "gt", "ge",
    "abs", "exp", "floor", "diff",
)  # fmt: skip
#: The DDA calls a resolver's windings stand for (its ``fn=``).
_RESOLVED = ("sin", "cos")
#: The comment marker of the annotations `write_dda` adds.
MARK = "# analogsim:"
_HEADER_KEYWORDS = ("title", "profile", "operate", "time", "problem", "param", "channel")
_MAX_DEPTH = 100  # nesting of calls in one statement
_EXPORTABLE = ("int", "sum", "inv", "pot", "mul", "ref", "res", "hg")


# -- reading --------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Term:
    kind: str  # "num", "name", "call"
    loc: Location
    value: float = 0.0
    name: str = ""
    args: tuple[_Term, ...] = ()


@dataclass
class _Assign:
    name: str
    term: _Term
    loc: Location
    index: int
    note: tuple[str, str, list[tuple[str, str]], str] | None = None  # designator, net, settings, comment


@dataclass
class _Program:
    path: str
    assigns: list[_Assign]
    headers: list[Statement] = field(default_factory=list)


def _syntax_error(err: SyntaxError, lines: list[str], path: str) -> ParseError:
    """Python's refusal of the text as one error at its line and column (none where Python gives none)."""
    message, col = err.msg, err.offset or None
    digits = re.search(r"value has (\d+) digits", message)
    if digits:  # Python's limit on integer literals, in the file's words
        line = lines[err.lineno - 1] if err.lineno and 0 < err.lineno <= len(lines) else ""
        literal = re.search(r"\d{%d,}" % int(digits.group(1)), line)
        col = literal.start() + 1 if literal else None
        message = f"a number of {digits.group(1)} digits, more than the {sys.get_int_max_str_digits()} a number may have"
    return ParseError(f"cannot read DDA: {message}; expected lines `name = element(arguments)`", Location(path, err.lineno, col))


def _line_too_deep(lines: list[str]) -> int:
    """The first line that alone is too deeply nested to read (else the longest line)."""
    for n, line in enumerate(lines, 1):
        try:
            parse_source(line)
        except (ValueError, RecursionError, MemoryError):
            return n
        except SyntaxError:  # (a statement over several lines: not this one's fault alone)
            continue
    return max(range(len(lines)), key=lambda i: len(lines[i])) + 1 if lines else 1


def looks_like_dda(text: str) -> bool:
    """Whether ``text`` reads as a DDA program (assignments of element calls)."""
    try:
        tree = parse_source(text)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return False
    return bool(tree.body) and all(
        isinstance(s, ast.Assign) and isinstance(s.value, ast.Call) and isinstance(s.value.func, ast.Name) for s in tree.body
    )


def load_dda(path, profile: str | None = None) -> Board:
    """Read a DDA program file into a board."""
    return read_dda(read_text(path, "DDA program"), str(path), profile=profile)


def read_dda(text: str, path: str = "<dda>", profile: str | None = None) -> Board:
    """The board of the DDA program ``text``; ``path`` is used for messages."""
    program = _parse(text, path)
    return _Lowering(program, profile).board()


def _parse(text: str, path: str) -> _Program:
    lines = text.splitlines()
    if len(lines) > g.MAX_STATEMENTS * 4:
        raise ParseError(f"more than {g.MAX_STATEMENTS * 4} lines", Location(path, g.MAX_STATEMENTS * 4 + 1))
    try:
        tree = parse_source(text, filename=path)
    except SyntaxError as err:
        raise _syntax_error(err, lines, path) from None
    except (ValueError, RecursionError, MemoryError):
        raise ParseError("cannot read DDA: nested too deeply or not text", Location(path, _line_too_deep(lines))) from None
    notes, headers = _comments(text, path)
    if len(tree.body) > g.MAX_STATEMENTS:
        raise ParseError(f"more than {g.MAX_STATEMENTS} statements", Location(path, tree.body[g.MAX_STATEMENTS].lineno))
    assigns: list[_Assign] = []
    seen: dict[str, _Assign] = {}

    def where(node) -> Location:
        line = lines[node.lineno - 1] if 0 < node.lineno <= len(lines) else ""
        col = len(line.encode()[: node.col_offset].decode(errors="ignore")) + 1
        return Location(path, node.lineno, col)

    def term(node, depth=0) -> _Term:
        if depth > _MAX_DEPTH:
            raise ParseError(f"element calls nested more than {_MAX_DEPTH} deep", where(node))
        if isinstance(node, ast.Constant):
            return _Term("num", where(node), _number(node.value, where(node)))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)) and isinstance(node.operand, ast.Constant):
            v = _number(node.operand.value, where(node))
            return _Term("num", where(node), -v if isinstance(node.op, ast.USub) else v)
        if isinstance(node, ast.Name):
            return _Term("name", where(node), name=node.id)
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name):
                raise ParseError("expected an element name before `(`, e.g. sum(a, b)", where(node))
            if node.keywords:
                raise ParseError(f"{node.func.id}(): DDA arguments are positional, found `{node.keywords[0].arg}=`", where(node.keywords[0].value))
            args = []
            for a in node.args:
                if isinstance(a, ast.Starred):
                    raise ParseError("starred arguments are not DDA", where(a))
                args.append(term(a, depth + 1))
            return _Term("call", where(node), name=node.func.id, args=tuple(args))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            raise ParseError("a minus sign before a variable or element is not DDA: write neg(...)", where(node))
        raise ParseError("expected a number, a variable or an element call such as mult(a, b)", where(node))

    for index, st in enumerate(tree.body):
        if not isinstance(st, ast.Assign) or len(st.targets) != 1 or not isinstance(st.targets[0], ast.Name):
            raise ParseError("expected an assignment `name = element(arguments)`", where(st))
        target = st.targets[0]
        if not isinstance(st.value, ast.Call):
            raise ParseError(f"{target.id} = ...: the value must be an element call, e.g. {target.id} = neg(x)", where(st.value))
        name = target.id
        if name in seen:
            raise ParseError(f"{name} is defined twice (first at line {seen[name].loc.line})", where(target))
        _check_name(name, where(target))
        try:
            t = term(st.value)
        except RecursionError:
            raise ParseError(f"element calls nested more than {_MAX_DEPTH} deep", where(st)) from None
        note = next((notes[n] for n in range(st.lineno, (st.end_lineno or st.lineno) + 1) if n in notes), None)
        a = _Assign(name, t, where(target), index, note)
        seen[name] = a
        assigns.append(a)
    if not assigns:
        raise ParseError("empty DDA program: no assignments", Location(path, max(1, len(lines))))
    return _Program(path, assigns, headers)


def _number(value, loc: Location) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParseError(f"{value!r} is not a number", loc)
    try:
        v = float(value)
    except OverflowError:  # an integer literal beyond floating point
        v = math.inf
    if not math.isfinite(v):
        shown = repr(value) if len(repr(value)) <= 40 else f"{repr(value)[:24]}... ({len(repr(value))} digits)"
        raise ParseError(f"{shown} is not a finite number", loc)
    return v


def _check_name(name: str, loc: Location) -> None:
    if not g.NAME_RE.match(name):
        raise ParseError(
            f"variable {name!r}: analogsim nets and channels are named with an ASCII letter, then letters, "
            "digits or _ (64 at most); rename it",
            loc,
        )


def _comments(text: str, path: str):
    """Annotations: per line, the trailing ``# analogsim: DESIGNATOR NET ...`` of a
    statement; and the whole-line ``# analogsim: <board statement>`` headers."""
    notes: dict[int, tuple] = {}
    headers: list[Statement] = []
    lines = text.splitlines()
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError, IndentationError):  # pragma: no cover - ast.parse read it
        return notes, headers
    for tok in tokens:
        if tok.type != tokenize.COMMENT or not tok.string.startswith(MARK + " "):
            continue
        row, col = tok.start
        body = tok.string[len(MARK) :].strip()
        loc = Location(path, row, col + 1)
        whole_line = not lines[row - 1][:col].strip()
        if whole_line:
            head = body.split(None, 1)[0] if body else ""
            if head not in _HEADER_KEYWORDS:
                raise ParseError(f"annotation `{head}`: expected one of {', '.join(_HEADER_KEYWORDS)}", loc)
            headers.append(Statement(body, loc))
            continue
        left, _, comment = body.partition(" # ")
        words = left.split()
        if len(words) < 2:
            raise ParseError(f"annotation {body!r}: expected `{MARK} DESIGNATOR NET [KEY=VALUE]… [# comment]`", loc)
        settings = []
        for w in words[2:]:
            key, sep, value = w.partition("=")
            if not sep:
                raise ParseError(f"annotation setting {w!r}: expected KEY=VALUE", loc)
            settings.append((key, value))
        notes[row] = (words[0], words[1], settings, comment.strip())
    return notes, headers


class _Lowering:
    """DDA statements -> elements on a :class:`CircuitBuilder`."""

    def __init__(self, program: _Program, profile: str | None):
        self.p = program
        self.path = program.path
        self.profile = profile
        self.defs = {a.name: a for a in program.assigns}
        self.exported = bool(program.headers)
        self.b = CircuitBuilder(self.path)
        self._values: dict[str, float] = {}
        self.cur: _Assign | None = None
        self.anon = 0
        self._check_elements()
        self.dt1 = self._first_dt()
        self._plan_buses()
        for a in program.assigns:
            if a.note:
                self.b.renames[a.name] = a.note[1]

    # -- what the program uses -------------------------------------------------------------
    def _calls(self, t: _Term):
        if t.kind == "call":
            yield t
            for a in t.args:
                yield from self._calls(a)

    def _check_elements(self) -> None:
        lacking: dict[str, list[int]] = {}
        first = None
        for a in self.p.assigns:
            for c in self._calls(a.term):
                if c.name in SUPPORTED:
                    continue
                lacking.setdefault(c.name, []).append(c.loc.line)
                first = first or c.loc
        if lacking:
            named = "; ".join(
                f"{head} (line{'s' if len(ls) > 1 else ''} {', '.join(map(str, ls))})" for head, ls in lacking.items()
            )
            known = [h for h in lacking if h not in UNSUPPORTED]
            what = "elements the emulated machines lack" if not known else "elements the emulated machines lack or DDA does not define"
            raise ParseError(
                f"DDA {what}: {named}; the machines offer {', '.join(SUPPORTED)} (div by a constant)", first
            )

    def _first_dt(self) -> float:
        for a in self.p.assigns:
            for c in self._calls(a.term):
                if c.name == "int":
                    return self._dt(c)
        return 1.0

    def _dt(self, c: _Term) -> float:
        if len(c.args) < 3:
            raise ParseError(f"int() needs at least int(input, dt, ic), found {len(c.args)} argument(s)", c.loc)
        dt = self._const(c.args[-2], "the dt of int()")
        if dt <= 0:
            raise ParseError(f"the dt of int() is {dt:g}: expected a positive time step", c.args[-2].loc)
        return dt

    def _plan_buses(self) -> None:
        steps = {c.args[-2].name for a in self.p.assigns for c in self._calls(a.term)
                 if c.name == "int" and len(c.args) >= 3 and c.args[-2].kind == "name"}  # fmt: skip
        for a in self.p.assigns:
            if self._is_const_assign(a) and a.name not in steps:  # a dt = const(1) is a step, not a bus
                v = self._value(a.name, a.loc)
                if abs(v) == 1 and int(v) not in self.b.bus_names:
                    self.b.bus_names[int(v)] = a.name
                    self.b.bus_owner[int(v)] = (a.index,)

    # -- constants ----------------------------------------------------------------------------
    def _is_const_assign(self, a: _Assign) -> bool:
        return a.term.kind == "call" and a.term.name == "const"

    def _is_const(self, t: _Term) -> bool:
        if t.kind == "num":
            return True
        if t.kind == "name":
            a = self.defs.get(t.name)
            return a is not None and self._is_const_assign(a)
        return t.name == "const" or (t.name == "neg" and len(t.args) == 1 and self._is_const(t.args[0]))

    def _const(self, t: _Term, what: str) -> float:
        if not self._is_const(t):
            raise ParseError(f"{what} must be a constant (a number or a const() variable)", t.loc)
        return self._eval(t, set())

    def _eval(self, t: _Term, seen: set) -> float:
        if t.kind == "num":
            return t.value
        if t.kind == "name":
            return self._value(t.name, t.loc, seen)
        if len(t.args) != 1:
            raise ParseError(f"{t.name}() takes one argument, found {len(t.args)}", t.loc)
        v = self._eval(t.args[0], seen) if self._is_const(t.args[0]) else None
        if v is None:
            raise ParseError(f"{t.name}() of a signal in a constant: const() takes a number", t.args[0].loc)
        return -v if t.name == "neg" else v

    def _value(self, name: str, loc: Location, seen: set | None = None) -> float:
        if name in self._values:
            return self._values[name]
        seen = set() if seen is None else seen
        if name in seen:
            raise ParseError(f"constant {name} is defined in terms of itself", loc)
        seen.add(name)
        a = self.defs[name]
        if len(a.term.args) != 1:
            raise ParseError(f"const() takes one argument, found {len(a.term.args)}", a.term.loc)
        arg = a.term.args[0]
        if not self._is_const(arg):
            raise ParseError("const() takes a number (or a constant), not a signal", arg.loc)
        self._values[name] = v = self._eval(arg, seen)
        return v

    def _ref(self, name: str) -> str:
        """The reference element of a ±1 constant variable (the bus if it is the first)."""
        a = self.defs[name]
        v = self._value(name, a.loc)
        if name in self.b.driven:
            return name
        comment = a.note[3] if a.note else ""
        if self.b.bus_names.get(int(v)) == name:
            self.b.bus(int(v), a.loc)
            el = self.b.driven[name]
            el.designator, el.comment = self._designator(a), comment
            return name
        self.b.add("ref", name, (), [("value", "+1" if v > 0 else "-1")], comment, a.loc, (a.index,), self._designator(a))
        return name

    def _unit_ref(self, t: _Term) -> str | None:
        if t.kind == "name" and self._is_const(t) and abs(self._value(t.name, t.loc)) == 1:
            return t.name
        return None

    # -- lowering -------------------------------------------------------------------------------
    def _owner(self) -> tuple:
        return (self.cur.index,)

    def _fresh(self) -> str:
        self.anon += 1
        return f"{self.cur.name}.{self.anon}"

    def _designator(self, a: _Assign) -> str | None:
        if a.note and g.DESIGNATOR_RE.match(a.note[0]):
            return a.note[0]
        return None

    def _add(self, kind, out, inputs=(), settings=(), t: _Term | None = None) -> str:
        named = self.cur is not None and out == self.cur.name
        designator = self._designator(self.cur) if named else None
        comment = self.cur.note[3] if named and self.cur.note else ""
        return self.b.add(kind, out, inputs, settings, comment, t.loc if t else self.cur.loc, self._owner(), designator)

    def _signal(self, t: _Term) -> str:
        if t.name not in self.defs:
            raise ParseError(f"{t.name} is used but never defined", t.loc)
        return t.name

    def net(self, t: _Term, name: str | None = None) -> str:
        """The net carrying the value of term ``t`` (a new element named ``name``, if given)."""
        if t.kind == "name" and not self._is_const(t):
            return self._signal(t)
        if self._is_const(t) and (t.kind != "call" or t.name == "const"):
            ref = self._unit_ref(t)
            if ref and name is None:
                return self._ref(ref)
            return self.b.constant(self._eval(t, set()), name or self._fresh(), t.loc, self._owner())
        out = name or self._fresh()
        head, args = t.name, t.args
        if head == "int":
            self._dt(t)
            rate = self._dt(t) / self.dt1
            ic = self._const(args[-1], "the initial condition of int()")
            inputs = [i for a in args[:-2] for i in self.inputs(a, rate)]
            return self._add("int", out, inputs, [("ic", format_number(ic))], t)
        if head == "sum":
            if not args:
                raise ParseError("sum() needs at least one input", t.loc)
            inputs = [i for a in args for i in self.inputs(a, 1.0)]
            if not inputs:
                return self.b.constant(0.0, out, t.loc, self._owner())
            return self._add("sum", out, inputs, (), t)
        if head == "neg":
            if len(args) != 1:
                raise ParseError(f"neg() takes one argument, found {len(args)}", t.loc)
            if name is None and args[0].kind == "name" and not self._is_const(args[0]):
                return self.b.negated(self._signal(args[0]), t.loc, self._owner())  # one `-x` for every reader
            return self._add("inv", out, [(self.net(args[0]), 1.0)], (), t)
        if head == "const":  # pragma: no cover - handled above
            raise AssertionError
        if head in _RESOLVED:
            return self._resolver(t, out)
        if head == "sqrt" or self._divides(t):
            return self._implicit(t, out)
        k, signals = self._factors(t)
        if not signals:
            return self._constant_product(t, out)
        wound = [s for s in signals if s.kind == "call" and s.name in _RESOLVED]
        if head == "mult" and k == 1 and len(signals) == 2 and wound:  # a resolver's rotor excited by the other
            return self._resolver(wound[0], out, next(s for s in signals if s is not wound[0]))
        if len(signals) == 1:
            return self._scaled(k, signals[0], out, t)
        product = out if k == 1 else self._fresh()
        m = self.net(signals[0])
        for i, s in enumerate(signals[1:], start=1):
            target = product if i == len(signals) - 1 else self._fresh()
            m = self._add("mul", target, [(m, 1.0), (self.net(s), 1.0)], (), t)
        return m if k == 1 else self._scaled_net(k, m, out, t)

    def _divides(self, t: _Term) -> bool:
        """Whether ``t`` is a division by a signal (a high-gain amplifier's)."""
        return t.kind == "call" and t.name == "div" and len(t.args) == 2 and not self._is_const(t.args[1])

    def _implicit(self, t: _Term, out: str) -> str:
        """``div(a, b)`` by a signal or ``sqrt(a)``: a high-gain amplifier ``z`` summing ``-a`` and its
        feedback ``z·b`` (``b`` on the multiplier's servo) or ``z·z``, so that it rests at a/b or √a.
        An annotation ``via=p`` names the program's own statement of that product."""
        if t.name == "sqrt" and len(t.args) != 1:
            raise ParseError(f"sqrt() takes one argument, found {len(t.args)}", t.loc)
        factor = t.args[1] if t.name == "div" else _Term("name", t.loc, name=out)
        via = dict(self.cur.note[2]).get("via") if self.cur.note and out == self.cur.name else None
        if via and self._is_product(via, factor, out):
            feedback = self._signal(_Term("name", t.loc, name=via))
        else:
            feedback = self._add("mul", self._fresh(), [(self.net(factor), 1.0), (out, 1.0)], (), t)
        return self._add("hg", out, [*self.inputs(t.args[0], -1.0), (feedback, 1.0)], (), t)

    def _is_product(self, name: str, factor: _Term, out: str) -> bool:
        """Whether the statement ``name`` is ``mult(factor, out)`` (the named factor and the output)."""
        a = self.defs.get(name)
        if a is None or a.term.kind != "call" or a.term.name != "mult" or len(a.term.args) != 2:
            return False
        x, y = a.term.args
        return x.kind == y.kind == "name" and factor.kind == "name" and (x.name, y.name) == (factor.name, out)

    def _resolver(self, t: _Term, out: str, rotor: _Term | None = None) -> str:
        """``sin(a)``/``cos(a)`` (times ``rotor``): a resolver whose range is the constant factor of ``a``."""
        if len(t.args) != 1:
            raise ParseError(f"{t.name}() takes one argument, found {len(t.args)}", t.loc)
        (angle,) = t.args
        k, signals = self._factors(angle) if angle.kind == "call" and angle.name in ("mult", "div") else (1.0, [angle])
        if len(signals) != 1 or not k > 0:  # the angle as a net of its own, one radian per machine unit
            k, signals = 1.0, [angle]
        inputs = [(self.net(signals[0]), 1.0)] + ([(self.net(rotor), 1.0)] if rotor is not None else [])
        return self._add("res", out, inputs, [("fn", t.name), ("range", format_number(k))], t)

    def _factors(self, t: _Term) -> tuple[float, list[_Term]]:
        """mult()/div(): the product of the constant factors, and the signal factors."""
        if t.name == "div":
            if len(t.args) != 2:
                raise ParseError(f"div() takes two arguments, found {len(t.args)}", t.loc)
            num, den = t.args
            if not self._is_const(den):
                raise ParseError(
                    "div() by a signal needs a divider, which the emulated machines lack (div by a constant is a coefficient)",
                    den.loc,
                )
            d = self._eval(den, set())
            if d == 0:
                raise ParseError("div() by 0", den.loc)
            if self._is_const(num):
                return self._eval(num, set()) / d, []
            return 1.0 / d, [num]
        if len(t.args) < 2:
            raise ParseError(f"mult() takes two or more factors, found {len(t.args)}", t.loc)
        k, signals = 1.0, []
        for a in t.args:
            if self._is_const(a):
                k *= self._eval(a, set())
            else:
                signals.append(a)
        return k, signals

    def _constant_product(self, t: _Term, out: str) -> str:
        # a pot on a reference (mult(0.5, one) with one = const(1)), or a constant from the buses
        units = [a for a in t.args if self._unit_ref(a)] if t.name == "mult" else []
        if units:
            rest = [a for a in t.args if a is not units[0]]
            k = math.prod(self._eval(a, set()) for a in rest)
            if 0 <= k <= 1:
                return self._add("pot", out, [(self._ref(units[0].name), 1.0)], [("k", format_number(k))], t)
        k, _ = self._factors(t)
        return self.b.constant(k, out, t.loc, self._owner())

    def _scaled(self, k: float, s: _Term, out: str, t: _Term) -> str:
        """A net carrying ``k·s``: a pot for 0 ≤ k ≤ 1, else a summer (its input gain |k|)."""
        if 0 <= k <= 1:
            return self._add("pot", out, [(self.net(s), 1.0)], [("k", format_number(k))], t)
        return self._add("sum", out, self.inputs(s, -k), (), t)

    def _scaled_net(self, k: float, net: str, out: str, t: _Term) -> str:
        if 0 <= k <= 1:
            return self._add("pot", out, [(net, 1.0)], [("k", format_number(k))], t)
        return self._add("sum", out, self.b.inputs([(net, 1.0)], -k, t.loc, self._owner()), (), t)

    def inputs(self, t: _Term, coef: float) -> list[tuple[str, float]]:
        """Amplifier inputs (net, gain > 0) whose weighted sum is ``coef·t``.

        Constant factors become input gains, ``neg`` and a summer seen with a negative
        coefficient give up their sign change, constants come from the reference buses.
        """
        if coef == 0:
            return []
        loc, owner = t.loc, self._owner()
        if self._is_const(t) and (t.kind != "call" or t.name == "const"):
            ref = self._unit_ref(t)
            if ref:
                return self.b.inputs([(self._ref(ref), 1.0)], coef, loc, owner)
            total = coef * self._eval(t, set())
            return [] if total == 0 else [(self.b.bus(1 if total > 0 else -1, loc), abs(total))]
        if t.kind == "name":
            return self.b.inputs([(self._signal(t), 1.0)], coef, loc, owner)
        if t.name == "neg" and len(t.args) == 1:
            return self.inputs(t.args[0], -coef)
        if t.name == "sum" and coef < 0 and t.args:
            return [i for a in t.args for i in self.inputs(a, -coef)]
        if t.name in ("mult", "div") and not self._divides(t):
            k, signals = self._factors(t)
            if len(signals) == 1:
                return self.inputs(signals[0], coef * k)
            if not signals:
                units = [a for a in t.args if self._unit_ref(a)] if t.name == "mult" else []
                if units:
                    rest = [a for a in t.args if a is not units[0]]
                    k = math.prod(self._eval(a, set()) for a in rest)
                    return self.b.inputs([(self._ref(units[0].name), 1.0)], coef * k, loc, owner)
                total = coef * k
                return [] if total == 0 else [(self.b.bus(1 if total > 0 else -1, loc), abs(total))]
            product = _Term("call", t.loc, name="mult", args=tuple(signals))
            return self.b.inputs([(self.net(product), 1.0)], coef * k, loc, owner)
        return self.b.inputs([(self.net(t), 1.0)], coef, loc, owner)

    # -- the board --------------------------------------------------------------------------------
    def board(self) -> Board:
        signals = []
        for a in self.p.assigns:
            self.cur, self.anon = a, 0
            if self._is_const_assign(a):
                if a.note and abs(self._value(a.name, a.loc)) == 1:  # an exported reference: placed even if unread
                    self._ref(a.name)
                continue
            self.net(a.term, a.name)
            signals.append(a)
        self.cur = None
        params, env = self._params()
        if self.exported:
            self._apply_settings(env)
        headers = self._headers()
        channels = [h for h in self.p.headers if h.text.split()[0] == "channel"]
        if not self.exported:
            channels = [Statement(f"channel {a.name} {a.name}", a.loc) for a in signals]
        name = Path(self.path).name
        preamble = [f"Imported from {name} (traditional DDA): the time unit is the program's t", ""]
        if self.dt1 != 1.0 or not self.exported:
            preamble[0] += f" (dt = {self.dt1:g} is its step)"
        return self.b.board(headers, params, channels, preamble, self.profile)

    def _headers(self) -> list[Statement]:
        given = {h.text.split()[0]: h for h in self.p.headers if h.text.split()[0] not in ("param", "channel")}
        here = Location(self.path)
        name = Path(self.path).name
        out = [given.get("title") or Statement(f"title DDA program {name}", here)]
        if self.profile:
            out.append(Statement(f"profile {self.profile}", here))
        else:
            out.append(given.get("profile") or Statement("profile ideal", here))
        if "operate" in given:
            out.append(given["operate"])
        out.append(given.get("time") or Statement("time t per_second=1 start=0", here))
        if "problem" in given:
            out.append(given["problem"])
        return out

    def _params(self):
        params = [h for h in self.p.headers if h.text.split()[0] == "param"]
        env: dict[str, float] = {}
        for st in params:
            words, _ = split_words(st.text)
            if len(words) < 4 or words[2].text != "=":
                raise ParseError("expected `param NAME = FORMULA`", st.location)
            formula = st.text.split("=", 1)[1].split("#", 1)[0].strip()
            try:
                env[words[1].text] = parse_expr(formula, st.location).value(env)
            except ExpressionError as err:
                raise ParseError(err.message, st.location) from None
        return params, env

    def _apply_settings(self, env: dict[str, float]) -> None:
        """Annotated settings (formulas, as written) where they evaluate to the number in
        the code; the number where they do not (the code was edited); a setting the
        annotation leaves out where the code gives its default."""
        for el in self.b.elements:
            a = self.defs.get(el.output)
            if a is None or not a.note or el.output != a.name:
                continue
            given = dict(a.note[2])
            settings = []
            for key, text in el.settings:
                spec = ELEMENTS[el.kind].param_spec(key)
                want = given.get(key)
                if spec.kind == "name":  # a word (a resolver's fn=), as the code has it
                    if want is not None or text != spec.default:
                        settings.append((key, text))
                    continue
                number = float(parse_expr(text).value())
                if want is not None and _same(want, number, env):
                    settings.append((key, want))
                elif want is None and spec.default is not None and _same(spec.default, number, env):
                    continue
                else:
                    settings.append((key, text))
            el.settings = settings


def _same(text: str, number: float, env: dict[str, float]) -> bool:
    try:
        value = parse_expr(text).value(env)
    except AnalogsimError:
        return False
    return math.isclose(value, number, rel_tol=1e-12, abs_tol=1e-15)


# -- writing -------------------------------------------------------------------------------------
_RESERVED = set(SUPPORTED) | set(UNSUPPORTED) | {"dt"}


def write_dda(board: Board, dt: float = 1e-3) -> str:
    """``board`` as a traditional DDA program (time in machine seconds, ``dt`` the step).

    Raises :class:`ParseError` naming every element DDA cannot express (function
    generators, integrators whose IC comes from a net, ...), and
    :class:`DiagnosticsError` for a board with check errors.
    """
    if not (dt > 0 and math.isfinite(dt)):
        raise AnalogsimError(f"--dt {dt!r}: expected a positive time step")
    diags = check_board(board)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    drivers = board.drivers()
    resolver = SettingResolver(board, resolve_params(board), set(drivers))
    implicit = _implicit_feedback(board)
    lacking = [f"{el.designator} ({el.kind})" for el in board.elements if el.kind not in _EXPORTABLE]
    lacking += [f"{el.designator} (hg: its feedback is not one multiplier z·b or z·z that only it reads)"
                for el in board.elements if el.kind == "hg" and el.designator not in implicit]  # fmt: skip
    lacking += [f"{el.designator} (IC from net {resolver.net_or_number(el, 'ic')[0]!r})" for el in board.elements
                if el.kind == "int" and resolver.net_or_number(el, "ic")[0] is not None]  # fmt: skip
    lacking += [f"table {tb.name}" for tb in board.tables]
    if lacking:
        raise ParseError(
            f"not expressible in DDA: {', '.join(lacking)}; DDA has int, sum, neg, mult, const, div, sqrt, sin and cos only",
            Location(board.path),
        )
    ident = _identifiers(board)
    lines = [
        f"# Traditional DDA program written by analogsim from {Path(board.path).name if board.path else 'a board'}",
        "# The program's time t is machine seconds; dt is the step of a DDA simulator.",
        f"# Lines `{MARK} ...` carry the board's own names and formulas for `analogsim import`.",
        "#",
    ]
    lines += [f"{MARK} {text}" for text in _board_headers(board)]
    lines += [f"{MARK} {_param_line(p)}" for p in board.params]
    lines += ["", f"dt = const({format_number(dt)})", ""]
    for el in board.elements:
        lines.append(_statement(el, ident, resolver, implicit.get(el.designator)))
    if board.channels:
        lines.append("")
        lines += [f"{MARK} {_channel_line(ch)}" for ch in board.channels]
    return "\n".join(lines) + "\n"


def _identifiers(board: Board) -> dict[str, str]:
    used: set[str] = set()
    out: dict[str, str] = {}
    for net in board.nets():
        s = net
        s = re.sub(r"^-", "neg_", s)
        s = re.sub(r"^\+", "pos_", s)
        s = s.replace("'", "_d").replace(".", "_").replace("-", "_m_").replace("+", "_p_")
        if not s[:1].isalpha():
            s = "n_" + s
        if keyword.iskeyword(s) or s in _RESERVED:
            s += "_"
        base, n = s, 1
        while s in used:
            n += 1
            s = f"{base}_{n}"
        used.add(s)
        out[net] = s
    return out


def _implicit_feedback(board: Board) -> dict:
    """The high-gain amplifiers DDA spells ``div(a, b)`` or ``sqrt(a)``: designator -> (the input
    of its feedback, the divisor's net or None for a square root).  The feedback is a
    multiplier of the amplifier's output by a net (or by itself) on a gain-1 input, read by
    nothing else; its other inputs sum to ``-a``."""
    readers: dict[str, int] = {}
    for el in board.elements:
        for inp in el.inputs:
            readers[inp.net] = readers.get(inp.net, 0) + 1
    for ch in board.channels:
        readers[ch.net] = readers.get(ch.net, 0) + 1
    drivers = board.drivers()
    out = {}
    for el in board.elements:
        if el.kind != "hg" or len(el.inputs) < 2:
            continue
        for inp in el.inputs:
            d = drivers.get(inp.net)
            ports = [i.net for i in d.inputs] if d is not None and d.kind == "mul" else []
            if inp.gain != 1.0 or readers.get(inp.net) != 1 or el.output not in ports[1:]:
                continue
            out[el.designator] = (inp, None if ports[0] == el.output else ports[0])
            break
    return out


def _statement(el, ident: dict[str, str], resolver: SettingResolver, feedback=None) -> str:
    def arg(inp) -> str:
        return ident[inp.net] if inp.gain == 1.0 else f"mult({format_number(inp.gain)}, {ident[inp.net]})"

    if el.kind == "int":
        ic = resolver.net_or_number(el, "ic")[1]
        args = [arg(i) for i in el.inputs] or ["0"]
        code = f"int({', '.join(args)}, dt, {format_number(ic)})"
    elif el.kind == "sum":
        code = f"sum({', '.join(arg(i) for i in el.inputs)})"
    elif el.kind == "inv":
        code = f"neg({ident[el.inputs[0].net]})"
    elif el.kind == "pot":
        code = f"mult({format_number(resolver.number(el, 'k'))}, {ident[el.inputs[0].net]})"
    elif el.kind == "mul":
        code = f"mult({ident[el.inputs[0].net]}, {ident[el.inputs[1].net]})"
    elif el.kind == "res":
        angle, k = ident[el.inputs[0].net], resolver.number(el, "range")
        code = f"{el.param('fn', 'sin')}({angle if k == 1 else f'mult({format_number(k)}, {angle})'})"
        code = f"mult({ident[el.inputs[1].net]}, {code})" if len(el.inputs) > 1 else code
    elif el.kind == "hg":  # (a division or a square root: _implicit_feedback)
        via, divisor = feedback
        summed = f"sum({', '.join(arg(i) for i in el.inputs if i is not via)})"
        code = f"div({summed}, {ident[divisor]})" if divisor is not None else f"sqrt({summed})"
    else:  # ref
        code = f"const({format_number(resolver.number(el, 'value'))})"
    extra = [f"via={ident[feedback[0].net]}"] if feedback is not None else []
    note = " ".join([el.designator, el.output, *(f"{k}={v}" for k, v in el.params), *extra])
    if el.comment:
        note += f" # {el.comment}"
    return f"{ident[el.output] + ' = ' + code:<40} {MARK} {note}"


def _board_headers(board: Board) -> list[str]:
    out = []
    if board.title:
        out.append(f"title {board.title}")
    out.append(f"profile {board.profile}")
    if board.operate is not None:
        out.append(f"operate {board.operate.text}")
    tb = board.time
    out.append(f"time {tb.unit} per_second={format_number(tb.per_second)} start={format_number(tb.start)}")
    if board.problem:
        out.append(f"problem {board.problem}")
    return out


def _param_line(p) -> str:
    line = f"param {p.name} = {p.expr.text}"
    return f"{line}  # {p.comment}" if p.comment else line


def _channel_line(ch) -> str:
    words = ["channel", ch.name, ch.net]
    if ch.scale != 1.0:
        words.append(f"scale={format_number(ch.scale)}")
    if ch.unit:
        words.append(f"unit={ch.unit}")
    if ch.var:
        words.append(f"var={ch.var}")
    line = " ".join(words)
    return f"{line}  # {ch.comment}" if ch.comment else line

