"""The colony: an outer jitted ``lax.scan`` over iterations of walks and pheromone updates.

``run(key, world, params, config)`` is pure and jittable (``config`` static). It is the one
engine behind TGACO, classic ACO and TGACO-plus; what differs is a static switch of the
:class:`~tgaco_jax.params.Config` (heuristic, pheromone layout, deadlock policy, deposit
rule, post-optimisation).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..params import Config, Params
from . import pheromone as ph
from .geodesic import detour_excess
from .postopt import shortcut_colony
from .walk import (
    REACHED,
    AntState,
    init_ant,
    make_tables,
    path_angle,
    path_distance,
    walk_colony,
)

__all__ = ["ColonyWorld", "ColonyOutput", "run", "device_world", "TRACE_COUNT"]

#: Incremented every time :func:`run` is traced; tests use it to assert "compile once".
TRACE_COUNT = {"run": 0}


class ColonyWorld(NamedTuple):
    """The world as the engine sees it (JAX arrays)."""

    legal: jax.Array  # uint32[X, Y, Z], legal-move bits (see world.legal_move_mask)
    start: jax.Array  # int32[3]
    goal: jax.Array  # int32[3]
    geo: jax.Array  # float32[N] geodesic distance to the goal, or float32[1] when unused


class ColonyOutput(NamedTuple):
    """What a run returns. ``history`` arrays have one entry per iteration."""

    best_cells: jax.Array  # int32[S+1], flat cells of the best path; valid up to best_depth
    best_depth: jax.Array  # int32[]
    best_objective: jax.Array  # float32[], inf when no ant ever succeeded
    history: dict  # str -> float32[n_iters]
    useful_steps: jax.Array  # float32[], ant-steps of walking ants, summed over the run


def device_world(world, geo=None) -> ColonyWorld:
    """Move a :class:`~tgaco_jax.world.World` (NumPy) to the engine's JAX arrays."""
    return ColonyWorld(
        legal=jnp.asarray(world.legal, jnp.uint32),
        start=jnp.asarray(world.start, jnp.int32),
        goal=jnp.asarray(world.goal, jnp.int32),
        geo=jnp.zeros((1,), jnp.float32)
        if geo is None
        else jnp.asarray(geo, jnp.float32).reshape(-1),
    )


def _score(ants, params):
    """Eq. (1) for every ant: ``f = λ1·Σl + λ2·Σθ`` (inf for ants that did not reach the goal)."""
    dist = path_distance(ants.counts)
    ang = path_angle(ants.moves, ants.depth)
    f = params.lambda1 * dist + params.lambda2 * ang
    ok = ants.status == REACHED
    return jnp.where(ok, f, jnp.inf), ok


def run(key, world: ColonyWorld, params: Params, config: Config) -> ColonyOutput:
    """Run a colony for ``config.n_iters`` iterations. Pure and jittable (``config`` static).

    A ``lax.scan`` over iterations; each walks the colony (``walk_colony``: chunks of
    steps in a ``lax.while_loop`` that stops as soon as no ant is walking), then ends the
    iteration: score, best-so-far, evaporation and deposit, history.

    Args:
      key: a ``jax.random.key``; iteration t uses ``fold_in(key, t)``, chunk i of its walk
        ``fold_in(·, i)``.
      world: :class:`ColonyWorld`.
      params: :class:`~tgaco_jax.params.Params` of float32 scalars.
      config: the static :class:`~tgaco_jax.params.Config`.
    """
    TRACE_COUNT["run"] += 1
    shape = world.legal.shape
    n_cells = int(np.prod(shape))
    n_steps = config.steps_for(shape)
    n_iters = config.n_iters
    n_early = int(round(config.early_fraction * n_iters))
    tab = make_tables(world.legal, world.goal, params, heuristic=config.heuristic, geo=world.geo)
    if config.geo_field and config.geo_scale == "detour":
        # TGACO-plus: pull along the geodesic only as much as the obstacles bend the way
        excess = detour_excess(world.geo, world.start, world.goal, shape)
        tab = tab._replace(geodesic=tab.geodesic * excess)
    ant0 = init_ant(world.start, shape, n_steps)
    ants0 = jax.tree.map(lambda x: jnp.broadcast_to(x, (config.n_ants,) + x.shape), ant0)
    walk_kw = dict(
        heuristic=config.heuristic,
        pheromone=config.pheromone,
        deadlock=config.deadlock,
        n_steps=n_steps,
    )

    def end_iteration(s: _LoopState, ants: AntState, t) -> _LoopState:
        if config.postopt:
            ants = shortcut_colony(ants, tab, params, shape)
        f, ok = _score(ants, params)
        k = jnp.argmin(f)
        it_best = f[k]
        better = it_best < s.best_f
        best_f = jnp.where(better, it_best, s.best_f)
        best_cells = jnp.where(better, ants.stack[k], s.best_cells)
        best_moves = jnp.where(better, ants.moves[k], s.best_moves)
        best_depth = jnp.where(better, ants.depth[k], s.best_depth)

        tau = ph.evaporate(s.tau, params.rho)
        if config.deposit == "tgaco":
            amt, amt_best = ph.tgaco_amounts(t < n_early, params.q, f, ok, best_f)
            cells = jnp.concatenate([ants.stack, best_cells[None]], 0)
            moves = jnp.concatenate([ants.moves, best_moves[None]], 0)
            depth = jnp.concatenate([ants.depth, best_depth[None]], 0)
            amount = jnp.concatenate([amt, amt_best[None]], 0)
        else:  # ant_system, Eq. (7): every successful ant deposits Q / L_k
            cells, moves, depth = ants.stack, ants.moves, ants.depth
            amount = ph.deposit_amount(params.q, f, ok)
        if config.pheromone == "node":
            tau = ph.node_deposit(tau, cells, depth, amount)
        else:
            tau = ph.edge_deposit(tau, cells, moves, depth, amount)
        tau = ph.clip_tau(tau, params.tau_min, params.tau_max)

        n_ok = jnp.sum(ok)
        mean_f = jnp.where(n_ok > 0, jnp.sum(jnp.where(ok, f, 0.0)) / jnp.maximum(n_ok, 1), jnp.inf)
        row = {
            "best_objective": best_f,
            "iter_best_objective": it_best,
            "mean_objective": mean_f,
            "success_rate": n_ok / config.n_ants,
            "ant_steps": jnp.sum(ants.steps),
        }
        hist = {k2: s.hist[k2].at[t].set(jnp.asarray(v, jnp.float32)) for k2, v in row.items()}
        return _LoopState(tau, best_f, best_cells, best_moves, best_depth, hist)

    def iteration(s: _LoopState, t) -> tuple[_LoopState, None]:
        ants = walk_colony(
            jax.random.fold_in(key, t), ants0, tab, s.tau, chunk=config.chunk, **walk_kw
        )
        return end_iteration(s, ants, t), None

    init = _LoopState(
        tau=ph.init_tau(config.pheromone, n_cells, params.tau0),
        best_f=jnp.float32(jnp.inf),
        best_cells=ant0.stack,
        best_moves=ant0.moves,
        best_depth=jnp.int32(0),
        hist={k2: jnp.zeros((n_iters,), jnp.float32) for k2 in _HIST_KEYS},
    )
    s, _ = jax.lax.scan(iteration, init, jnp.arange(n_iters, dtype=jnp.int32))
    return ColonyOutput(
        best_cells=s.best_cells,
        best_depth=s.best_depth,
        best_objective=s.best_f,
        history=s.hist,
        useful_steps=jnp.sum(s.hist["ant_steps"]),
    )


_HIST_KEYS = (
    "best_objective",
    "iter_best_objective",
    "mean_objective",
    "success_rate",
    "ant_steps",
)


class _LoopState(NamedTuple):
    tau: jax.Array  # float32[N] (node) or float32[N, 26] (edge)
    best_f: jax.Array  # float32[], best-so-far objective
    best_cells: jax.Array  # int32[S+1]
    best_moves: jax.Array  # int32[S+1]
    best_depth: jax.Array  # int32[]
    hist: dict  # str -> float32[n_iters]
