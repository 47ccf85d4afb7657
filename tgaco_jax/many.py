"""``plan_many``: many start/goal pairs on one prepared map, the colonies in one compiled program.

The map is loaded and its legal-move mask computed once; every query shares them. For a
colony the queries are the runs of one batched call (:func:`tgaco_jax.batch.runner.run_chunk`:
``lax.map`` one run after the other on a CPU, chunked under the memory budget), so the
program compiles once for all of them and a query's result is bit for bit what
:func:`tgaco_jax.plan` gives for it alone. TGACO-plus gets each query's own geodesic
field (what ``plan`` makes for it), a chunk of them at a time. The exact planners run one query after the other on the shared mask.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .api import prepare_world, resolve_map
from .errors import InputError
from .memory import available_bytes
from .params import ColonyParams, Config, check_seed, params_to_dict, resolve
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
    executor: str = "local",
    address: str | None = None,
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
      executor, address: ``"ray"`` runs each chunk of colony queries as a Ray task (the
        optional ``cluster`` extra; see :mod:`tgaco_jax.batch.cluster`), with the same results.
      algorithm, params, config, problem, rule: as for :func:`tgaco_jax.plan`.
    """
    if executor not in ("local", "ray"):
        raise InputError(f"unknown executor {executor!r}; allowed: local, ray")
    planner = get_planner(algorithm)
    colony = planner.kind == "colony"
    if executor == "ray" and not colony:
        raise InputError(
            f"executor 'ray' runs chunks of colony queries; algorithm {algorithm!r} plans each "
            "query here: leave the executor at 'local'"
        )
    cfg, colony_params, prob = resolve(algorithm if colony else "tgaco", params, config, problem)
    t0 = time.perf_counter()
    md, world, s, g = _base_world(map_spec, starts, goals, rule)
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
            executor,
            address,
        )
    else:
        results = _exact(planner, worlds, prob, colony_params, cfg, seed_arr, memory_budget_mb, bar)
    if bar is not None:
        bar.close()
    out = []
    for w, r in zip(worlds, results, strict=True):
        r = checked(planner, r, w, prob)
        r.extras.setdefault("map", md.name)
        r.extras.setdefault("times", {}).update(prepare_s=prepare_s / len(worlds))
        out.append(r)
    return out


def _exact(planner, worlds, prob, params, cfg, seeds, budget_mb, bar) -> list[PlanResult]:
    """An exact planner on every query, one after the other, called with the one planner
    signature (as ``plan`` calls it)."""
    results = []
    for w, seed in zip(worlds, seeds, strict=True):
        results.append(
            planner.plan(
                w, prob, params=params, config=cfg, seed=int(seed), memory_budget_mb=budget_mb
            )
        )
        if bar is not None:
            bar.update(1)
    return results


def _base_world(map_spec, starts, goals, rule) -> tuple[Any, World, np.ndarray, np.ndarray]:
    """``(map data, world, starts, goals)``: every query checked against the map (inside,
    free, two different cells; named by its index), then the map prepared once (its
    legal-move mask) with the first query's endpoints."""
    try:
        a, b = np.asarray(starts), np.asarray(goals)
    except (ValueError, TypeError):  # ragged lists
        raise InputError(
            "starts and goals must be lists of (x, y, z) cells, three integers each"
        ) from None
    if a.ndim != 2 or b.ndim != 2 or not len(a) or not len(b):
        raise InputError("starts and goals must be non-empty lists of (x, y, z) cells")
    md = resolve_map(map_spec)
    s = _cells(md.occupancy, a, "starts")
    g = _cells(md.occupancy, b, "goals")
    if len(s) != len(g):
        raise InputError(f"starts and goals must be equally long ({len(s)}, {len(g)})")
    same = np.flatnonzero((s == g).all(axis=1))
    if len(same):
        i = int(same[0])
        raise InputError(
            f"query {i}: start and goal are the same cell {tuple(int(v) for v in s[i])}; "
            "a query needs two different cells"
        )
    # a World keeps its legal-move mask; anything else is prepared from the map loaded here
    md, world = prepare_world(map_spec if isinstance(map_spec, World) else md, s[0], g[0], rule)
    return md, world, s, g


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


@dataclass
class _Queries:
    """Colony queries ready to run a chunk at a time: host data only (a Ray task gets it)."""

    algorithm: str
    worlds: list  # one World a query (the shared map, its own endpoints)
    cfg: Config
    colony_params: ColonyParams
    prob: Problem
    seeds: np.ndarray
    chunk: int  # queries a call (a multiple of the devices)
    width: int


def query_chunk(q: _Queries, lo: int, devices, base) -> list[PlanResult]:
    """The results of queries ``lo .. lo + chunk`` in one batched call on ``devices``; ``base``
    is :func:`~tgaco_jax.world_device.shared_device_world`. TGACO-plus's fields are those of the chunk's own queries
    (what ``plan`` makes for each), stacked and padded to the chunk: every call has one shape."""
    import jax
    import jax.numpy as jnp

    # deferred: the batched runner loads JAX (only when a batch runs)
    from .batch.runner import chunk_results, run_chunk
    from .engine.colony import pad_cells
    from .world_device import world_geo

    n = len(q.worlds)
    hi = min(lo + q.chunk, n)
    t_geo = time.perf_counter()
    made = [
        world_geo(w, q.cfg, [float(q.colony_params.geodesic)], with_info=True)
        for w in q.worlds[lo:hi]
    ]
    geos, infos = [g for g, _ in made], [i for _, i in made]
    t_geo = time.perf_counter() - t_geo
    dev, geo_idx = base, np.zeros(n, np.int32)
    if geos[0] is not None:
        geos += [geos[-1]] * (q.chunk - len(geos))
        cells = base.size.cells
        dev = base._replace(geo=jnp.stack([pad_cells(x, cells, np.float32) for x in geos]))
        geo_idx[lo:hi] = np.arange(hi - lo)
    full = {**params_to_dict(q.colony_params), **q.prob.to_dict()}
    out, cs, dt, tr = run_chunk(
        dev,
        [full] * n,
        q.seeds,
        lo,
        q.chunk,
        q.cfg,
        devices,
        q.width,
        map_idx=np.zeros(n, np.int32),
        starts=np.stack([w.start for w in q.worlds]),
        goals=np.stack([w.goal for w in q.worlds]),
        geo_idx=geo_idx,
    )
    results = []
    for j, w in enumerate(q.worlds[lo:hi]):
        out_j = jax.tree.map(lambda a, j=j: a[j : j + 1], out)
        r = chunk_results(q.algorithm, out_j, w, q.cfg, [q.prob], runtime_s=dt / (hi - lo))[0]
        r.compile_s = cs if j == 0 else 0.0
        r.extras["traces"] = tr if j == 0 else 0
        if infos[j] is not None:
            r.extras["geodesic"] = infos[j].as_dict()
        own = r.extras.get("times", {})  # refine_s, when the path was refined
        r.extras["times"] = {  # run_s: the colony's share of the chunk; then its refinement
            "geodesic_s": t_geo / (hi - lo),
            "compile_s": r.compile_s,
            "run_s": r.runtime_s - own.get("refine_s", 0.0),
            **own,
        }
        results.append(r)
    return results


def _colonies(
    algorithm,
    worlds,
    cfg,
    colony_params,
    prob,
    seeds,
    budget_mb,
    devices,
    width,
    bar,
    executor="local",
    address=None,
):
    """The colony queries as the runs of batched calls on the shared map, a chunk at a time
    here or (``executor="ray"``) each chunk a Ray task."""
    import jax

    # deferred: the batched runner loads JAX (only when a batch runs)
    from .batch.plan import plan_chunks
    from .planners.colony import check_colony_memory

    shape = worlds[0].occupancy.shape
    check_colony_memory(shape, cfg, budget_mb)
    devices = list(devices or jax.devices())
    budget = (available_bytes() / 2**20) if budget_mb is None else budget_mb
    chunk, width = plan_chunks(
        shape, cfg, len(worlds), budget_mb=budget, devices=devices, width=width, target_chunks=None
    )
    if width > 0:  # calls of a few fixed sizes, so another number of queries compiles nothing new
        chunk = len(devices) * stable_chunk(chunk // len(devices), width)
    q = _Queries(algorithm, list(worlds), cfg, colony_params, prob, np.asarray(seeds), chunk, width)
    los = list(range(0, len(worlds), chunk))
    found: dict[int, list[PlanResult]] = {}

    def done(lo: int, results: list[PlanResult]) -> None:
        found[lo] = results
        if bar is not None:
            bar.update(len(results))

    if executor == "ray":
        # deferred: Ray's side of the batch (only for executor="ray")
        from .batch.cluster import on_ray

        on_ray(_ray_queries, q, los, done, address)
    else:
        from .world_device import shared_device_world  # JAX: loaded when a batch runs

        base = shared_device_world(q.worlds[0])
        for lo in los:
            done(lo, query_chunk(q, lo, devices, base))
    return [r for lo in los for r in found[lo]]


def _ray_queries(q: _Queries, lo: int):
    """A Ray task: the queries ``lo .. lo + chunk`` on this worker (the map's device arrays
    built once a worker process)."""
    # deferred: Ray's side of the batch (only for executor="ray")
    from .batch.cluster import devices_for, per_worker
    from .world_device import legal_digest, shared_device_world

    base = per_worker(
        ("queries", legal_digest(q.worlds[0].legal)), lambda: shared_device_world(q.worlds[0])
    )
    return (query_chunk(q, lo, devices_for(q.chunk), base),)
