"""The colony planners (TGACO, classic ACO, TGACO-plus) as a convenient call with timing.

:func:`plan_colony` validates the inputs, compiles the engine once per (map shape, static
config) — keeping the compiled program in a cache so that a second call with other
dynamic parameters neither retraces nor recompiles — and turns the engine's output into a
:class:`~tgaco_jax.result.PlanResult` whose figures come from :mod:`tgaco_jax.metrics`.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Mapping
from typing import Any

import jax
import numpy as np

from ..engine.colony import ColonyOutput, device_world, run
from ..metrics import check_path
from ..params import Config, Params, config_from_dict, make_params, preset
from ..result import PlanResult, failed_result, result_from_path
from ..world import World

__all__ = [
    "COLONY_ALGORITHMS",
    "resolve",
    "compiled_run",
    "plan_colony",
    "output_path",
    "world_geo",
]

COLONY_ALGORITHMS = ("tgaco", "aco", "tgaco-plus")

_COMPILED: dict[tuple, Any] = {}
_MAX_COMPILED = 32
_MAP_CACHE: dict[tuple, Any] = {}  # (what, legal-mask digest, endpoints) -> per-map result


def _per_map(what: str, world: World, compute):
    """``compute()`` once per map and endpoints (a few kept): the geodesic field, and
    whether the goal is reachable at all (asked for every failed run of a sweep)."""
    key = (
        what,
        hashlib.sha1(np.ascontiguousarray(world.legal).view(np.uint8)).hexdigest(),
        tuple(int(v) for v in world.start),
        tuple(int(v) for v in world.goal),
    )
    if key not in _MAP_CACHE:
        if len(_MAP_CACHE) >= 16:
            _MAP_CACHE.pop(next(iter(_MAP_CACHE)))
        _MAP_CACHE[key] = compute()
    return _MAP_CACHE[key]


def resolve(
    algorithm: str,
    params: Mapping[str, Any] | Params | None = None,
    config: Config | Mapping[str, Any] | None = None,
) -> tuple[Config, Params]:
    """The static config and dynamic parameters of ``algorithm`` with the user's changes."""
    cfg, par = preset(algorithm)
    if isinstance(config, Config):
        cfg = config
    elif config:
        cfg = config_from_dict(config, base=cfg)
    if isinstance(params, Params):
        return cfg, make_params(params)
    merged = dict(par)
    merged.update(params or {})
    return cfg, make_params(merged)


def compiled_run(world_dev, params: Params, config: Config):
    """The compiled engine for this map shape and config: ``(executable, compile_s)``.

    ``compile_s`` is 0 when the executable came from the cache.
    """
    key = (
        config,
        tuple(world_dev.legal.shape),
        tuple(world_dev.geo.shape),
        jax.tree.structure(params),
        tuple(np.shape(x) for x in params),
    )
    exe = _COMPILED.get(key)
    if exe is not None:
        return exe, 0.0
    t0 = time.perf_counter()
    exe = (
        jax.jit(run, static_argnums=3).lower(jax.random.key(0), world_dev, params, config).compile()
    )
    if len(_COMPILED) >= _MAX_COMPILED:  # keep a few programs, not every one ever made
        _COMPILED.pop(next(iter(_COMPILED)))
    _COMPILED[key] = exe
    return exe, time.perf_counter() - t0


def world_geo(world: World, cfg: Config, geodesic_weights):
    """The geodesic field when ``cfg.geo_field`` (else None); a nonzero weight needs it."""
    if cfg.geo_field:
        from ..engine.geodesic import geodesic_field

        # waited for here, so that it is never part of a run's runtime_s
        return _per_map(
            "geo", world, lambda: jax.block_until_ready(geodesic_field(world.legal, world.goal))
        )
    if any(float(w) != 0.0 for w in np.ravel(geodesic_weights)):
        raise ValueError(
            "parameter 'geodesic' is nonzero but config.geo_field is false; set geo_field = true "
            "(a Config object is used as given: pass a dict of changes to keep an algorithm's preset)"
        )
    return None


def output_path(out: ColonyOutput, shape) -> np.ndarray:
    """The best path of an engine output as ``int[K, 3]`` (empty when none was found)."""
    if not np.isfinite(float(out.best_objective)):
        return np.zeros((0, 3), np.int64)
    d = int(out.best_depth)
    cells = np.asarray(out.best_cells)[: d + 1]
    return np.stack(np.unravel_index(cells, shape), axis=-1).astype(np.int64)


def plan_colony(
    world: World,
    *,
    algorithm: str = "tgaco",
    params: Mapping[str, Any] | Params | None = None,
    config: Config | Mapping[str, Any] | None = None,
    seed: int = 0,
    geo=None,
    weights: tuple[float, float] | None = None,
) -> PlanResult:
    """Plan with a colony algorithm on a prepared :class:`~tgaco_jax.world.World`.

    ``config``: a :class:`Config` is used as it is; a dict is merged into the algorithm's
    preset. ``weights``: the caller's exact (λ1, λ2) to score the returned path with (the
    engine runs in float32; by default the float32 values are used).
    """
    cfg, p = resolve(algorithm, params, config)
    geo = world_geo(world, cfg, [float(p.geodesic)]) if geo is None else geo
    dev = device_world(world, geo)
    exe, compile_s = compiled_run(dev, p, cfg)
    key = jax.random.key(int(seed))
    t0 = time.perf_counter()
    out = jax.block_until_ready(exe(key, dev, p))
    runtime_s = time.perf_counter() - t0
    return colony_result(
        algorithm, out, world, p, cfg, runtime_s=runtime_s, compile_s=compile_s, weights=weights
    )


def colony_result(
    algorithm: str,
    out: ColonyOutput,
    world: World,
    p: Params,
    cfg: Config,
    *,
    runtime_s=0.0,
    compile_s=0.0,
    weights: tuple[float, float] | None = None,
) -> PlanResult:
    """Turn one engine output into a checked :class:`PlanResult`."""
    hist = {k: np.asarray(v, dtype=np.float64) for k, v in out.history.items()}
    steps = float(out.useful_steps)
    extras = {
        "useful_ant_steps": steps,
        "ant_steps_per_s": steps / runtime_s if runtime_s > 0 else None,
        "n_ants": cfg.n_ants,
        "n_iters": cfg.n_iters,
        "max_steps": cfg.steps_for(world.occupancy.shape),
    }
    path = output_path(out, world.occupancy.shape)
    lam1, lam2 = weights if weights is not None else (float(p.lambda1), float(p.lambda2))
    if len(path) == 0:
        from ..maps.generators import reachable

        if not _per_map(
            "reachable",
            world,
            lambda: reachable(world.occupancy, world.start, world.goal, cfg.rule),
        ):
            why = f"the goal {tuple(int(v) for v in world.goal)} is not reachable from the start under rule {cfg.rule!r}"
        else:
            why = (
                f"no ant reached the goal in {cfg.n_iters} iterations x {cfg.n_ants} ants "
                f"(step budget {extras['max_steps']}); the turn/pitch/length limits may forbid every path"
            )
        return failed_result(
            algorithm, why, runtime_s=runtime_s, compile_s=compile_s, history=hist, extras=extras
        )
    problem = check_path(
        path,
        world.occupancy,
        world.start,
        world.goal,
        rule=cfg.rule,
        max_turn_deg=float(p.max_turn_deg),
        max_pitch_deg=float(p.max_pitch_deg),
        l_max=float(p.l_max),
    )
    if problem is not None:  # a bug in the engine, never a property of the input
        raise RuntimeError(f"{algorithm} returned an invalid path: {problem}")
    rate = hist["success_rate"]
    msg = (
        f"best of {cfg.n_iters} iterations x {cfg.n_ants} ants; "
        f"success rate {100 * rate.mean():.0f}% overall, {100 * rate[-1]:.0f}% in the last iteration"
    )
    return result_from_path(
        algorithm,
        path,
        lambda1=lam1,
        lambda2=lam2,
        runtime_s=runtime_s,
        compile_s=compile_s,
        message=msg,
        history=hist,
        extras=extras,
    )
