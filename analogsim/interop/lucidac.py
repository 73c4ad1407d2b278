"""The LUCIDAC hybrid computer's circuit configuration (JSON), read into a board.

The configuration is the one anabrid's lucipy writes (``lucipy/circuits.py``,
``Circuit.generate``; pybrid-computing sends the same): a carrier object whose
cluster ``"/0"`` holds

- ``"/U"``  ``outputs``: for each of 32 lanes the math-block output (0..15) it carries
  (or null); ``constant``: the constant giver (true or 1 for +1, or a number such as 0.1),
- ``"/C"``  ``elements``: each lane's coefficient, within ±1,
- ``"/I"``  ``outputs``: for each of 16 math-block inputs the lanes summed into it;
  ``upscaling``: lanes whose coefficient is multiplied by 10,
- ``"/M0"`` ``elements``: the 8 integrators' ``k`` (time factor, 10000 or 100) and ``ic``,
- ``"/M1"`` the multiplier block (nothing to configure).

Math-block outputs 0-7 are the integrators I0-I7, 8-11 the multipliers M0-M3,
12-15 the identity elements (they repeat the inputs of M0.a, M0.b, M1.a, M1.b);
inputs 0-7 are the integrators', 8-15 the multipliers' (M0.a, M0.b, M1.a, ...).

Semantics, as lucipy's own :class:`Simulation` has them for this (REV1)
hardware: a lane carries ``c·v`` with ``c = elements[lane]·(10 if upscaling)``;
each input sums its lanes; an integrator *negates*, ``dI/dt = -(k/10000)·Σ``,
and starts at ``-ic``; a multiplier does not, ``M = a·b``.  Time is lucipy's
simulation time, in which an integrator with k = 10000 has unit rate.  With the
constant giver on, lanes 0-15 reading output 15 and lanes 16-31 reading output
14 carry the constant instead.

The board's channels are ``I0``...``I7`` and ``M0``...``M3`` (those the circuit uses);
its integrators are A0-A7 and its multipliers M0-M3, as on the machine.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import Location, ParseError
from ..io.files import read_text
from ..netlist.ir import Board
from ..netlist.writer import format_number
from .build import CircuitBuilder, Statement

__all__ = ["read_lucidac", "load_lucidac", "looks_like_lucidac", "LANES", "INTEGRATORS", "MULTIPLIERS"]

LANES = 32
INTEGRATORS = 8
MULTIPLIERS = 4
K_UNIT = 10_000  # the k of an integrator with unit rate in lucipy's simulation time
_CARRIER_KEYS = {"/0", "adc_channels", "acl_select"}
_CLUSTER_KEYS = {"/U", "/C", "/I", "/M0", "/M1"}


def looks_like_lucidac(text: str) -> bool:
    """Whether ``text`` is a JSON object with a LUCIDAC cluster configuration."""
    if not text.lstrip().startswith("{"):
        return False
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        return False
    if isinstance(data, dict) and isinstance(data.get("config"), dict):
        data = data["config"]
    if isinstance(data, dict) and isinstance(data.get("/0"), dict):
        data = data["/0"]
    return isinstance(data, dict) and bool(_CLUSTER_KEYS & set(data))


def load_lucidac(path, profile: str | None = None) -> Board:
    """Read a LUCIDAC configuration file into a board."""
    return read_lucidac(read_text(path, "LUCIDAC configuration"), str(path), profile=profile)


def read_lucidac(text: str, path: str = "<lucidac>", profile: str | None = None) -> Board:
    """The board of the LUCIDAC configuration ``text``; ``path`` is used for messages."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise ParseError(f"not JSON: {err.msg}", Location(path, err.lineno, err.colno)) from None
    except RecursionError:
        raise ParseError("not JSON: nested too deeply", Location(path, 1)) from None
    except ValueError as err:  # e.g. an integer of more digits than Python converts
        raise ParseError(f"not JSON: {err}", Location(path, 1)) from None
    return _Circuit(data, path).board(profile)


class _Circuit:
    def __init__(self, data, path: str):
        self.path = path
        self.here = Location(path)
        if isinstance(data, dict) and "config" in data:  # a set_circuit message: {"entity": ..., "config": {...}}
            data = data["config"]
        carrier = self._object(data, "the configuration")
        allowed = _CARRIER_KEYS if "/0" in carrier else _CARRIER_KEYS | _CLUSTER_KEYS  # a carrier, or a cluster alone
        for key in carrier:
            if key not in allowed:
                self.fail(f"unknown key {key!r} in the configuration (expected {', '.join(sorted(allowed))})")
        self._acl(carrier.get("acl_select"))
        cluster = self._object(carrier["/0"], "/0") if "/0" in carrier else carrier
        for key in cluster:
            if key not in _CLUSTER_KEYS and cluster is not carrier:
                self.fail(f"unknown key {key!r} in cluster /0 (expected {', '.join(sorted(_CLUSTER_KEYS))})")
        u = self._object(cluster.get("/U", {}), "/U", {"outputs", "constant", "alt_signals"})
        c = self._object(cluster.get("/C", {}), "/C", {"elements"})
        i = self._object(cluster.get("/I", {}), "/I", {"outputs", "upscaling"})
        m0 = self._object(cluster.get("/M0", {}), "/M0", {"elements"})
        self._object(cluster.get("/M1", {}), "/M1", set())  # the multiplier block has nothing to set
        if any(v not in (False, None, 0) for v in (u.get("alt_signals") or [])):
            self.fail("/U/alt_signals: the U block's alternative signals are not emulated (expected all false)")
        self.sources = self._list(u.get("outputs"), "/U/outputs", LANES, lambda v, w: self._index(v, w, 16, True))
        self.coeffs = self._list(c.get("elements"), "/C/elements", LANES, self._coefficient, default=0.0)
        self.upscale = self._list(i.get("upscaling"), "/I/upscaling", LANES, self._bool, default=False)
        targets = self._list(i.get("outputs"), "/I/outputs", 16, self._lanes, default=[])
        self.constant = self._constant(u.get("constant"))
        self.integrators = self._list(m0.get("elements"), "/M0/elements", INTEGRATORS, self._integrator, default=(K_UNIT, 0.0))
        self.target: list[int | None] = [None] * LANES
        for clane, lanes in enumerate(targets):
            for lane in lanes:
                if self.target[lane] is not None:
                    self.fail(f"/I/outputs: lane {lane} goes to inputs {self.target[lane]} and {clane}; a lane's current reaches one input")
                self.target[lane] = clane
        # the routes: lanes with a source and a target (others only probe or are idle)
        self.routes = [
            (lane, self.sources[lane], self.coeffs[lane] * (10.0 if self.upscale[lane] else 1.0), self.target[lane])
            for lane in range(LANES)
            if self.sources[lane] is not None and self.target[lane] is not None
        ]

    # -- validation --------------------------------------------------------------------------
    def fail(self, message: str):
        raise ParseError(message, self.here)

    def _object(self, value, where: str, keys: set | None = None) -> dict:
        if not isinstance(value, dict):
            self.fail(f"{where}: expected a JSON object, found {type(value).__name__}")
        if keys is not None:
            for key in value:
                if key not in keys:
                    self.fail(f"unknown key {key!r} in {where} (expected {', '.join(sorted(keys)) or 'nothing'})")
        return value

    def _list(self, value, where: str, size: int, item, default=None) -> list:
        if value is None:
            return [default] * size
        if not isinstance(value, list):
            self.fail(f"{where}: expected a list, found {type(value).__name__}")
        if len(value) > size:
            self.fail(f"{where} has {len(value)} entries; the LUCIDAC has {size}")
        out = [item(v, f"{where}[{n}]") for n, v in enumerate(value)]
        return out + [default] * (size - len(out))

    def _number(self, v, where: str) -> float:
        if isinstance(v, int) and not isinstance(v, bool) and abs(v) >= 2**1024:  # beyond floating point
            self.fail(f"{where}: expected a finite number, found {str(v)[:24]}... ({len(str(v))} digits)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(f"{where}: expected a finite number, found {json.dumps(v)}")
        return float(v)

    def _index(self, v, where: str, size: int, nullable: bool = False):
        if v is None and nullable:
            return None
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < size:
            self.fail(f"{where}: expected {'null or ' if nullable else ''}an index 0..{size - 1}, found {json.dumps(v)}")
        return v

    def _coefficient(self, v, where: str) -> float:
        c = self._number(v, where)
        if abs(c) > 1:
            self.fail(f"{where}: coefficient {c:g} is beyond the C block's ±1 (set the lane's upscaling for ×10)")
        return c

    def _bool(self, v, where: str) -> bool:
        if not isinstance(v, bool):
            self.fail(f"{where}: expected true or false, found {json.dumps(v)}")
        return v

    def _lanes(self, v, where: str) -> list[int]:
        if v is None:
            return []
        items = v if isinstance(v, list) else [v]
        return [self._index(x, where, LANES) for x in items]

    def _constant(self, v) -> float:
        if v is None or v is False:
            return 0.0
        if v is True:
            return 1.0
        return self._number(v, "/U/constant")

    def _integrator(self, v, where: str) -> tuple[float, float]:
        v = self._object(v, where, {"k", "ic"})
        k = self._number(v.get("k", K_UNIT), f"{where}.k")
        if k <= 0:
            self.fail(f"{where}.k is {k:g}: expected a positive time factor (10000 or 100)")
        return k, self._number(v.get("ic", 0.0), f"{where}.ic")

    def _acl(self, value) -> None:
        if value is None:
            return
        if not isinstance(value, list):
            self.fail(f"acl_select: expected a list, found {type(value).__name__}")
        external = [n for n, v in enumerate(value) if v not in (False, None, 0, "internal")]
        if external:
            lanes = ", ".join(str(24 + n) for n in external)
            self.fail(
                f"acl_select feeds front-panel inputs (ACL_IN) into lane(s) {lanes}: external signals, "
                "which the emulated machines lack"
            )

    # -- the board ---------------------------------------------------------------------------------
    def board(self, profile: str | None) -> Board:
        b = CircuitBuilder(self.path, first_number={"A": INTEGRATORS, "P": 1, "M": MULTIPLIERS, "R": 1})
        self.b = b
        routes = self.routes
        used_int = sorted({s for _, s, _, t in routes if s < 8} | {t for _, _, _, t in routes if t < 8})
        used_mul = sorted({s - 8 for _, s, _, _ in routes if 8 <= s < 12} | {(t - 8) // 2 for _, _, _, t in routes if t >= 8})
        self.inputs_of: dict[int, str] = {}
        self._busy: set[int] = set()
        # nets are named before the elements exist (integrators read each other)
        for j in used_int:
            k, ic = self.integrators[j]
            terms = self._terms(j)
            inputs = b.inputs(terms, k / K_UNIT, self.here, (1, j))
            b.add("int", f"I{j}", inputs, [("ic", format_number(-ic))], f"LUCIDAC integrator I{j} (k={format_number(k)})",
                  self.here, (1, j), f"A{j}")  # fmt: skip
        for j in used_mul:
            a, bb = self._input(8 + 2 * j), self._input(9 + 2 * j)
            b.add("mul", f"M{j}", [(a, 1.0), (bb, 1.0)], (), f"LUCIDAC multiplier M{j}", self.here, (2, j), f"M{j}")
        headers = [
            Statement(f"title LUCIDAC circuit {Path(self.path).name}", self.here),
            Statement(f"profile {profile or 'ideal'}", self.here),
            Statement("time t per_second=1 start=0", self.here),
        ]
        channels = [Statement(f"channel I{j} I{j}", self.here) for j in used_int]
        channels += [Statement(f"channel M{j} M{j}", self.here) for j in used_mul]
        preamble = [
            f"Imported from {Path(self.path).name} (LUCIDAC configuration): the time unit is lucipy's",
            "simulation time, in which an integrator with k = 10000 has unit rate.",
            "",
        ]
        return b.board(headers, [], channels, preamble, profile)

    def _source(self, clane: int, lane: int) -> tuple[str, float]:
        """The net a lane reads, and the factor it carries (the constant's value)."""
        if self.constant and ((lane < 16 and clane == 15) or (lane >= 16 and clane == 14)):
            return self.b.bus(1, self.here), self.constant
        if clane < 8:
            return f"I{clane}", 1.0
        if clane < 12:
            return f"M{clane - 8}", 1.0
        return self._input(8 + clane - 12), 1.0  # identity: the input of M0.a, M0.b, M1.a, M1.b

    def _terms(self, clane: int) -> list[tuple[str, float]]:
        terms = []
        for lane, src, c, target in self.routes:
            if target == clane:
                net, factor = self._source(src, lane)
                terms.append((net, c * factor))
        return terms

    def _input(self, clane: int) -> str:
        """The net of a multiplier input: the implicit sum of its lanes."""
        j, port = (clane - 8) // 2, "ab"[(clane - 8) % 2]
        if clane not in self.inputs_of:
            if clane in self._busy:
                self.fail(f"algebraic loop: input {port} of M{j} reads itself through an identity element")
            self._busy.add(clane)
            self.inputs_of[clane] = self.b.linear(self._terms(clane), f"M{j}.{port}", f"input {port} of M{j}", self.here, (2, j))
        return self.inputs_of[clane]
