"""Compile a checked board into one flat state vector and one right-hand side.

Passes, in order:

1. check (all diagnostics; errors stop here),
2. resolve params and settings to numbers (pot dials rounded to the profile's resolution),
3. schedule the algebraic network with ``networkx.topological_generations``,
4. generate straight-line code: one assignment per element, in schedule
   order, using only synthetic names (``n3``, ``x[1]``) and numeric literals --
   no text of the board reaches the generated source,
5. classify nets as constant / affine in time, so that the breakpoints of
   function generators driven by a time base become solver segment boundaries.

The generated functions work element-wise, so the same source evaluates one
state vector, a batch of them (sweeps, ensembles), or a whole trajectory.

In a sweep or an ensemble most of the board is the same for every member
(the time base, the function generators it drives, whatever depends only on
them).  The per-instant batch functions (``rhs_batch``, ``nets_batch``)
evaluate that part once, as floats with the scalar helpers, and only the nets
downstream of a per-member setting, a per-member noise record or a swept IC
as arrays of members (see :func:`_member_varying`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..check import SettingResolver, algebraic_graph, check_board, errors_of, resolve_params
from ..elements import ELEMENTS
from ..elements.modes import ModeLock
from ..errors import AnalogsimError, BoardError, DiagnosticsError, Location
from .fold import fold_rhs
from ..machine.profiles import Profile, get_profile
from ..netlist.ir import Board, Element

__all__ = ["CompiledBoard", "compile_board", "parse_assignments"]


@dataclass
class CompiledBoard:
    """A board ready to run: generated functions, state layout, watched outputs.

    ``source`` is the text of ``_nets``, ``_rhs`` and ``_rhs_batch`` as the
    single-state and trajectory functions run it.  A compile with ``sweep=``
    or ``ensemble=`` also has ``batch_source``: its own ``_rhs_batch`` and
    ``_nets_batch`` (``rhs_batch``, ``nets_batch``), for one instant ``t``
    and a batch of members, in which the nets that are the same for every
    member are floats.  That ``rhs_batch`` assumes what the sweep and the
    ensemble give it: the states that do not depend on the member start
    equal in every member (they then stay equal, their derivatives being one
    float for all).  Without ``sweep=``/``ensemble=`` the batch functions
    take a batch of unrelated states and ``batch_source`` is empty.
    """

    board: Board
    profile: Profile
    params: dict[str, float]
    freeze: dict[str, float]
    net_names: list[str]
    state_elements: list[Element]
    watched: list[tuple[str, int]]  # (designator, net index)
    ic_numbers: dict[int, float]
    ic_nets: dict[int, int]  # state index -> net index
    source: str
    rhs: object  # f(t, x) -> dx/dt, x of shape (n,)
    rhs_batch: object  # f(t, y) with y the (n*m,) ravel of an (n, m) batch
    nets: object  # f(t, x) -> tuple of every net's value (x may be (n,) or (n, m))
    fgen_inputs: list[tuple[int, tuple[float, ...]]]  # (net index, breakpoints) of each fgen
    nets_point: object = None  # like ``nets`` for one state, with the scalar helpers (fast)
    affine_nets: set[int] = field(default_factory=set)
    rates: np.ndarray | None = None  # dx/dt of integrators with constant inputs, else 0
    # -- the real machine's modes (set by analogsim.compile.real; the ideal machine has none)
    hold_rhs: object = None  # f(t, x) in HOLD: integrator inputs disconnected (None: nothing moves)
    reset_rhs: object = None  # f(t, x) in IC: integrators held at their ICs (None: nothing else moves)
    solver_hint: dict = field(default_factory=dict)  # solver settings the set-up needs (e.g. stiff lags)
    notes: list[str] = field(default_factory=list)  # said in every result of this board
    # sources of solver segment boundaries besides the function generators:
    # ``f(t0, t1) -> times in (t0, t1)`` (the sample instants of noise generators)
    segment_sources: list = field(default_factory=list)
    ensemble: int | None = None  # members of an ensemble compile (noise differs per member), else None
    nets_ensemble: object = None  # an ensemble's ``nets``: t scalar, x (n, members), per-member noise
    # a sweep's or an ensemble's ``nets`` at many instants: t (P, 1), x (n, P, members), each member
    # with its own settings and noise; a net shared by the members may come out as (P, 1)
    nets_members: object = None
    # f(t, x) at one instant t for x of shape (n, members); in a sweep or an ensemble
    # a net that is the same for every member is one float
    nets_batch: object = None
    batch_source: str = ""  # the text of that compile's _rhs_batch and _nets_batch (see above)
    shared_nets: set[int] = field(default_factory=set)  # nets that are floats in nets_batch / rhs_batch
    # the switch positions of the comparators and limiters, which the one-state code reads and
    # the runtime locks between switching instants (None: the board has no switching element)
    modes: ModeLock | None = None

    @property
    def n_states(self) -> int:
        return len(self.state_elements)

    def net_index(self, name: str) -> int:
        return self.net_names.index(name)

    def initial_state(self) -> np.ndarray:
        """IC mode: every integrator takes its IC (numbers first, then IC nets)."""
        x = np.zeros(self.n_states)
        for i, v in self.ic_numbers.items():
            x[i] = v
        if self.ic_nets:
            # the one-state code: in a sweep, ``nets`` gives an IC net that depends on the
            # swept param per member, and one state takes member 0's, as ``rhs`` does
            values = (self.nets_point or self.nets)(0.0, x)
            for i, k in self.ic_nets.items():
                x[i] = values[k]
        return x

    def reset_state(self, x: np.ndarray) -> np.ndarray:
        """The state just after the IC relays close from state ``x`` (repetitive operation)."""
        return self.initial_state()

    def net_values(self, t, x) -> np.ndarray:
        """Every net's value: shape (n_nets,) for one state, (n_nets, m) for m states."""
        values = self.nets(t, x)
        out = np.empty((len(values),) + np.shape(x)[1:])
        for k, v in enumerate(values):
            out[k] = v  # constants broadcast along the samples
        return out

    def segment_times(self, t0: float, x0: np.ndarray, t1: float) -> list[float]:
        """Times in (t0, t1) at which a function generator driven by a time base
        passes one of its breakpoints (and the sources' times: noise samples).

        ``x0`` is one state (n,) or, for a sweep's compile, every member's (n, m):
        then each member's time base counts (the same times for all unless the
        time base depends on the swept param)."""
        times: set[float] = set()
        for source in self.segment_sources:
            times.update(float(t) for t in source(t0, t1))
        if not self.fgen_inputs:
            return sorted(times)
        x0 = np.asarray(x0, dtype=float)
        if x0.ndim == 1:
            rates = self.rates
        else:  # each member's constant rates (time bases), from the batch right-hand side
            affine = np.array([self.net_index(el.output) in self.affine_nets for el in self.state_elements], dtype=bool)
            rates = np.asarray(self.rhs_batch(t0, x0.reshape(-1))).reshape(x0.shape) * affine[:, None]
        now = self.nets(t0, x0)
        ahead = self.nets(t0, x0 + rates)  # one second later, if affine
        for k, xs in self.fgen_inputs:
            if k not in self.affine_nets:
                continue
            c0 = np.atleast_1d(np.asarray(now[k], dtype=float))
            c1 = np.atleast_1d(np.asarray(ahead[k], dtype=float)) - c0
            c0, c1 = np.broadcast_arrays(c0, c1)
            moving = c1 != 0
            for xb in xs:
                t = t0 + (xb - c0[moving]) / c1[moving]
                inside = (t > t0 + 1e-12) & (t < t1 - 1e-12)
                times.update(float(v) for v in np.unique(t[inside]))
        return sorted(times)


class _Context:
    """What element emitters may ask for while code is generated."""

    def __init__(self, names: dict[str, str], resolver: SettingResolver, profile: Profile, board: Board):
        self.names = names
        self.resolver = resolver
        self.profile = profile
        self.board = board
        self.constants: dict[str, object] = {}
        self.batch_constants: dict[str, object] = {}  # per-member values in batch mode
        self.scalar_constants: dict[str, object] = {}  # faster twins for one state at a time
        self.swept: dict[str, np.ndarray] = {}
        self.swept_names: set[str] = set()  # the swept params and the params computed from them
        self.member_params: dict[str, np.ndarray] = {}  # each param, one value per member
        self.members = 1
        self.segment_sources: list = []  # f(t0, t1) -> times: more solver segment boundaries
        self.ensemble: int | None = None  # members of an ensemble: per-member noise in batch mode
        self.ensemble_constants: dict[str, object] = {}  # their per-member twins (batch mode only)

    def net(self, name: str) -> str:
        return self.names[name]

    def gained(self, inp) -> str:
        ref = self.net(inp.net)
        return ref if inp.gain == 1.0 else f"{float(inp.gain)!r}*{ref}"

    def pot_setting(self, el: Element) -> float:
        k = self.resolver.number(el, "k")
        return self.dial(k)

    def dial(self, k):
        if self.profile.pot_resolution:
            k = np.round(np.asarray(k) / self.profile.pot_resolution) * self.profile.pot_resolution
        return float(k) if np.ndim(k) == 0 else k

    def pot_code(self, el: Element) -> str:
        """The pot's setting as code: a literal, or (in a batched sweep of a
        param the setting depends on) the name of one setting per member."""
        swept = self.swept_value(el, "k")
        if swept is None:
            return repr(self.pot_setting(el))
        name = f"_k{len(self.batch_constants)}"
        values = self.dial(swept)
        self.batch_constants[name] = values
        self.constants.setdefault(name, float(values[0]))
        return name

    def pot_value(self, el: Element):
        """The pot's setting as a number, or (in a sweep of a param it depends on) one per member."""
        swept = self.swept_value(el, "k")
        return self.pot_setting(el) if swept is None else self.dial(swept)

    def swept_value(self, el: Element, key: str):
        """The setting's value for every member of a sweep, or None if it does not depend on one."""
        if not self.swept:
            return None
        from ..expr import parse_expr

        expr = parse_expr(el.param(key), el.location)
        if not expr.names & self.swept_names:
            return None
        # each member's params, those computed from the swept ones included, as a run of that member
        # gets them, evaluated once over all members (the evaluator takes arrays)
        return np.array(np.broadcast_to(expr.evaluate(self.member_params), (self.members,)), dtype=float)

    def reference_value(self, el: Element) -> float:
        return float(self.resolver.number(el, "value"))

    def table_function(self, el: Element) -> str:
        tb = self.board.table(el.param("table"))
        name = f"_fg{len(self.constants)}"
        xs, ys = np.array(tb.x, float), np.array(tb.y, float)
        # np.interp holds the end values beyond the table, as a diode function generator does
        self.constants[name] = lambda v, xs=xs, ys=ys: np.interp(v, xs, ys)
        self.scalar_constants[name] = _scalar_table(tuple(tb.x), tuple(tb.y))
        return name


def _scalar_table(xs: tuple[float, ...], ys: tuple[float, ...]):
    """Piecewise-linear interpolation of one float, held beyond the ends
    (np.interp's result, without its per-call overhead on scalars)."""
    import bisect

    slopes = tuple((y1 - y0) / (x1 - x0) for x0, x1, y0, y1 in zip(xs, xs[1:], ys, ys[1:]))
    lo, hi, last = xs[0], xs[-1], len(xs) - 2

    def f(v):
        if v <= lo:
            return ys[0]
        if v >= hi:
            return ys[-1]
        i = min(bisect.bisect_right(xs, v) - 1, last)
        return ys[i] + slopes[i] * (v - xs[i])

    return f


def parse_assignments(items, what: str) -> dict[str, float]:
    """``["NAME=VALUE", ...]`` (from the command line) -> dict; bad items raise."""
    out: dict[str, float] = {}
    for item in items or ():
        if isinstance(item, tuple):
            name, value = item
        else:
            name, sep, value = str(item).partition("=")
            if not sep:
                raise BoardError(f"--{what} {item!r}: expected NAME=VALUE")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise BoardError(f"--{what} {name}={value}: {value!r} is not a number") from None
        if not np.isfinite(number):
            raise BoardError(f"--{what} {name}={value}: expected a finite number")
        out[name.strip()] = number
    return out


def compile_board(
    board: Board, profile: str | Profile | None = None, params=None, freeze=None, sweep=None, ensemble: int | None = None
) -> CompiledBoard:
    """Check and compile ``board`` for a machine profile.

    ``params`` overrides board params (``{"h1": 7}``); ``freeze`` holds nets at
    fixed values (``{"h": 0.25}``), as the report froze the time input of its
    function generators.  ``sweep`` maps params to arrays of values, one per
    member of a batched run: settings that depend on them become arrays in the
    batch right-hand side (see :mod:`analogsim.runtime.sweep`).  ``ensemble=M``
    compiles the batch right-hand side for M members that differ in the
    realization of every noise generator (see :mod:`analogsim.runtime.ensemble`);
    ``rhs``, ``nets_point`` and the single-state ``nets`` stay those of
    member 0.  Raises :class:`DiagnosticsError` if a check fails.
    """
    prof = profile if isinstance(profile, Profile) else get_profile(profile or board.profile, board.header_location("profile"))
    if prof.nonideal is not None:  # the real machine: its imperfections built into the board first
        from .real import compile_real

        return compile_real(board, prof, params, freeze, sweep=sweep, ensemble=ensemble)
    params = dict(params or {})
    freeze = dict(freeze or {})
    diags = check_board(board, profile=prof, params=params)
    if errors_of(diags):
        raise DiagnosticsError(diags)
    values = resolve_params(board, params)
    drivers = board.drivers()
    for name in freeze:
        if name not in drivers:
            raise BoardError(f"--freeze {name}: no such net (nets: {', '.join(sorted(drivers))})", Location(board.path))
    # a swept name that is a net, not a param, is held at each member's value (a frozen altitude)
    known = {p.name for p in board.params}
    held = {k: np.asarray(v, dtype=float) for k, v in (sweep or {}).items() if k not in known}
    for name in held:
        if name not in drivers:
            raise BoardError(f"--sweep {name}: neither a param nor a net of the board", Location(board.path))
    sweep = {k: v for k, v in (sweep or {}).items() if k in known}
    freeze.update({k: float(v[0]) for k, v in held.items()})  # member 0's, for the one-state code
    resolver = SettingResolver(board, values, set(drivers))

    graph = algebraic_graph(board)
    schedule = [net for level in nx.topological_generations(graph) for net in sorted(level)]
    net_names = schedule
    names = {net: f"n{i}" for i, net in enumerate(net_names)}
    states = [el for el in board.elements if ELEMENTS[el.kind].integrates]
    state_of = {el.designator: i for i, el in enumerate(states)}
    ctx = _Context(names, resolver, prof, board)
    if held:
        ctx.members = len(next(iter(held.values())))
    if sweep:
        ctx.swept = {k: np.asarray(v, dtype=float) for k, v in sweep.items()}
        ctx.members = len(next(iter(ctx.swept.values())))
        ctx.swept_names = swept_and_derived(board, ctx.swept)
        members = [
            resolve_params(board, {**params, **{k: float(v[j]) for k, v in ctx.swept.items()}}) for j in range(ctx.members)
        ]
        ctx.member_params = {k: np.array([p[k] for p in members], dtype=float) for k in members[0]}
        for el in board.elements:  # a setting the batch cannot give each member its own value of: said, not ignored
            for key in _swept_settings(el, resolver, ctx.swept_names):
                if (el.kind, key) not in SWEPT_SETTINGS:
                    raise BoardError(
                        f"{el.designator}: its setting {key}={el.param(key)} depends on the swept param "
                        f"({', '.join(sorted(ctx.swept))}); a sweep gives each member its own pot settings and "
                        "integrator ICs only: run these values one at a time (--set)",
                        el.location,
                    )
    if ensemble:
        ctx.ensemble = int(ensemble)

    exprs: dict[str, str] = {}  # net -> its code (integrator outputs: their state, read per variant)
    derivs: list[str] = []
    made: dict[str, set[str]] = {}  # designator -> the constants its code names
    per_member: set[str] = set()  # designators whose code holds a per-member constant
    clip = prof.clip

    def emit(el: Element) -> str:
        before = (set(ctx.constants), set(ctx.batch_constants), set(ctx.ensemble_constants))
        expr = ELEMENTS[el.kind].emit(el, ctx)
        made[el.designator] = set(ctx.constants) - before[0]
        if set(ctx.batch_constants) - before[1] or set(ctx.ensemble_constants) - before[2]:
            per_member.add(el.designator)
        return expr

    for net in net_names:
        el = drivers[net]
        rule = ELEMENTS[el.kind]
        if net in held:  # one value per member: a per-member constant, member 0's in the one-state code
            name = f"_fz{len(ctx.batch_constants)}"
            ctx.constants[name], ctx.batch_constants[name] = float(held[net][0]), held[net]
            exprs[net] = name
            per_member.add(el.designator)
        elif net in freeze:
            exprs[net] = repr(float(freeze[net]))
        elif not rule.integrates:
            expr = emit(el)
            exprs[net] = f"_clip({expr})" if clip and rule.watched else expr
    for el in states:
        derivs.append("0.0" if el.output in freeze else emit(el))

    def body_of(read) -> tuple[list[str], list[str]]:
        # ``read(i)``: the code that reads state i (a row of members, or one float)
        body = []
        for net in net_names:
            el = drivers[net]
            if net not in freeze and ELEMENTS[el.kind].integrates:
                value = read(state_of[el.designator])
                body.append(f"    {names[net]} = _clip({value})" if clip else f"    {names[net]} = {value}")
            else:
                body.append(f"    {names[net]} = {exprs[net]}")
        return body, [f"_sat({read(i)}, {d})" if clip else d for i, d in enumerate(derivs)]

    ic_numbers, ic_nets = _initial_conditions(board, states, resolver, graph)
    body, state_derivs = body_of(lambda i: f"x[{i}]")
    folded = None
    if not clip and not ctx.swept and not held:  # (a sweep's one-state code is member 0's: its coefficients stay literals)
        folded = fold_rhs(board, drivers, net_names, names, states, freeze, exprs, lambda i: f"x[{i}]", ctx)
        folded = folded[:2] if folded is not None and not folded[2] and folded[3] < _ops_of(board, drivers, freeze) else None
    source = _generate(body, state_derivs, net_names, names, folded)
    namespace = _namespace({**ctx.constants, **ctx.scalar_constants}, clip, batch=False)
    code = _code(source, board)  # compiled once, run in every namespace below
    exec(code, namespace)  # generated from validated IR only
    batch_ns = _namespace({**ctx.constants, **ctx.batch_constants, **ctx.ensemble_constants}, clip, batch=True)
    exec(code, batch_ns)
    nets_ns = batch_ns
    if ctx.ensemble_constants:  # an ensemble: trajectories and single states stay member 0's
        nets_ns = _namespace({**ctx.constants, **ctx.batch_constants}, clip, batch=True)
        exec(code, nets_ns)
    rhs_batch, nets_batch, batch_source, shared = batch_ns["_rhs_batch"], batch_ns["_nets"], "", set()
    nets_members = batch_ns["_nets"]
    if sweep or held or ensemble:  # members of one set-up: what does not depend on the member is computed once
        varying = _member_varying(board, drivers, freeze, per_member, set(ctx.swept), resolver)
        shared = {k for k, net in enumerate(net_names) if net not in varying}
        moving = {i for i, el in enumerate(states) if el.output in varying or el.output in freeze}
        read = lambda i: f"x[{i}]" if i in moving else f"_float(x[{i}, 0])"  # noqa: E731
        batch_body, batch_derivs = body_of(read)
        rhs_body, folded_constants = None, {}
        folded = None if clip else fold_rhs(board, drivers, net_names, names, states, {**freeze, **held}, exprs, read, ctx)
        if folded is not None and folded[3] < _ops_of(board, drivers, freeze):
            rhs_body, batch_derivs, folded_constants, _ = folded
        batch_source = _generate_batch(batch_body, batch_derivs, net_names, names, rhs_body)
        twins = {
            name: ctx.scalar_constants[name]
            for el in board.elements
            if el.designator not in per_member and el.output not in varying
            for name in made.get(el.designator, ())
            if name in ctx.scalar_constants
        }
        shared_ns = _namespace({**ctx.constants, **ctx.batch_constants, **ctx.ensemble_constants, **twins, **folded_constants}, clip, batch=True)
        shared_ns["_float"] = float
        if "_lock" in ctx.constants:
            # the batch code is never locked (analogsim.runtime.switching locks the one-state code), also
            # where a shared net reaches a comparator or a limiter as a float
            free = ModeLock()
            shared_ns["_switch"], shared_ns["_limit"] = free.switch, free.limit
        exec(_code(batch_source, board), shared_ns)
        rhs_batch, nets_batch = shared_ns["_rhs_batch"], shared_ns["_nets_batch"]
        # many instants of every member (samples, step ends): a shared state is one column, (P, 1)
        member_body, _ = body_of(lambda i: f"x[{i}]" if i in moving else f"x[{i}][..., :1]")
        member_source = "\n".join(["def _nets_members(t, x):", *member_body, f"    return ({', '.join(names[n] for n in net_names)},)", ""])
        batch_source += "\n" + member_source
        members_ns = _namespace({**ctx.constants, **ctx.batch_constants, **ctx.ensemble_constants}, clip, batch=True)
        if "_lock" in ctx.constants:
            free = ModeLock()
            members_ns["_switch"], members_ns["_limit"] = free.switch, free.limit
        exec(_code(member_source, board), members_ns)
        nets_members = members_ns["_nets_members"]

    watched = [(drivers[n].designator, k) for k, n in enumerate(net_names) if ELEMENTS[drivers[n].kind].watched]
    fgen_inputs = [
        (net_names.index(el.inputs[0].net), board.table(el.param("table")).x)
        for el in board.elements
        if el.kind == "fgen"
    ]
    compiled = CompiledBoard(
        board=board,
        profile=prof,
        params=values,
        freeze=freeze,
        net_names=net_names,
        state_elements=states,
        watched=watched,
        ic_numbers=ic_numbers,
        ic_nets={i: net_names.index(n) for i, n in ic_nets.items()},
        source=source,
        rhs=namespace["_rhs"],
        rhs_batch=rhs_batch,
        nets=nets_ns["_nets"],
        fgen_inputs=fgen_inputs,
        nets_point=namespace["_nets"],
        segment_sources=list(ctx.segment_sources),
        ensemble=ctx.ensemble,
        nets_ensemble=nets_batch if ctx.ensemble_constants else None,
        nets_members=nets_members,
        nets_batch=nets_batch,
        batch_source=batch_source,
        shared_nets=shared,
        modes=ctx.constants.get("_lock"),
    )
    _classify_time(compiled, drivers)
    return compiled


def _code(source: str, board: Board):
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


def _initial_conditions(board, states, resolver, graph):
    ic_numbers: dict[int, float] = {}
    ic_nets: dict[int, str] = {}
    state_outputs = {el.output for el in states}
    for i, el in enumerate(states):
        net, value = resolver.net_or_number(el, "ic")
        if net is None:
            ic_numbers[i] = value
            continue
        depends = (nx.ancestors(graph, net) | {net}) & state_outputs
        if depends:
            owners = ", ".join(sorted(e.designator for e in states if e.output in depends))
            raise BoardError(
                f"IC of {el.designator} comes from net {net!r}, which depends on integrator outputs "
                f"({owners}); in IC mode it must come from the references through pots",
                el.location,
            )
        ic_nets[i] = net
    return ic_numbers, ic_nets


def _generate_batch(body: list[str], derivs: list[str], net_names: list[str], names: dict[str, str], rhs_body=None) -> str:
    """``_rhs_batch(t, y)`` and ``_nets_batch(t, x)`` for one instant and a batch of members
    (``rhs_body``: the right-hand side's own lines, if they are not ``body``: analogsim.compile.fold)."""
    all_nets = ", ".join(names[n] for n in net_names)
    lines = ["def _nets_batch(t, x):", *body, f"    return ({all_nets},)", ""]
    lines += ["def _rhs_batch(t, y):", "    x = y.reshape(_N, -1)", *(body if rhs_body is None else rhs_body), "    _d = _empty(x.shape)"]
    lines += [f"    _d[{i}] = {d}" for i, d in enumerate(derivs)]
    lines += ["    return _d.reshape(-1)", ""]
    return "\n".join(lines).replace("_N,", f"{max(len(derivs), 1)},")


def _generate(body: list[str], derivs: list[str], net_names: list[str], names: dict[str, str], folded=None) -> str:
    """``_nets``, ``_rhs`` and ``_rhs_batch``; ``folded``: (lines, rates) of a folded ``_rhs`` (analogsim.compile.fold)."""
    all_nets = ", ".join(names[n] for n in net_names)
    lines = ["def _nets(t, x):", *body, f"    return ({all_nets},)", ""]
    rhs_body, rates = folded if folded is not None else (body, derivs)
    # one state: the values as Python floats, whose arithmetic costs a fraction of numpy scalars
    lines += ["def _rhs(t, x):", "    x = x.tolist()", *rhs_body, f"    return _array([{', '.join(rates)}])", ""]
    lines += ["def _rhs_batch(t, y):", "    x = y.reshape(_N, -1)", *body, "    _d = _empty(x.shape)"]
    lines += [f"    _d[{i}] = {d}" for i, d in enumerate(derivs)]
    lines += ["    return _d.reshape(-1)", ""]
    return "\n".join(lines).replace("_N,", f"{max(len(derivs), 1)},")


def _ops_of(board: Board, drivers, freeze) -> int:
    """Array operations of the element-by-element right-hand side (to compare with a folded one)."""
    ops = 0
    for el in board.elements:
        if el.output in freeze or ELEMENTS[el.kind].linear is None:
            ops += 0 if ELEMENTS[el.kind].integrates or el.output in freeze else 1
            continue
        n = len(el.inputs) if el.kind != "pot" else 1
        ops += max(n - 1, 0) + sum(1 for i in el.inputs if i.gain != 1.0) + (0 if el.kind in ("pot", "ref") else 1)
        ops += 1 if el.kind == "pot" else 0
    return ops


def swept_and_derived(board: Board, swept) -> set[str]:
    """The swept params and the board params computed from them (in order: each sees the ones before)."""
    depends = set(swept)
    for p in board.params:
        if p.expr.names & depends:
            depends.add(p.name)
    return depends


def _swept_settings(el: Element, resolver, depends: set[str]) -> list[str]:
    """The settings of ``el`` whose formula names a param of ``depends`` (a setting that is
    not a formula counts: it is taken as varying rather than guessed)."""
    from ..expr import parse_expr

    rule = ELEMENTS[el.kind]
    out = []
    for key, text in el.params:
        spec = rule.param_spec(key)
        if spec is not None and spec.kind in ("table", "name"):
            continue
        if spec is not None and spec.kind == "net-or-expr" and text in resolver.nets:
            continue  # a net: an edge of the signal graph
        try:
            if parse_expr(text, el.location).names & depends:
                out.append(key)
        except AnalogsimError:
            out.append(key)
    return out


#: The settings a sweep gives each member its own value of (pots through the batch
#: right-hand side, integrator ICs through the members' initial state).
SWEPT_SETTINGS = {("pot", "k"), ("int", "ic")}


def _member_varying(board: Board, drivers, freeze, per_member: set[str], swept: set[str], resolver) -> set[str]:
    """The nets whose value may differ between the members of a sweep or an ensemble.

    A net varies if its element is a source of variation -- its code names a
    per-member constant (``per_member``: a swept pot, a noise generator of an
    ensemble), or one of its settings names a swept param (directly or through
    the board params computed from it: an integrator's IC, which the sweep
    gives each member, and any other setting, however the code uses it) -- or
    if one of its inputs varies, through integrators too (an IC taken from a
    net counts as an input).  A frozen net varies only if it is held at one value per member (a sweep of it).
    """

    depends = swept_and_derived(board, swept)

    def names_swept(el: Element) -> bool:
        return bool(_swept_settings(el, resolver, depends))

    root = ("members",)  # not a net name: the common origin of every variation
    graph = nx.DiGraph()
    graph.add_node(root)
    for el in board.elements:
        graph.add_node(el.output)
        if el.output in freeze:
            if el.designator in per_member:  # held at one value per member
                graph.add_edge(root, el.output)
            continue
        for inp in el.inputs:
            graph.add_edge(inp.net, el.output)
        if ELEMENTS[el.kind].integrates:
            net, _ = resolver.net_or_number(el, "ic")
            if net is not None:
                graph.add_edge(net, el.output)
        if el.designator in per_member or (depends and names_swept(el)):
            graph.add_edge(root, el.output)
    return {net for net in nx.descendants(graph, root) if net in drivers}


def _namespace(constants: dict[str, object], clip: float | None, batch: bool) -> dict[str, object]:
    ns: dict[str, object] = {"__builtins__": {}, "_array": np.array, "_empty": np.empty}
    ns.update(constants)
    if clip is not None:
        lim = float(clip)

        def clip_one(v):
            return lim if v > lim else (-lim if v < -lim else v)

        def sat_one(s, d):
            # a saturated integrator stops charging until its input reverses
            return 0.0 if (s >= lim and d > 0) or (s <= -lim and d < 0) else d

        if batch:
            # a net the same for every member is one float in the batch code of a sweep or an ensemble
            def clip_batch(v):
                return clip_one(v) if isinstance(v, float) else np.clip(v, -lim, lim)

            def sat_batch(s, d):
                if isinstance(s, float) and isinstance(d, float):
                    return sat_one(s, d)
                return np.where(((s >= lim) & (d > 0)) | ((s <= -lim) & (d < 0)), 0.0, d)

            ns["_clip"], ns["_sat"] = clip_batch, sat_batch
        else:
            ns["_clip"], ns["_sat"] = clip_one, sat_one
    return ns


def _classify_time(compiled: CompiledBoard, drivers: dict[str, Element]) -> None:
    """Mark nets that are constant or affine in machine time (time bases and
    what linear elements make of them), and the constant rates of integrators."""
    CONST, AFFINE, OTHER = 0, 1, 2
    kind: dict[str, int] = {}

    def rule(net: str):
        # the classification of one net; it yields the nets it needs and receives their kinds
        el = drivers[net]
        if net in compiled.freeze or el.kind == "ref":
            return CONST
        if el.kind == "int":
            for i in el.inputs:
                if (yield i.net) != CONST:
                    return OTHER
            return AFFINE
        if el.kind in ("sum", "inv", "pot"):
            result = CONST
            for i in el.inputs:
                result = max(result, (yield i.net))
            return result
        if el.kind == "mul":
            a = yield el.inputs[0].net
            b = yield el.inputs[1].net
            return max(a, b) if min(a, b) == CONST else OTHER
        if el.kind == "fgen":
            return CONST if (yield el.inputs[0].net) == CONST else OTHER
        return OTHER

    def classify(root: str) -> int:
        # depth first with an explicit stack: integrator chains may be thousands long
        if root in kind:
            return kind[root]
        kind[root] = OTHER  # provisional; breaks cycles through integrators
        stack = [(root, rule(root))]
        answer = None
        while stack:
            net, steps = stack[-1]
            try:
                need = steps.send(answer)
            except StopIteration as done:
                kind[net] = done.value
                answer = done.value
                stack.pop()
                continue
            if need in kind:
                answer = kind[need]
            else:
                kind[need] = OTHER
                stack.append((need, rule(need)))
                answer = None
        return kind[root]

    for net in compiled.net_names:
        classify(net)
    compiled.affine_nets = {k for k, n in enumerate(compiled.net_names) if kind[n] == AFFINE}
    rates = np.zeros(compiled.n_states)
    x = compiled.initial_state()
    dx = compiled.rhs(0.0, x)
    for i, el in enumerate(compiled.state_elements):
        if kind[el.output] == AFFINE and el.output not in compiled.freeze:
            rates[i] = dx[i]
    compiled.rates = rates
