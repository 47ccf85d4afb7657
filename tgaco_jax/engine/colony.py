"""The colony as ``init`` / ``step`` / ``run``: iterations of walks and pheromone updates.

:func:`make_colony` ``(config, size) -> Colony`` assembles a colony once (the optax way:
resolve the plug-ins and the sizes once, return functions):

* ``colony.init(key, world, problem, params) -> ColonyState``;
* ``colony.step(world, problem, params)`` returns ``step(state) -> (state, IterStats)``, one
  iteration: walk the colony, score, best-so-far, evaporation and deposit;
* ``colony.run(key, world, problem, params)`` is ``lax.scan(step)`` over ``config.n_iters``
  iterations; the per-iteration :class:`IterStats` are the scan's output;
* ``colony.memory``: the bytes one run carries (:class:`ColonyMemory`).

:func:`init`, :func:`colony_step` and :func:`run` are the same with the config as the last
argument. It is the one engine behind TGACO, classic ACO and TGACO-plus; what differs are
the static plug-ins of :func:`~tgaco_jax.engine.plugins.plugins_for` (heuristic, pheromone
layout, deposit rule, deadlock policy, bias) and the config's sizes. Random draws are
a function of (key, iteration, ant, step) only: iteration ``t`` walks with
``fold_in(key, t)`` and ant ``a`` with ``fold_in(·, a)`` (:func:`~.walk.walk_uniforms`), so
the chunk size, a sweep's width and the number of devices cannot change a result.

A :class:`ColonyWorld` is padded to its size class (:mod:`~tgaco_jax.sizes`) with the
map's dimensions as data, so one program (and one persistent-cache entry) serves every map
of the class, with the bits a program of the map's own size would give.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..params import ColonyParams, Config
from ..problem import ProblemArrays
from ..sizes import SizeClass, class_buffer, size_of
from .acs import deposited_update
from .ant import EXHAUSTED, FAILED, REACHED, AntState, init_ant, make_tables, reset_ants
from .choice import make_choice
from .paths import path_distance, turns_angle
from .pheromone import TauState, deposit_paths, init_tau, store_capacity, tau_bytes, use_log_table
from .plugins import Plugins, plugins_for
from .postopt import shortcut_colony
from .walk import walk_colony, walk_colony_lockstep

__all__ = [
    "Colony",
    "ColonyMemory",
    "make_colony",
    "ColonyWorld",
    "ColonyState",
    "IterStats",
    "ColonyOutput",
    "init",
    "colony_step",
    "run",
    "device_world",
    "pad_cells",
    "for_config",
    "walk_budget",
    "uses_log_table",
]


@functools.partial(
    jax.tree_util.register_dataclass,
    data_fields=["legal", "dims", "start", "goal", "geo"],
    meta_fields=["steps"],
)
@dataclasses.dataclass(frozen=True)
class ColonyWorld:
    """The world as the engine sees it: JAX arrays padded to a size class
    (:mod:`~tgaco_jax.sizes`), the map's own dimensions as data.

    ``steps`` is static (part of the pytree's structure): the walk's stack capacity, the size
    class of the default budget ``4·(X + Y + Z)``. A leading axis on every array field is
    a stack of maps of one class (a batch)."""

    legal: jax.Array  # uint32[C], legal-move bits of the map's flat cells, 0 past them
    dims: jax.Array  # int32[3], the map's (X, Y, Z): flat cell (x·Y + y)·Z + z
    start: jax.Array  # int32[3]
    goal: jax.Array  # int32[3]
    geo: Any = None  # float32[C] geodesic distance to the goal (TGACO-plus), or None
    steps: int = dataclasses.field(kw_only=True)  # static: the stack capacity of the class

    @property
    def size(self) -> SizeClass:
        """The static sizes of the programs that run on this world."""
        return SizeClass(int(self.legal.shape[-1]), self.steps)

    def _replace(self, **changes) -> ColonyWorld:
        return dataclasses.replace(self, **changes)


class ColonyState(NamedTuple):
    """What one iteration hands to the next."""

    key: jax.Array  # the run's key; iteration t uses fold_in(key, t)
    t: jax.Array  # int32[], the iteration about to run
    tau: TauState  # the pheromone: store float32[N] (node) or [N, 26] (edge), factor g
    ants: AntState  # the colony at the start, bitsets cleared (leading ant axis)
    best_f: jax.Array  # float32[], best-so-far cost (inf until an ant succeeds)
    best_cells: jax.Array  # int32[S+1], flat cells of the best path
    best_moves: jax.Array  # int32[S+1], the moves that entered them
    best_depth: jax.Array  # int32[], the best path is best_cells[:best_depth+1]
    bounds: jax.Array  # float32[2], (τ_min, τ_max) the walks read τ with (engine/bounds.py)
    since: jax.Array  # int32[], iterations since the best-so-far path last improved


class IterStats(NamedTuple):
    """The figures of one iteration (``run`` stacks them: one entry per iteration)."""

    best_objective: jax.Array  # float32[], best-so-far cost after the iteration
    iter_best_objective: jax.Array  # float32[], the iteration's best cost
    mean_objective: jax.Array  # float32[], mean cost of the successful ants (inf if none)
    success_rate: jax.Array  # float32[], share of ants that reached the goal
    stuck_rate: jax.Array  # float32[], share of ants stuck in a dead end (no way back)
    exhausted_rate: jax.Array  # float32[], share of ants that ran out of the step budget
    ant_steps: jax.Array  # float32[], steps walked by all ants


class ColonyOutput(NamedTuple):
    """What a run returns. ``history`` arrays have one entry per iteration."""

    best_cells: jax.Array  # int32[S+1], flat cells of the best path; valid up to best_depth
    best_depth: jax.Array  # int32[]
    best_objective: jax.Array  # float32[], inf when no ant ever succeeded
    history: dict  # str -> float32[n_iters], the fields of IterStats
    useful_steps: jax.Array  # float32[], ant-steps of walking ants, summed over the run


def pad_cells(x, cells: int, dtype) -> jax.Array:
    """A map's per-cell array, flattened and padded with zeros to ``cells`` (the buffer
    behind it as it is when it was made in its size class: ``sizes.zeros_in_class``)."""
    x = np.asarray(x, dtype)
    whole = class_buffer(x, cells)
    if whole is not None:
        return jnp.asarray(whole)
    flat = np.ravel(x)
    out = np.zeros((cells,), dtype)
    out[: flat.size] = flat
    return jnp.asarray(out)


def device_world(world, geo=None) -> ColonyWorld:
    """Move a :class:`~tgaco_jax.world.World` (NumPy) to the engine's JAX arrays, padded to
    its size class (:func:`~tgaco_jax.sizes.size_of`)."""
    size = size_of(world.legal.shape)
    return ColonyWorld(
        legal=pad_cells(world.legal, size.cells, np.uint32),
        dims=jnp.asarray(world.legal.shape, jnp.int32),
        start=jnp.asarray(world.start, jnp.int32),
        goal=jnp.asarray(world.goal, jnp.int32),
        geo=None if geo is None else pad_cells(geo, size.cells, np.float32),
        steps=size.steps,
    )


class ColonyMemory(NamedTuple):
    """The device bytes of one colony run, by what they grow with (an upper estimate)."""

    per_ant: int  # bitsets, stacks, draws, the deposit's entries, the deadlock's marks
    per_iter: int  # the per-iteration statistics (scan outputs) and their copy
    fixed: int  # the pheromone store and the best path

    def total(self, n_ants: int, n_iters: int) -> int:
        return n_ants * self.per_ant + n_iters * self.per_iter + self.fixed


@dataclasses.dataclass(frozen=True)
class Colony:
    """A colony assembled once for a config and a size class (:func:`make_colony`): its
    plug-ins and sizes, and the functions that run it."""

    config: Config
    size: SizeClass
    plugins: Plugins
    n_steps: int  # the stack capacity of a walk (config.max_steps when set)
    capacity: int  # rows of the slotted edge store (0: dense)
    log_table: bool  # the walks read log τ from a table computed once an iteration
    memory: ColonyMemory

    def init(self, key, world: ColonyWorld, problem: ProblemArrays, params: ColonyParams):
        """The state before the first iteration: τ0 everywhere, no best path yet."""
        return _init(self, key, world, problem, params)

    def step(self, world, problem, params, *, with_ants: bool = False):
        """``step(state) -> (state, IterStats)``: one iteration (see :func:`colony_step`)."""
        return _step(self, world, problem, params, with_ants=with_ants)

    def run(self, key, world, problem, params) -> ColonyOutput:
        """``config.n_iters`` iterations, ``lax.scan(step)`` (see :func:`run`)."""
        return _run(self, key, world, problem, params)


def _memory(plugins: Plugins, n: int, n_steps: int, cap: int) -> ColonyMemory:
    words = (n + 31) // 32
    bit_words, extra = plugins.deadlock.words
    # bitset; path, move and entered stacks; draws; the deposit's index and amount; turn
    # classes; scalars; the deadlock plug-in's marks
    per_ant = 4 * ((1 + bit_words) * words + 8 * (n_steps + 1) + 16 + extra)
    fixed = tau_bytes(plugins.pheromone, n, cap) + 4 * 2 * (n_steps + 1)
    # a while loop keeps an input and an output
    return ColonyMemory(2 * per_ant, 2 * 4 * 8, 2 * fixed)


def make_colony(config: Config, size: SizeClass) -> Colony:
    """The colony of ``config`` on the maps of a size class (:class:`SizeClass`, of a world:
    ``world.size``, of a map shape: :func:`~tgaco_jax.sizes.size_of`): its plug-ins
    resolved and its sizes computed once, and the functions that run it (pure and
    jittable; ``config`` static)."""
    size = SizeClass(int(size[0]), int(size[1]))
    if size.steps < 1 and config.max_steps <= 0:
        raise ValueError(
            f"a colony needs a stack: size class {tuple(size)} has no steps and config.max_steps "
            "is 0 (build the world with device_world, or give steps=)"
        )
    plugins = plugins_for(config)
    n = size.cells
    n_steps = int(config.max_steps) if config.max_steps > 0 else size.steps
    cap = store_capacity(plugins.pheromone, n, config.n_iters, config.n_ants, n_steps)
    # the walk's length, as max(shape) would say it: the class's cube side, or a twelfth of
    # its stack for an elongated map (a cube's stack is 12 sides)
    side = max(round(n ** (1.0 / 3.0)), n_steps // 12)
    log_table = use_log_table(plugins.pheromone, cap + 1 if cap else n, config.n_ants, (side,))
    if plugins.local.active or config.evaporation == "deposited":
        # ACS's updates write single entries of a store read as it is (engine/acs.py)
        cap, log_table = 0, False
    return Colony(config, size, plugins, n_steps, cap, log_table, _memory(plugins, n, n_steps, cap))


def for_config(world: ColonyWorld, config: Config) -> ColonyWorld:
    """``world`` as the programs of ``config`` take it: with ``config.max_steps`` set, the
    stack is that many steps whatever the map, so the world's own stack class is dropped
    (``steps = 0``) and maps of one cell class share one program."""
    return world._replace(steps=0) if config.max_steps > 0 and world.steps else world


def _colony(world: ColonyWorld, config: Config) -> Colony:
    return make_colony(config, world.size)


def walk_budget(config: Config, dims) -> jax.Array:
    """The walk's step budget on a map of ``dims`` (data): :meth:`Config.steps_for`."""
    if config.max_steps > 0:
        return jnp.int32(config.max_steps)
    return (4 * jnp.sum(jnp.asarray(dims, jnp.int32))).astype(jnp.int32)


def uses_log_table(world: ColonyWorld, config: Config) -> bool:
    """Whether this colony's walks read ``log τ`` from a table computed once an iteration
    (:func:`~tgaco_jax.engine.pheromone.use_log_table`: the small maps)."""
    return _colony(world, config).log_table


def _first_ant(world: ColonyWorld, c: Colony) -> AntState:
    return init_ant(world.start, world.dims, c.n_steps, c.plugins.deadlock, c.size.cells)


def _init(c: Colony, key, world: ColonyWorld, problem: ProblemArrays, params: ColonyParams):
    ant0 = _first_ant(world, c)
    return ColonyState(
        key=key,
        t=jnp.int32(0),
        tau=init_tau(c.plugins.pheromone, c.size.cells, params.tau0, c.capacity),
        ants=jax.tree.map(lambda x: jnp.broadcast_to(x, (c.config.n_ants,) + x.shape), ant0),
        best_f=jnp.float32(jnp.inf),
        best_cells=ant0.stack,
        best_moves=ant0.moves,
        best_depth=jnp.int32(0),
        bounds=jnp.stack([jnp.float32(params.tau_min), jnp.float32(params.tau_max)]),
        since=jnp.int32(0),
    )


def init(
    key, world: ColonyWorld, problem: ProblemArrays, params: ColonyParams, config: Config
) -> ColonyState:
    """The state before the first iteration: τ0 everywhere, no best path yet."""
    return _colony(world, config).init(key, world, problem, params)


def _ordered_sum(x):
    """``Σ x`` over the ant axis, one ant after the other: the same bits in every layout (a
    reduction's order is XLA's to choose and differs between a plan, a vmap and a device)."""
    return jax.lax.scan(lambda c, v: (c + v, None), jnp.float32(0.0), x)[0]


def _update_best(s: ColonyState, ants: AntState, f):
    k = jnp.argmin(f)
    better = f[k] < s.best_f
    return s._replace(
        since=jnp.where(better, 0, s.since + 1),
        best_f=jnp.where(better, f[k], s.best_f),
        best_cells=jnp.where(better, ants.stack[k], s.best_cells),
        best_moves=jnp.where(better, ants.moves[k], s.best_moves),
        best_depth=jnp.where(better, ants.depth[k], s.best_depth),
    )


def _stats(c: Colony, s: ColonyState, ants: AntState, ok, f) -> IterStats:
    n_ok = jnp.sum(ok)
    total = _ordered_sum(jnp.where(ok, f, 0.0))
    mean_f = jnp.where(n_ok > 0, total / jnp.maximum(n_ok, 1), jnp.inf)
    return IterStats(
        best_objective=s.best_f,
        iter_best_objective=jnp.min(f),
        mean_objective=jnp.asarray(mean_f, jnp.float32),
        success_rate=jnp.asarray(n_ok / c.config.n_ants, jnp.float32),
        stuck_rate=jnp.mean((ants.status == FAILED).astype(jnp.float32)),
        exhausted_rate=jnp.mean((ants.status == EXHAUSTED).astype(jnp.float32)),
        ant_steps=jnp.sum(ants.steps).astype(jnp.float32),
    )


def _deposit(c: Colony, s: ColonyState, ants: AntState, params, ok, f, n_early: int, bounds):
    """Eqs. (7), (10)-(11): evaporate, then deposit on every path the rule pays, clipped to
    ``bounds`` (τ_min, τ_max)."""
    amt, amt_best = c.plugins.deposit.amounts(s.t < n_early, params, f, ok, s.best_f)
    # ACS evaporates only where it deposits (engine/acs.py); every other colony, lazily all
    update = deposited_update if c.config.evaporation == "deposited" else deposit_paths
    return update(
        s.tau,
        c.plugins.pheromone.entries,
        (ants.stack, s.best_cells[None]),
        (ants.moves, s.best_moves[None]),
        jnp.concatenate([ants.depth, s.best_depth[None]], 0),
        jnp.concatenate([amt, jnp.reshape(amt_best, (1,))], 0),
        params.rho,
        bounds[0],
        bounds[1],
    )


def _restart(c: Colony, s: ColonyState, params, tau, bounds, first):
    """MMAS's restart (engine/bounds.py): every trail at τ_max, up to date, when the bounds
    plug-in says so after this iteration (a static no-op for the fixed bounds); ``first``:
    this iteration found the first path."""
    if not c.plugins.bounds.restarts:
        return tau, s.since
    go = c.plugins.bounds.restart(params, first, s.since, jnp.isfinite(s.best_f))

    def reset(tau):
        store = jnp.full_like(tau.store, bounds[1])
        return tau._replace(store=store, last=jnp.full_like(tau.last, tau.t))

    return jax.lax.cond(go, reset, lambda tau: tau, tau), jnp.where(go, 0, s.since)


def _step(
    c: Colony,
    world: ColonyWorld,
    problem: ProblemArrays,
    params: ColonyParams,
    *,
    with_ants: bool = False,
) -> Callable[[ColonyState], tuple[ColonyState, Any]]:
    config, plugins = c.config, c.plugins
    n_early = int(round(config.early_fraction * config.n_iters))
    tab = make_tables(
        world.legal,
        world.goal,
        problem,
        geo=world.geo,
        dims=world.dims,
        budget=walk_budget(config, world.dims),
    )
    choice = plugins.bias.prepare(make_choice(params, plugins), world)
    if config.evaporation == "deposited":  # no clock: τ is read as it is stored
        choice = choice._replace(log_keep=jnp.float32(0.0))
    ant0 = _first_ant(world, c)

    def step(s: ColonyState) -> tuple[ColonyState, Any]:
        key = jax.random.fold_in(s.key, s.t)
        # the walks read τ with the bounds of the last iteration (engine/bounds.py)
        ch = choice._replace(tau_min=s.bounds[0])
        if plugins.local.active:  # ACS: the walk updates τ as it goes (engine/acs.py)
            ants, tau = walk_colony_lockstep(
                key, s.ants, tab, ch, s.tau, plugins, c.n_steps, config.chunk
            )
            s = s._replace(tau=tau)
        else:
            ants = walk_colony(
                key, s.ants, tab, ch, s.tau, plugins, c.n_steps, config.chunk, c.log_table
            )
        if config.postopt:
            ants = shortcut_colony(ants, tab, problem, world.dims)
        ok = ants.status == REACHED
        cost = plugins.measure.cost(path_distance(ants.counts), turns_angle(ants.turns), problem)
        f = jnp.where(ok, cost, jnp.inf)
        first = ~jnp.isfinite(s.best_f)
        s = _update_best(s, ants, f)
        first = first & jnp.isfinite(s.best_f)
        bounds = plugins.bounds.limits(params, s.best_f, s.best_depth, s.bounds)
        tau = _deposit(c, s, ants, params, ok, f, n_early, bounds)
        tau, since = _restart(c, s, params, tau, bounds, first)
        stats = _stats(c, s, ants, ok, f)
        s = s._replace(
            t=s.t + 1,
            tau=tau,
            ants=reset_ants(ants, ant0, plugins.deadlock),
            bounds=bounds,
            since=since,
        )
        return s, ((stats, ants) if with_ants else stats)

    return step


def colony_step(
    world: ColonyWorld,
    problem: ProblemArrays,
    params: ColonyParams,
    config: Config,
    *,
    with_ants: bool = False,
) -> Callable[[ColonyState], tuple[ColonyState, Any]]:
    """``step(state) -> (state, IterStats)``: one iteration of the colony (jittable).

    ``with_ants``: ``step(state) -> (state, (IterStats, ants))``, also the iteration's walked
    ants (before they are sent back to the start): the paths that paid, for a test that
    checks the update against an independent one."""
    return _colony(world, config).step(world, problem, params, with_ants=with_ants)


def _run(c: Colony, key, world: ColonyWorld, problem: ProblemArrays, params: ColonyParams):
    step = _step(c, world, problem, params)
    s, stats = jax.lax.scan(
        lambda s, _: step(s), _init(c, key, world, problem, params), None, length=c.config.n_iters
    )
    return ColonyOutput(
        best_cells=s.best_cells,
        best_depth=s.best_depth,
        best_objective=s.best_f,
        history=stats._asdict(),
        useful_steps=jnp.sum(stats.ant_steps),
    )


def run(
    key, world: ColonyWorld, problem: ProblemArrays, params: ColonyParams, config: Config
) -> ColonyOutput:
    """Run a colony for ``config.n_iters`` iterations. Pure and jittable (``config`` static).

    Args:
      key: a ``jax.random.key``; iteration t walks with ``fold_in(key, t)``.
      world: :class:`ColonyWorld`.
      problem: the problem's float32 arrays (:meth:`~tgaco_jax.problem.Problem.device`).
      params: :class:`~tgaco_jax.params.ColonyParams` of float32 scalars.
      config: the static :class:`~tgaco_jax.params.Config`.
    """
    return _colony(world, config).run(key, world, problem, params)
