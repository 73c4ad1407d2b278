"""The compiler's passes, from a checked board to a :class:`CompiledBoard`."""

from __future__ import annotations

from ..check import algebraic_graph
from ..elements import ELEMENTS
from ..machine.profiles import Profile, get_profile
from ..netlist.ir import Board, Element
from .board import Batch, CompiledBoard, Functions, Knobs, StateLayout
from .codegen import Emitted, batch_source, members_source, one_state_source
from .context import EmitContext
from .fold import element_ops, fold_rhs
from .members import member_varying, members_of
from .namespace import compile_source, namespace, run
from .options import Setup, set_up
from .schedule import emit_board, initial_conditions, schedule
from .timing import timing_of

__all__ = ["compile_board"]


def compile_board(
    board: Board, profile: str | Profile | None = None, params=None, freeze=None, sweep=None, ensemble: "int | range | None" = None
) -> CompiledBoard:
    """Check and compile ``board`` for a machine profile.

    ``params`` overrides board params (``{"h1": 7}``); ``freeze`` holds nets at
    fixed values (``{"h": 0.25}``), as the report froze the time input of its
    function generators.  ``sweep`` maps params to arrays of values, one per
    member of a batched run: settings that depend on them become arrays in the
    batch right-hand side (see :mod:`analogsim.runtime.sweep`).  ``ensemble=M``
    compiles the batch right-hand side for M members that differ in the
    realization of every noise generator (see :mod:`analogsim.runtime.ensemble`;
    ``ensemble=range(a, b)``: the ensemble's members ``a`` to ``b - 1``, as a chunk);
    ``rhs``, ``nets_point`` and the single-state ``nets`` stay those of
    member 0.  Raises :class:`DiagnosticsError` if a check fails.
    """
    prof = profile if isinstance(profile, Profile) else get_profile(profile or board.profile, None if profile else board.header_location("profile"))
    if prof.nonideal is not None:  # the real machine: its imperfections built into the board first
        from .real import compile_real

        return compile_real(board, prof, params, freeze, sweep=sweep, ensemble=ensemble)
    setup = set_up(board, prof, params, freeze, sweep)
    graph = algebraic_graph(board)
    net_names = schedule(graph)
    states = [el for el in board.elements if ELEMENTS[el.kind].integrates]
    members = members_of(board, setup.params, setup.sweep, setup.held, ensemble, setup.resolver)
    ctx = EmitContext({net: f"n{i}" for i, net in enumerate(net_names)}, setup.resolver, prof, board, members)
    emitted = emit_board(ctx, net_names, setup.drivers, states, setup.freeze, setup.held, prof.clip)
    ic_numbers, ic_nets = initial_conditions(states, setup.resolver, graph)
    layout = StateLayout(net_names, states, ic_numbers, {i: net_names.index(n) for i, n in ic_nets.items()})
    functions = _one_state(board, ctx, emitted, setup, states)
    batch = _batch(board, ctx, emitted, setup, states) if setup.sweep or setup.held or ensemble else None
    drivers = setup.drivers
    watched = [(drivers[n].designator, k) for k, n in enumerate(net_names) if ELEMENTS[drivers[n].kind].watched]
    x0 = layout.initial_state(functions.nets_point)
    timing = timing_of(board, layout, drivers, setup.freeze, functions.rhs, x0, ctx.segment_sources)
    knobs = None
    if setup.sweep:  # the dials of the swept settings, set anew in place (analogsim.compile.retune)
        knobs = Knobs(dict(ctx.settings), {n: ctx.batch_constants[n] for n in ctx.settings}, functions.rhs.__globals__)
    compiled = CompiledBoard(board, prof, setup.values, setup.freeze, layout, functions, timing, watched, batch, ctx.lock,
                             knobs=knobs)
    if ctx.pasts is not None:
        compiled.histories = ctx.pasts
        ctx.pasts.attach(functions.nets_point, layout.net_index, functions.nets)
    return compiled


def _fold(board: Board, ctx: EmitContext, emitted: Emitted, setup: Setup, states: list[Element], freeze, read):
    return fold_rhs(board, setup.drivers, emitted.net_names, emitted.names, states, freeze, emitted.exprs, read, ctx)


def _one_state(board: Board, ctx: EmitContext, emitted: Emitted, setup: Setup, states: list[Element]) -> Functions:
    """The functions of one state (and of unrelated batches, and trajectories)."""
    clip = ctx.profile.clip
    body, derivs = emitted.body(lambda i: f"x[{i}]")
    folded = None
    if not clip and not ctx.members.swept and not setup.held:  # (a sweep's one-state code is member 0's: its coefficients stay literals)
        folded = _fold(board, ctx, emitted, setup, states, setup.freeze, lambda i: f"x[{i}]")
        folded = folded[:2] if folded is not None and not folded[2] and folded[3] < element_ops(board, setup.freeze) else None
    source = one_state_source(emitted, body, derivs, folded)
    code = compile_source(source, board)  # compiled once, run in every namespace below
    one = run(code, namespace(ctx.one_state(), clip, batch=False))
    many = run(code, namespace(ctx.batch(), clip, batch=True))
    # an ensemble: trajectories and single states stay member 0's
    member0 = run(code, namespace(ctx.batch(noise=False), clip, batch=True)) if ctx.ensemble_constants else many
    return Functions(source, one["_rhs"], one["_nets"], member0["_nets"], many["_rhs_batch"])


def _batch(board: Board, ctx: EmitContext, emitted: Emitted, setup: Setup, states: list[Element]) -> Batch:
    """The batch functions of the members of one set-up: what does not depend on the member is computed once."""
    clip, freeze = ctx.profile.clip, setup.freeze
    varying = member_varying(board, setup.drivers, freeze, ctx.per_member, set(ctx.members.swept), setup.resolver)
    shared = frozenset(k for k, net in enumerate(emitted.net_names) if net not in varying)
    moving = {i for i, el in enumerate(states) if el.output in varying or el.output in freeze}
    read = lambda i: f"x[{i}]" if i in moving else f"_float(x[{i}, 0])"  # noqa: E731
    body, derivs = emitted.body(read)
    rhs_body, folded_constants = None, {}
    folded = None if clip else _fold(board, ctx, emitted, setup, states, {**freeze, **setup.held}, read)
    if folded is not None and folded[3] < element_ops(board, freeze):
        rhs_body, derivs, folded_constants, _ = folded
    source = batch_source(emitted, body, derivs, rhs_body)
    twins = {  # the scalar helpers of what every member shares
        name: ctx.scalar_constants[name]
        for el in board.elements
        if el.designator not in ctx.per_member and el.output not in varying
        for name in ctx.made.get(el.designator, ())
        if name in ctx.scalar_constants
    }
    free = ctx.lock is not None
    shared_ns = namespace({**ctx.batch(), **twins, **folded_constants}, clip, batch=True, free=free)
    shared_ns["_float"] = float
    run(compile_source(source, board), shared_ns)
    # many instants of every member (samples, step ends): a shared state is one column, (P, 1)
    member_body, _ = emitted.body(lambda i: f"x[{i}]" if i in moving else f"x[{i}][..., :1]")
    many = members_source(emitted, member_body)
    members_ns = run(compile_source(many, board), namespace(ctx.batch(), clip, batch=True, free=free))
    return Batch(
        source=source + "\n" + many,
        rhs=shared_ns["_rhs_batch"],
        nets=shared_ns["_nets_batch"],
        members=members_ns["_nets_members"],
        shared=shared,
        ensemble=len(ctx.ensemble) if ctx.ensemble else None,
        noise=bool(ctx.ensemble_constants),
    )
