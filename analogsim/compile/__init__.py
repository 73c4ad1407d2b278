"""Compile a checked board into one flat state vector and one right-hand side.

Passes, in order (:func:`compile_board`):

1. check (all diagnostics; errors stop here) and resolve the options
   (:mod:`.options`),
2. schedule the algebraic network with ``networkx.topological_generations``
   (:mod:`.schedule`),
3. the members of a sweep or an ensemble (:mod:`.members`),
4. each element's code through its kind's ``emit`` hook, which asks the
   :class:`EmitContext` for net names, settings (pot dials rounded to the
   profile's resolution) and constants (:mod:`.context`),
5. the ICs, the generated source (:mod:`.codegen`; the linear network
   folded where that takes fewer operations, :mod:`.fold`) and the
   namespaces it runs in (:mod:`.namespace`),
6. classify nets as constant / affine in time through the kinds' ``timing``
   hooks, so that the ``corners`` of function generators driven by a time
   base become solver segment boundaries (:mod:`.timing`).

The result is a :class:`CompiledBoard` (:mod:`.board`).  A profile with
imperfections compiles through :mod:`.real`, the real machine's board.
"""

from __future__ import annotations

from .board import Batch, CompiledBoard, Functions, MachineModes, StateLayout, Timing
from .context import EmitContext
from .members import swept_and_derived
from .options import parse_assignments
from .pipeline import compile_board

__all__ = [
    "Batch",
    "CompiledBoard",
    "EmitContext",
    "Functions",
    "MachineModes",
    "StateLayout",
    "Timing",
    "compile_board",
    "parse_assignments",
    "swept_and_derived",
]
