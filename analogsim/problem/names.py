"""Names in problem files, and how derivatives and calls are spelled inside expressions.

A problem file writes derivatives with primes (``x'``, ``x''``) and coefficient
tables as calls of the independent variable (``a0(h)``).  Neither is an
expression the safe parser accepts, so before parsing they are rewritten into
plain names:

=============  ==============  =====================================
written        inside ``Expr``  meaning
=============  ==============  =====================================
``x``          ``x``            the variable itself (derivative 0)
``x'``         ``x__d1``        first derivative
``x''``        ``x__d2``        second derivative, and so on
``a0(h)``      ``a0__call``     value of table or function ``a0`` at h
=============  ==============  =====================================

The double underscore is the reserved marker: user names may not contain
``__``, so a rewritten name can never collide with a declared one, and
:func:`split_name` can always tell them apart.
"""

from __future__ import annotations

import keyword
import re

from ..errors import Location, ParseError
from ..expr import CONSTANTS, FUNCTIONS

__all__ = [
    "NAME_RE",
    "MAX_NAME_LENGTH",
    "MAX_ORDER",
    "check_name",
    "derivative_name",
    "call_name",
    "split_name",
    "prime_name",
    "display_name",
    "demangle_text",
]

#: A declared name: ASCII letter, then letters, digits and underscores.
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
MAX_NAME_LENGTH = 64
#: Highest derivative order a problem may use (a REAC problem rarely passed 4).
MAX_ORDER = 20

_DERIVATIVE_RE = re.compile(r"(?P<base>[A-Za-z][A-Za-z0-9_]*)__d(?P<order>[0-9]+)\Z")
_CALL_RE = re.compile(r"(?P<base>[A-Za-z][A-Za-z0-9_]*)__call\Z")
# for turning rewritten names in messages back into what the user wrote
_MANGLED_IN_TEXT = re.compile(r"\b([A-Za-z][A-Za-z0-9_]*?)__(?:d([0-9]+)|(call))\b")


def check_name(name: str, what: str, location: Location | None = None) -> None:
    """Refuse ``name`` unless it may be declared (as a param, var, table ...).

    Raises
    ------
    ParseError
        naming the rule the name breaks.
    """
    if not NAME_RE.match(name):
        raise ParseError(
            f"bad {what} name {name!r}: expected an ASCII letter followed by letters, digits or _",
            location,
        )
    if len(name) > MAX_NAME_LENGTH:
        raise ParseError(f"{what} name {name[:20]!r}... is longer than {MAX_NAME_LENGTH} characters", location)
    if "__" in name:
        raise ParseError(
            f"{what} name {name!r} contains '__', which is reserved for derivatives and calls "
            "(write x' for a derivative, not x__d1)",
            location,
        )
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        raise ParseError(f"{what} name {name!r} is a reserved word; choose another name", location)
    if name in FUNCTIONS:
        raise ParseError(f"{what} name {name!r} is a built-in function; choose another name", location)
    if name in CONSTANTS:
        raise ParseError(f"{what} name {name!r} is a built-in constant; choose another name", location)


def derivative_name(var: str, order: int) -> str:
    """Name of derivative ``order`` of ``var`` inside an expression (``x``, ``x__d1`` ...)."""
    return var if order == 0 else f"{var}__d{order}"


def call_name(function: str) -> str:
    """Name that stands for the value of table or function ``function`` at the independent variable."""
    return f"{function}__call"


def split_name(name: str) -> tuple[str, str, int]:
    """Classify a name found in an equation's ``Expr``.

    Returns
    -------
    (kind, base, order)
        ``("derivative", "x", 2)`` for ``x__d2``, ``("call", "a0", 0)`` for
        ``a0__call``, ``("name", "x", 0)`` for a plain name (a variable, param,
        constant or the independent variable).
    """
    m = _DERIVATIVE_RE.match(name)
    if m:
        return "derivative", m["base"], int(m["order"])
    m = _CALL_RE.match(name)
    if m:
        return "call", m["base"], 0
    return "name", name, 0


def prime_name(var: str, order: int) -> str:
    """How a derivative is written in files and traces: ``x``, ``x'``, ``x''``."""
    return var + "'" * order


def display_name(name: str, independent: str = "t") -> str:
    """A rewritten name as the user wrote it (``x__d2`` → ``x''``, ``a0__call`` → ``a0(t)``)."""
    kind, base, order = split_name(name)
    if kind == "derivative":
        return prime_name(base, order)
    if kind == "call":
        return f"{base}({independent})"
    return name


def demangle_text(text: str, independent: str | None = None) -> str:
    """Every rewritten name inside ``text`` (a message) turned back into what the user wrote."""

    def back(m: re.Match) -> str:
        if m.group(3):
            return f"{m.group(1)}({independent or '...'})"
        return prime_name(m.group(1), int(m.group(2)))

    return _MANGLED_IN_TEXT.sub(back, text)
