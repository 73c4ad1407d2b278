"""The namespaces the generated code runs in: its constants and its clipping helpers."""

from __future__ import annotations

import numpy as np

from ..elements.modes import ModeLock
from ..errors import BoardError
from ..netlist.ir import Board

__all__ = ["compile_source", "namespace", "run"]


def compile_source(source: str, board: Board):
    """The generated source compiled; a board too big for Python's compiler is a BoardError."""
    try:
        return compile(source, "<analogsim board>", "exec")
    except (RecursionError, MemoryError):
        widest = max(board.elements, key=lambda el: len(el.inputs))
        raise BoardError(
            f"the board is too large to compile ({len(board.elements)} elements; {widest.designator} has "
            f"{len(widest.inputs)} inputs): split long sums over several summers",
            widest.location,
        ) from None


def _clip_helpers(lim: float, batch: bool):
    """``_clip(v)`` and ``_sat(s, d)`` at clip level ``lim``, for one state or a batch."""

    def clip_one(v):
        return lim if v > lim else (-lim if v < -lim else v)

    def sat_one(s, d):
        # a saturated integrator stops charging until its input reverses
        return 0.0 if (s >= lim and d > 0) or (s <= -lim and d < 0) else d

    if not batch:
        return clip_one, sat_one

    # a net the same for every member is one float in the batch code of a sweep or an ensemble
    def clip_batch(v):
        return clip_one(v) if isinstance(v, float) else np.clip(v, -lim, lim)

    def sat_batch(s, d):
        if isinstance(s, float) and isinstance(d, float):
            return sat_one(s, d)
        return np.where(((s >= lim) & (d > 0)) | ((s <= -lim) & (d < 0)), 0.0, d)

    return clip_batch, sat_batch


def namespace(constants: dict[str, object], clip: float | None, batch: bool, free: bool = False) -> dict[str, object]:
    """The globals of generated code: ``constants``, the array helpers, the clipping
    helpers of ``clip`` (None: none); ``free``: switches that are never locked."""
    ns: dict[str, object] = {"__builtins__": {}, "_array": np.array, "_empty": np.empty}
    ns.update(constants)
    if clip is not None:
        ns["_clip"], ns["_sat"] = _clip_helpers(float(clip), batch)
    if free:
        # the batch code is never locked (analogsim.runtime.switching locks the one-state code), also
        # where a shared net reaches a comparator or a limiter as a float
        lock = ModeLock()
        ns["_switch"], ns["_limit"] = lock.switch, lock.limit
    return ns


#: The attributes the generated code reads (of numpy arrays): every other name it uses is one of
#: its namespace's.
_ATTRIBUTES = frozenset({"reshape", "shape", "tolist"})


def run(code, ns: dict[str, object]) -> dict[str, object]:
    """``ns`` with the functions of ``code`` defined in it; code that names something its
    namespace does not define (a number written as ``inf``) is refused before it runs."""
    names, defined = set(), set()  # (the module itself only defines the functions, which may call each other)
    for const in code.co_consts:
        if hasattr(const, "co_names"):
            names.update(const.co_names)
            defined.add(const.co_name)
    undefined = sorted(names - ns.keys() - defined - _ATTRIBUTES)
    if undefined:
        raise BoardError(f"the board's generated code would name {', '.join(undefined)}, which it does not define "
                         "(a number beyond floating point?)")
    exec(code, ns)  # generated from validated IR only
    return ns
