"""``plan_many``: many start/goal pairs on one prepared map, the colonies in one compiled program.

The map is loaded and its legal-move mask computed once; every query shares them. For a
colony the queries are the runs of one batched call (:func:`tgaco_jax.batch.runner.run_chunk`:
``lax.map`` one run after the other on a CPU, chunked under the memory budget), so the
program compiles once for all of them and a query's result is bit for bit what
:func:`tgaco_jax.plan` gives for it alone. TGACO-plus gets one geodesic field per distinct
query (start and goal). The exact planners run one query after the other on the shared mask.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .api import prepare_world
from .errors import InputError
from .params import ColonyParams, Config, check_seed, resolve
from .planners import checked, get_planner
from .problem import Problem
from .result import PlanResult
from .world import World, check_cell

__all__ = ["plan_many"]


def _cells(occ: np.ndarray, cells, what: str) -> np.ndarray:
    a = np.asarray(cells)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{what} must be a list of (x, y, z) cells, got shape {a.shape}")
    return np.stack([check_cell(occ, c, what=f"{what}[{i}]") for i, c in enumerate(a)])


def _seeds(seeds, n: int) -> np.ndarray:
    if isinstance(seeds, int | np.integer) and not isinstance(seeds, bool):
        return np.full(n, check_seed(seeds), np.int64)
    out = [check_seed(s, where=f"seeds[{i}]") for i, s in enumerate(seeds)]
    if len(out) != n:
        raise InputError(f"seeds: {len(out)} seeds for {n} queries; give one seed or one per query")
    return np.asarray(out, np.int64)


def plan_many(
    map_spec,
    starts,
    goals,
    *,
    algorithm: str = "tgaco",
    params: Mapping[str, Any] | ColonyParams | None = None,
    config: Config | Mapping[str, Any] | None = None,
    problem: Problem | Mapping[str, Any] | None = None,
    seeds: int | Sequence[int] = 0,
    rule: str | None = None,
    memory_budget_mb: float | None = None,
    devices=None,
    width: int | None = None,
    progress: bool = False,
) -> list[PlanResult]:
    """Plan every ``(starts[i], goals[i])`` on one map; result ``i`` equals
    ``plan(map_spec, starts[i], goals[i], seed=seeds[i], ...)``.

    Args:
      map_spec: as for :func:`tgaco_jax.plan`.
      starts, goals: ``int[N, 3]`` cells, each inside the map and free.
      seeds: one seed for every query, or one per query.
      memory_budget_mb: the memory of one batched call (default: the memory available).
      devices, width: as for :func:`tgaco_jax.sweep` (the queries are the batch).
      progress: a progress bar over the queries.
      algorithm, params, config, problem, rule: as for :func:`tgaco_jax.plan`.
    """
    planner = get_planner(algorithm)
    colony = planner.kind == "colony"
    cfg, colony_params, prob = resolve(algorithm if colony else "tgaco", params, config, problem)
    t0 = time.perf_counter()
    md, world = _base_world(map_spec, starts, goals, rule)
    s = _cells(world.occupancy, starts, "starts")
    g = _cells(world.occupancy, goals, "goals")
    if len(s) != len(g) or len(s) == 0:
        raise InputError(
            f"starts and goals must be equally long and not empty ({len(s)}, {len(g)})"
        )
    prepare_s = time.perf_counter() - t0
    worlds = [world._replace(start=a, goal=b) for a, b in zip(s, g, strict=True)]
    seed_arr = _seeds(seeds, len(s))
    bar = _bar(progress, len(s), algorithm)
    if colony:
        results = _colonies(
            algorithm,
            worlds,
            cfg,
            colony_params,
            prob,
            seed_arr,
            memory_budget_mb,
            devices,
            width,
            bar,
        )
    else:
        results = []
        for w in worlds:
            results.append(planner.plan(w, prob, memory_budget_mb=memory_budget_mb))
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    out = []
    for w, r in zip(worlds, results, strict=True):
        r = checked(planner, r, w, prob)
        r.extras.setdefault("map", md.name)
        r.extras.setdefault("times", {}).update(prepare_s=prepare_s / len(worlds))
        out.append(r)
    return out


def _base_world(map_spec, starts, goals, rule) -> tuple[Any, World]:
    """The map prepared once (its legal-move mask), with the first query's endpoints."""
    a, b = np.asarray(starts), np.asarray(goals)
    if a.ndim != 2 or b.ndim != 2 or not len(a) or not len(b):
        raise InputError("starts and goals must be non-empty lists of (x, y, z) cells")
    return prepare_world(map_spec, a[0], b[0], rule)


def _bar(progress: bool, n: int, algorithm: str):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=n, unit="query", desc=algorithm, dynamic_ncols=True)


#: The most queries one device runs in one call of plan_many (a progress bar step).
MAX_CHUNK = 16


def stable_chunk(per_device: int, width: int) -> int:
    """Queries per device and call: the next power of two of ``per_device``, at most
    :data:`MAX_CHUNK` (and a multiple of ``width``). The calls then have one of a few sizes,
    each compiled once, whatever the number of queries; a short last call is padded."""
    c = min(MAX_CHUNK, 1 << max(per_device - 1, 0).bit_length())
    return -(-c // width) * width


def _colonies(algorithm, worlds, cfg, colony_params, prob, seeds, budget_mb, devices, width, bar):
    """The colony queries as the runs of batched calls on the shared map."""
    import jax

    from .batch.plan import plan_chunks
    from .batch.runner import chunk_results, run_chunk
    from .engine.colony import device_world
    from .memory import available_bytes
    from .params import params_to_dict
    from .planners.colony import check_colony_memory, world_geo

    shape = worlds[0].occupancy.shape
    check_colony_memory(shape, cfg, budget_mb)
    # TGACO-plus: one field per distinct (start, goal), each what plan() makes for its query
    # (a field reaches GEO_RADIUS times its start's distance, so one per goal would not do)
    ends = [tuple(int(v) for v in (*w.start, *w.goal)) for w in worlds]
    distinct = list(dict.fromkeys(ends))
    t_geo = time.perf_counter()
    geos = [
        world_geo(worlds[ends.index(k)], cfg, [float(colony_params.geodesic)]) for k in distinct
    ]
    t_geo = time.perf_counter() - t_geo
    jnp = jax.numpy
    one = device_world(worlds[0], None)
    dev = one._replace(legal=one.legal[None], start=one.start[None], goal=one.goal[None])
    if geos[0] is not None:  # float32[G, N], G = the distinct queries
        dev = dev._replace(geo=jnp.stack([jnp.asarray(x).reshape(-1) for x in geos]))
    geo_idx = np.array([distinct.index(k) for k in ends], np.int32)
    full = {**params_to_dict(colony_params), **prob.to_dict()}
    sets = [full] * len(worlds)
    devices = list(devices or jax.devices())
    budget = (available_bytes() / 2**20) if budget_mb is None else budget_mb
    chunk, width = plan_chunks(
        shape, cfg, len(worlds), budget_mb=budget, devices=devices, width=width, target_chunks=None
    )
    if width > 0:  # calls of a few fixed sizes, so another number of queries compiles nothing new
        chunk = len(devices) * stable_chunk(chunk // len(devices), width)
    starts = np.stack([w.start for w in worlds])
    ends = np.stack([w.goal for w in worlds])
    results: list[PlanResult] = []
    for lo in range(0, len(worlds), chunk):
        hi = min(lo + chunk, len(worlds))
        out, cs, dt, tr = run_chunk(
            dev,
            sets,
            seeds,
            lo,
            chunk,
            cfg,
            devices,
            width,
            map_idx=np.zeros(len(worlds), np.int32),
            starts=starts,
            goals=ends,
            geo_idx=geo_idx,
        )
        for j, w in enumerate(worlds[lo:hi]):
            out_j = jax.tree.map(lambda a, j=j: a[j : j + 1], out)
            r = chunk_results(algorithm, out_j, w, cfg, [prob], runtime_s=dt / (hi - lo))[0]
            r.compile_s = cs if j == 0 else 0.0
            r.extras["traces"] = tr if j == 0 else 0
            r.extras["times"] = {
                "geodesic_s": t_geo / len(worlds),
                "compile_s": r.compile_s,
                "run_s": r.runtime_s,
            }
            results.append(r)
        if bar is not None:
            bar.update(hi - lo)
    return results
