"""The batched call: many colony runs in one compiled, sharded program.

The only module of :mod:`tgaco_jax.batch` and :mod:`tgaco_jax.tune` that touches the
colony engine (:func:`tgaco_jax.engine.colony.run`, its device world and its output) and
the colony planner's conversion of its output
(:func:`~tgaco_jax.planners.colony.colony_result`): sweeps and tunes hand it host-side
parameter dicts and seeds and get host-side outputs and :class:`PlanResult`\\ s back.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..cache import ProgramCache, program_options, tree_key
from ..engine.colony import ColonyOutput, ColonyWorld, for_config, run
from ..errors import InputError
from ..params import ColonyParams, Config, make_colony_params, split_params
from ..planners.colony import colony_result
from ..problem import Problem, ProblemArrays, make_problem, stack_problems
from ..result import PlanResult
from ..serial import serial_kernels
from .plan import default_width

__all__ = [
    "RunParams",
    "RunSlot",
    "ColonyOutput",
    "ColonyWorld",
    "run_batch",
    "run_chunk",
    "chunk_results",
    "stack_worlds",
]


class RunParams(NamedTuple):
    """The dynamic inputs of a batch of runs: one problem and one set of colony parameters
    per run (float32 vectors with one entry per run)."""

    problem: ProblemArrays
    colony: ColonyParams


def run_params(sets: Sequence[Mapping[str, float]], *, where: str = "params") -> RunParams:
    """:class:`RunParams` from full flat parameter dicts (colony parameters and problem fields)."""
    split = [split_params(s) for s in sets]
    problems = [make_problem(p, where=where) for _, p in split]
    cols = {k: np.array([c[k] for c, _ in split], np.float32) for k in ColonyParams._fields}
    return RunParams(stack_problems(problems), make_colony_params(cols, where=where))


def problems_of(sets: Sequence[Mapping[str, float]], *, where: str = "params") -> list[Problem]:
    """The host :class:`Problem` of every full flat parameter dict (float64: results are
    scored with these)."""
    return [make_problem(split_params(s)[1], where=where) for s in sets]


def stack_worlds(devs: Sequence[ColonyWorld]) -> ColonyWorld:
    """Device worlds of one size class stacked on a leading map axis (for ``map_idx``)."""
    return jax.tree.map(lambda *a: jnp.stack(a), *devs)


class RunSlot(NamedTuple):
    """Where one run of a batch plans: its map and geodesic field in the stacked world, and its
    endpoints (several queries on one map share the map's arrays)."""

    map_idx: jax.Array  # int32[], the map of the stacked world
    geo_idx: jax.Array  # int32[], the geodesic field of the stack (its goal's)
    start: jax.Array  # int32[3]
    goal: jax.Array  # int32[3]


def _device_runs(keys, params, slots, valid, worlds, config: Config, width: int):
    """The runs of one device: ``lax.map`` over them, ``width`` at a time in a ``vmap``.

    ``worlds`` is a stack of maps of one size class (``legal uint32[M, C]``, ``dims
    int32[M, 3]``, ``geo float32[G, C]`` or None); run ``i`` plans on map ``slots.map_idx[i]`` with field
    ``slots.geo_idx[i]`` from ``slots.start[i]`` to ``slots.goal[i]`` (a single map or field
    is used as it is, never copied per run). ``valid bool[n]`` marks the padding of the last
    chunk; with width 1 a padded slot is skipped by a ``lax.cond`` and costs nothing.
    """
    n = keys.shape[0]
    single = worlds.legal.shape[0] == 1
    one_geo = worlds.geo is None or worlds.geo.shape[0] == 1

    def one_run(k, p, sl):
        legal = worlds.legal[0] if single else worlds.legal[sl.map_idx]
        geo = None if worlds.geo is None else worlds.geo[0 if one_geo else sl.geo_idx]
        dims = worlds.dims[0] if single else worlds.dims[sl.map_idx]
        world = ColonyWorld(legal, dims, sl.start, sl.goal, geo, steps=worlds.steps)
        return run(k, world, p.problem, p.colony, config)

    def one(kpsv):
        k, p, sl, v = kpsv
        out_shape = jax.eval_shape(one_run, k, p, sl)
        zeros = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), out_shape)
        return jax.lax.cond(v, lambda: one_run(k, p, sl), lambda: zeros)

    if width == 0 or width >= n:
        return jax.vmap(one_run)(keys, params, slots)
    return jax.lax.map(one, (keys, params, slots, valid), batch_size=width if width > 1 else None)


def _slots(world_dev, b: int, map_idx, starts, goals, geo_idx) -> RunSlot:
    """Every run's :class:`RunSlot`: by default its map's own endpoints and field."""
    m = np.zeros((b,), np.int32) if map_idx is None else np.asarray(map_idx, np.int32)
    s = np.asarray(world_dev.start)[m] if starts is None else np.asarray(starts, np.int32)
    g = np.asarray(world_dev.goal)[m] if goals is None else np.asarray(goals, np.int32)
    gi = m if geo_idx is None else np.asarray(geo_idx, np.int32)
    return RunSlot(*(jnp.asarray(x, jnp.int32) for x in (m, gi, s, g)))


_COMPILED = ProgramCache()


def clear_compiled() -> None:
    """Forget every batched program compiled in this process (the next call traces again)."""
    _COMPILED.clear()


def run_batch(
    world_dev,
    keys,
    params: RunParams,
    config: Config,
    *,
    devices=None,
    width: int | None = None,
    valid=None,
    map_idx=None,
    starts=None,
    goals=None,
    geo_idx=None,
):
    """Run a batch of (key, params) pairs sharded over ``devices``: ``(output, compile_s,
    traces)``; ``traces`` is how often the batched program was traced (0 when cached).

    ``starts``, ``goals`` (``int[B, 3]``) and ``geo_idx`` (``int[B]``, into a stack of
    geodesic fields ``world_dev.geo float32[G, N]``) plan many queries on one map; by default
    each run uses its map's own endpoints and field.

    The batch axis is split over the devices with ``shard_map``; each device runs its share
    with :func:`_device_runs` (``width`` runs at a time, see :func:`default_width`). The
    batch size must be a multiple of the number of devices. With ``map_idx`` (``int[B]``)
    ``world_dev`` is a stack of maps of one size class (a leading map axis on every field) and
    run ``i`` plans on map ``map_idx[i]`` — several maps in one call, as a tune needs. One
    compilation per (size class and stack depth, config, batch size, devices, width).
    """
    config = config.engine()  # host-only fields (the tube refinement) are no part of it
    world_dev = for_config(world_dev, config)
    devices = list(devices or jax.devices())
    width = default_width(devices) if width is None else int(width)
    b = keys.shape[0]
    if b % len(devices):
        raise InputError(f"batch of {b} runs is not a multiple of {len(devices)} devices")
    if map_idx is None:
        world_dev = jax.tree.map(lambda a: a[None], world_dev)
    slots = _slots(world_dev, b, map_idx, starts, goals, geo_idx)
    mesh = jax.sharding.Mesh(np.array(devices), ("batch",))
    spec_b = jax.sharding.PartitionSpec("batch")
    spec_r = jax.sharding.PartitionSpec()
    shard_b = jax.sharding.NamedSharding(mesh, spec_b)
    valid = jnp.ones((b,), bool) if valid is None else jnp.asarray(valid, bool)
    valid = jax.device_put(valid, shard_b)
    keys = jax.device_put(keys, shard_b)
    params = jax.device_put(params, shard_b)
    slots = jax.device_put(slots, shard_b)
    world_dev = jax.device_put(world_dev, jax.sharding.NamedSharding(mesh, spec_r))
    ck = (
        config,
        *tree_key(world_dev),
        b,
        tuple(d.id for d in devices),
        width,
    )
    exe = _COMPILED.get(ck)
    compile_s, traces = 0.0, 0
    if exe is None:
        t0 = time.perf_counter()
        exe, traces = _compile(
            mesh, devices, config, width, (keys, params, slots, valid, world_dev)
        )
        compile_s = time.perf_counter() - t0
        _COMPILED.put(ck, exe)
    out = jax.block_until_ready(exe(keys, params, slots, valid, world_dev))
    return out, compile_s, traces


def _compile(mesh, devices, config: Config, width: int, args: tuple):
    """The batched program: each device's share of the runs (:func:`_device_runs`) under a
    ``shard_map`` over the batch axis, compiled for one core a device; ``(executable, traces)``."""
    spec_b = jax.sharding.PartitionSpec("batch")
    spec_r = jax.sharding.PartitionSpec()
    traces = []

    def device_runs(k, p, m, v, w):
        traces.append(1)
        return _device_runs(k, p, m, v, w, config, width)

    fn = jax.shard_map(
        device_runs,
        mesh=mesh,
        in_specs=(spec_b, spec_b, spec_b, spec_b, spec_r),
        out_specs=spec_b,
        check_vma=False,  # the worlds are replicated; the colony mixes them with per-run data
    )
    with serial_kernels(devices):
        exe = jax.jit(fn).lower(*args).compile(program_options(devices))
    return exe, len(traces)


def run_chunk(
    world_dev,
    sets: Sequence[Mapping[str, float]],
    seeds,
    lo: int,
    size: int,
    config: Config,
    devices,
    width: int,
    *,
    map_idx=None,
    starts=None,
    goals=None,
    geo_idx=None,
    where: str = "params",
) -> tuple[ColonyOutput, float, float, int]:
    """Runs ``lo .. lo + size`` of a list (run ``i``: parameter dict ``sets[i]``, colony seed
    ``seeds[i]``, map ``map_idx[i]`` of a stacked ``world_dev``, optionally its own
    ``starts[i]``, ``goals[i]`` and geodesic field ``geo_idx[i]``) in one :func:`run_batch`.

    A chunk past the end of the list is padded with copies of its last run, which are
    skipped. Returns the host output of the real runs (the padding cut off), the call's
    compile and run seconds and its trace count.
    """
    n = len(sets)
    idx = np.arange(lo, lo + size)
    valid = idx < n
    idx = np.minimum(idx, n - 1)  # pad the last chunk (skipped, see _device_runs)
    params = run_params([sets[int(i)] for i in idx], where=where)
    keys = jax.vmap(jax.random.key)(jnp.asarray(np.asarray(seeds)[idx]))
    t0 = time.perf_counter()
    out, cs, traces = run_batch(
        world_dev,
        keys,
        params,
        config,
        devices=devices,
        width=width,
        valid=valid,
        map_idx=None if map_idx is None else np.asarray(map_idx, np.int32)[idx],
        starts=None if starts is None else np.asarray(starts, np.int32)[idx],
        goals=None if goals is None else np.asarray(goals, np.int32)[idx],
        geo_idx=None if geo_idx is None else np.asarray(geo_idx, np.int32)[idx],
    )
    dt = time.perf_counter() - t0 - cs
    host = jax.device_get(out)
    k = int(valid.sum())
    cut = jax.tree.map(lambda a: np.asarray(a)[:k], host)
    return cut, cs, dt, traces


def chunk_results(
    algorithm: str,
    out: ColonyOutput,
    world,
    config: Config,
    problems: Sequence[Problem],
    *,
    runtime_s: float,
) -> list[PlanResult]:
    """The :class:`PlanResult` of every run of a host output (run ``j`` scored with
    ``problems[j]``), each with ``runtime_s``."""
    results = []
    for j, prob in enumerate(problems):
        out_j = jax.tree.map(lambda x, j=j: x[j], out)
        results.append(colony_result(algorithm, out_j, world, prob, config, runtime_s=runtime_s))
    return results
