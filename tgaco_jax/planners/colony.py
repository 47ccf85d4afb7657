"""The colony planners (TGACO, classic ACO, TGACO-plus) as a convenient call with timing.

:func:`plan_colony` validates the inputs, compiles the engine once per (map shape, static
config) — keeping the compiled program in a cache so that a second call with other
dynamic parameters neither retraces nor recompiles — and turns the engine's output into a
:class:`~tgaco_jax.result.PlanResult` whose figures come from :mod:`tgaco_jax.metrics`.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ..engine.colony import ColonyOutput, device_world, for_config
from ..errors import InputError, InputTypeError
from ..exact import ready
from ..memory import budget_bytes, check_memory, map_bytes, run_bytes
from ..params import ColonyParams, Config, resolve
from ..problem import Problem
from ..result import PlanResult, failed_result, result_from_path
from ..world import World
from ..world_device import world_geo
from .anytime import run_anytime
from .failure import failure_reason
from .programs import compiled_run
from .refine import refine

__all__ = [
    "COLONY_ALGORITHMS",
    "plan_colony",
    "colony_result",
    "output_path",
]

COLONY_ALGORITHMS = ("tgaco", "aco", "tgaco-plus")


def check_time_limit(time_limit) -> float | None:
    """``None`` (no limit) or a number of seconds > 0 (``inf``: no limit, in blocks)."""
    if time_limit is None:
        return None
    if isinstance(time_limit, bool) or not isinstance(
        time_limit, int | float | np.integer | np.floating
    ):
        raise InputTypeError(f"time_limit must be a number of seconds, got {time_limit!r}")
    if not float(time_limit) > 0:
        raise InputError(f"time_limit must be a number of seconds > 0, got {time_limit!r}")
    return float(time_limit)


def output_path(out: ColonyOutput, shape) -> np.ndarray:
    """The best path of an engine output as ``int[K, 3]`` (empty when none was found)."""
    if not np.isfinite(float(out.best_objective)):
        return np.zeros((0, 3), np.int64)
    d = int(out.best_depth)
    cells = np.asarray(out.best_cells)[: d + 1]
    return np.stack(np.unravel_index(cells, shape), axis=-1).astype(np.int64)


def plan_colony(
    world: World,
    problem: Problem | None = None,
    *,
    algorithm: str = "tgaco",
    params: Mapping[str, Any] | ColonyParams | None = None,
    config: Config | Mapping[str, Any] | None = None,
    seed: int = 0,
    geo=None,
    memory_budget_mb: float | None = None,
    key=None,
    time_limit: float | None = None,
) -> PlanResult:
    """Plan with a colony algorithm on a prepared :class:`~tgaco_jax.world.World`.

    ``problem``: the :class:`~tgaco_jax.problem.Problem` (default: the paper's); its float64
    values score the returned path, its float32 copy runs in the engine. ``params``: colony
    parameters (a dict may also hold problem fields, see :func:`~tgaco_jax.params.resolve`).
    ``config``: a :class:`Config` is used as it is; a dict is merged into the algorithm's
    preset. The world's corner rule is the rule. ``memory_budget_mb``: refuse (one
    ``InputError`` saying what fits) a run whose memory estimate exceeds it, before anything
    is compiled; default the memory available. ``key``: a ``jax.random.key`` to use instead
    of ``seed`` (a raw ``uint32[2]`` key is wrapped).

    ``time_limit``: seconds of run time (after compilation) for an anytime plan: blocks of
    iterations sized by the clock (:mod:`~tgaco_jax.planners.anytime`) run until the run is
    within max(5 %, 50 ms) of the limit or ``n_iters`` ran, and the best path of the
    iterations that ran is returned; ``extras["iterations_run"]`` says how many ran,
    ``extras["blocks"]`` the block lengths. The iterations are those of a full run, so a
    run stopped after ``k`` iterations returns what a run of ``k`` iterations found (with
    the early/late split of Eq. 11 placed as for ``n_iters``).
    """
    time_limit = check_time_limit(time_limit)
    cfg, p, prob = resolve(algorithm, params, config, problem)
    check_colony_memory(world.occupancy.shape, cfg, memory_budget_mb)
    # numba's compile or cache load of the field and the refinement: compile_s, not a phase
    loaded_s = ready(search=cfg.refine == "tube", field=cfg.geo_field)
    t_geo = time.perf_counter()
    geo_info = None
    if geo is None:
        geo, geo_info = world_geo(world, cfg, [float(p.geodesic)], with_info=True)
    t_geo = time.perf_counter() - t_geo
    dev = for_config(device_world(world, geo), cfg)
    key = jax.random.key(int(seed)) if key is None else run_key(key)
    done = cfg.n_iters
    if time_limit is None:
        exe, compile_s, traces = compiled_run(dev, prob.device(), p, cfg)
        t0 = time.perf_counter()
        out = jax.block_until_ready(exe(key, dev, prob.device(), p))
        runtime_s = time.perf_counter() - t0
    else:
        out, done, compile_s, traces, runtime_s, blocks = run_anytime(
            dev, prob.device(), p, cfg, key, time_limit
        )
    compile_s += loaded_s
    res = colony_result(
        algorithm, out, world, prob, cfg, runtime_s=runtime_s, compile_s=compile_s, iters=done
    )
    res.extras["traces"] = traces
    if geo_info is not None:
        res.extras["geodesic"] = geo_info.as_dict()
    if time_limit is not None:
        res.extras.update(time_limit_s=time_limit, iterations_run=done, blocks=blocks)
        if done < cfg.n_iters:
            res.message += (
                f"; stopped by the time limit of {time_limit:g} s after {done} of "
                f"{cfg.n_iters} iterations"
            )
    res.extras["times"] = {  # runtime_s = the colony's run + its tube refinement (refine_s)
        "geodesic_s": t_geo,
        "compile_s": compile_s,
        "run_s": runtime_s,
        **res.extras.get("times", {}),
    }
    return res


def run_key(key):
    """A typed ``jax.random`` key from ``key`` (typed, or raw ``uint32[2]``), else an error."""
    a = key if isinstance(key, jax.Array) else np.asarray(key)
    if jax.dtypes.issubdtype(a.dtype, jax.dtypes.prng_key):
        if a.shape != ():
            raise InputError(f"key must be one key (shape ()), got a batch of shape {a.shape}")
        return a
    if a.shape == (2,) and a.dtype == np.uint32:
        return jax.random.wrap_key_data(jnp.asarray(a))
    raise InputTypeError(
        f"key must be a jax.random.key(...) (or its raw uint32[2] data), got {a.dtype} {a.shape}"
    )


def check_colony_memory(shape, cfg: Config, memory_budget_mb: float | None) -> None:
    """Refuse a colony run (and its map's share) that does not fit the budget."""

    other = map_bytes(shape, geodesic=cfg.geo_field)
    check_memory(
        f"{cfg.n_ants} ants x {cfg.n_iters} iterations on a {'x'.join(map(str, shape))} map",
        run_bytes(shape, cfg) + other,
        budget_bytes(memory_budget_mb),
        explicit=memory_budget_mb is not None,
        shape=shape,
        config=cfg,
        other=other,
    )


def colony_result(
    algorithm: str,
    out: ColonyOutput,
    world: World,
    problem: Problem,
    cfg: Config,
    *,
    runtime_s=0.0,
    compile_s=0.0,
    iters: int | None = None,
) -> PlanResult:
    """Turn one engine output into a :class:`PlanResult` scored with ``problem`` (float64).

    ``iters``: the iterations that ran (a time-limited run), default ``cfg.n_iters``."""
    iters = cfg.n_iters if iters is None else iters
    hist = {k: np.asarray(v, dtype=np.float64) for k, v in out.history.items()}
    steps = float(out.useful_steps)
    max_steps = cfg.steps_for(world.occupancy.shape)
    extras = {
        "useful_ant_steps": steps,
        "ant_steps_per_s": steps / runtime_s if runtime_s > 0 else None,
        "n_ants": cfg.n_ants,
        "n_iters": cfg.n_iters,
        "max_steps": max_steps,
    }
    path = output_path(out, world.occupancy.shape)
    if len(path) == 0:
        why = failure_reason(world, cfg.replace(n_iters=iters), max_steps, hist, problem)
        return failed_result(
            algorithm, why, runtime_s=runtime_s, compile_s=compile_s, history=hist, extras=extras
        )
    rate = hist["success_rate"]
    msg = (
        f"best of {iters} iterations x {cfg.n_ants} ants; "
        f"success rate {100 * rate.mean():.0f}% overall, {100 * rate[-1]:.0f}% in the last iteration"
    )
    refine_s = 0.0
    if cfg.refine == "tube":
        path, info = refine(
            path,
            world.legal,
            problem,
            cfg.refine_radius,
            cfg.refine_rounds,
            cfg.refine_budget,
            cfg.refine_window,
        )
        refine_s = info["seconds"]
        extras["refine"] = info
        extras["times"] = {"refine_s": refine_s}  # the callers add the colony's own times
        msg += "; " + info["message"]
    return result_from_path(
        algorithm,
        path,
        problem=problem,
        runtime_s=runtime_s + refine_s,
        compile_s=compile_s,
        message=msg,
        history=hist,
        extras=extras,
    )
