"""Batched parameter sweeps: every (parameter set × seed) run in one compiled, vmapped call.

``sweep`` compiles ``vmap(run)`` once per (map shape, config, chunk size), shards the batch
axis over ``jax.devices()`` (the CPU devices that ``--xla_force_host_platform_device_count``
makes, or GPUs), splits the batch into chunks that fit a memory budget, shows a progress
bar, writes each chunk's results atomically as soon as it finishes, and with
``resume=True`` skips the chunks already written.

Several hosts: start every host with ``jax.distributed.initialize(coordinator, n_hosts,
host_id)`` before anything else; ``jax.devices()`` then lists the devices of all hosts and
the same ``sweep`` call shards over them (each host must run the same call; the results
gathered on host 0 are written there).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .engine.colony import ColonyOutput, device_world, run
from .params import (
    PAPER_DEFAULTS,
    PARAM_RANGES,
    Config,
    Params,
    check_params,
    check_seed,
    config_from_dict,
    load_toml,
    make_params,
    preset,
)
from .planners.colony import COLONY_ALGORITHMS, colony_result, world_geo
from .provenance import environment, write_json_atomic
from .result import PlanResult

__all__ = [
    "SweepSpec",
    "SweepResult",
    "sweep",
    "run_batch",
    "load_sweep_config",
    "run_memory_bytes",
    "DEFAULT_BUDGET_MB",
    "TRACE_COUNT",
]

#: Default memory budget of one chunk, MiB (all devices together).
DEFAULT_BUDGET_MB = 2048
TRACE_COUNT = {"sweep": 0}


def run_memory_bytes(shape, config: Config) -> int:
    """An upper estimate of the device memory of one run (one parameter set × one seed).

    Counts the colony's carried state (blocked bitsets, path stacks), the pheromone, the
    best path and the history, each twice (a while loop keeps an input and an output copy).
    """
    n = int(np.prod(shape))
    s = config.steps_for(shape)
    words = (n + 31) // 32
    ant = 4 * (words + 2 * (s + 1) + 16)
    tau = 4 * n * (26 if config.pheromone == "edge" else 1)
    best = 4 * 2 * (s + 1)
    hist = 4 * 8 * config.n_iters
    return 2 * (config.n_ants * ant + tau + best + hist)


@dataclass
class SweepSpec:
    """A sweep: one map, one static config, a list of parameter sets, a list of seeds."""

    name: str
    map: str
    config: Config
    param_sets: list[dict[str, float]]  # full parameter dicts, one per set
    labels: list[str]  # one per set, e.g. "alpha=2"
    seeds: list[int]
    algorithm: str = "tgaco"
    start: list[int] | None = None
    goal: list[int] | None = None
    meta: dict[str, Any] = field(default_factory=dict)  # axis of each set, description, ...

    @property
    def n_runs(self) -> int:
        return len(self.param_sets) * len(self.seeds)

    def fingerprint(self, world=None) -> str:
        """A digest of everything a run's result depends on (with ``world``: the map itself,
        its endpoints and the corner rule, so that an edited map is a different sweep)."""
        d = {
            "map": self.map,
            "start": self.start,
            "goal": self.goal,
            "algorithm": self.algorithm,
            "config": self.config.__dict__,
            "param_sets": self.param_sets,
            "seeds": self.seeds,
        }
        h = hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode())
        if world is not None:
            h.update(np.packbits(np.asarray(world.occupancy, bool)).tobytes())
            h.update(
                json.dumps(
                    [
                        list(np.shape(world.occupancy)),
                        np.asarray(world.start).tolist(),
                        np.asarray(world.goal).tolist(),
                    ]
                ).encode()
            )
        return h.hexdigest()[:16]


@dataclass
class SweepResult:
    """Every run of a sweep, in order (parameter set major, seed minor)."""

    spec: SweepSpec
    results: list[PlanResult]  # one per run
    set_index: np.ndarray  # int[B], which parameter set
    seeds: np.ndarray  # int[B]
    compile_s: float
    runtime_s: float
    n_chunks: int
    chunk_size: int
    n_devices: int

    def column(self, name: str) -> np.ndarray:
        """``float[B]`` of a result field (``objective``, ``distance``, ``turns``, ...)."""
        return np.array([float(getattr(r, name)) for r in self.results])

    def summary(self) -> list[dict[str, Any]]:
        """Per parameter set: mean ± std over seeds of the metrics of successful runs."""
        out = []
        for i, label in enumerate(self.spec.labels):
            rs = [r for r, k in zip(self.results, self.set_index, strict=True) if k == i]
            ok = [r for r in rs if r.success]
            row: dict[str, Any] = {
                "set": i,
                "label": label,
                "runs": len(rs),
                "success_rate": len(ok) / len(rs),
            }
            for name in ("distance", "total_angle_deg", "turns", "objective"):
                v = np.array([float(getattr(r, name)) for r in ok])
                row[name + "_mean"] = float(v.mean()) if len(v) else math.inf
                row[name + "_std"] = float(v.std(ddof=1)) if len(v) > 1 else 0.0
            row.update(self.spec.meta.get("set_meta", [{}] * len(self.spec.labels))[i])
            out.append(row)
        return out


# ---------------------------------------------------------------- sweep configs


def _axis_values(name: str, vals, where: str) -> list[float]:
    if name not in PARAM_RANGES:
        raise ValueError(
            f"{where}: axis {name!r} is not a parameter; allowed: {', '.join(PARAM_RANGES)}"
        )
    if not isinstance(vals, list | tuple) or len(vals) == 0:
        raise ValueError(f"{where}: axis {name!r} is empty; give a non-empty list of values")
    check_params({name: list(vals)}, where=f"{where}: axis {name!r}")
    return [float(v) for v in vals]


def build_param_sets(
    base: Mapping[str, float],
    axes: Mapping[str, Sequence[float]],
    mode: str,
    *,
    where: str = "sweep",
):
    """Parameter sets from a base and axes: ``one-at-a-time`` (like Table 1) or ``grid``.

    Returns ``(param_sets, labels, set_meta)``.
    """
    check_params(base, where=f"{where}: base")
    if not axes:
        raise ValueError(f"{where}: no axes; give at least one axis, e.g. alpha = [1, 2]")
    ax = {k: _axis_values(k, v, where) for k, v in axes.items()}
    sets, labels, meta = [], [], []
    if mode == "one-at-a-time":
        for k, vals in ax.items():
            for v in vals:
                sets.append({**base, k: v})
                labels.append(f"{k}={v:g}")
                meta.append({"axis": k, "value": v})
    elif mode == "grid":
        keys = list(ax)
        for combo in itertools.product(*(ax[k] for k in keys)):
            sets.append({**base, **dict(zip(keys, combo, strict=True))})
            labels.append(",".join(f"{k}={v:g}" for k, v in zip(keys, combo, strict=True)))
            meta.append(dict(zip(keys, combo, strict=True)))
    else:
        raise ValueError(
            f"{where}: mode {mode!r} is not allowed; allowed: one-at-a-time, grid, cases"
        )
    return sets, labels, meta


def load_sweep_config(path: str | Path) -> SweepSpec:
    """Read a sweep TOML file (see ``configs/table1.toml``); every error names the file."""
    where = str(path)
    d = load_toml(path)
    allowed = {
        "name",
        "description",
        "map",
        "start",
        "goal",
        "algorithm",
        "mode",
        "seeds",
        "config",
        "base",
        "axes",
        "cases",
    }
    for k in d:
        if k not in allowed:
            raise ValueError(f"{where}: unknown key {k!r}; allowed: {', '.join(sorted(allowed))}")
    algorithm = d.get("algorithm", "tgaco")
    if algorithm not in COLONY_ALGORITHMS:
        raise ValueError(
            f"{where}: algorithm {algorithm!r} cannot be swept; allowed: {', '.join(COLONY_ALGORITHMS)}"
        )
    cfg0, par0 = preset(algorithm)
    cfg = config_from_dict(d.get("config", {}), where=f"{where} [config]", base=cfg0)
    base = {**PAPER_DEFAULTS, **par0}
    b = dict(d.get("base", {}))
    check_params(b, where=f"{where} [base]")
    base.update({k: float(v) for k, v in b.items()})
    mode = d.get("mode", "cases" if "cases" in d else "one-at-a-time")
    if mode == "cases":
        cases = d.get("cases")
        if not isinstance(cases, list) or not cases:
            raise ValueError(f"{where}: mode 'cases' needs a non-empty [[cases]] list")
        sets, labels, meta = [], [], []
        for i, c in enumerate(cases):
            c = dict(c)
            label = str(c.pop("name", f"case {i}"))
            check_params(c, where=f"{where} [[cases]] {label!r}")
            sets.append({**base, **{k: float(v) for k, v in c.items()}})
            labels.append(label)
            meta.append({"case": label})
    else:
        sets, labels, meta = build_param_sets(base, d.get("axes", {}), mode, where=where)
    seeds = d.get("seeds", 10)
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ValueError(
                f"{where}: seeds must be a positive count or a non-empty list, got {seeds}"
            )
        seeds = list(range(seeds))
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and s >= 0 for s in seeds)
    ):
        raise ValueError(
            f"{where}: seeds must be a positive count or a non-empty list of non-negative integers"
        )
    seeds = [check_seed(x, where=f"{where}: seeds") for x in seeds]
    return SweepSpec(
        name=str(d.get("name", Path(path).stem)),
        map=str(d.get("map", "paper-20")),
        config=cfg,
        param_sets=sets,
        labels=labels,
        seeds=seeds,
        algorithm=algorithm,
        start=d.get("start"),
        goal=d.get("goal"),
        meta={"description": d.get("description", ""), "mode": mode, "set_meta": meta},
    )


# ---------------------------------------------------------------- the batched call


def default_width(devices) -> int:
    """How many runs one device advances in lockstep (``vmap`` width) by default.

    On a CPU a wider ``vmap`` buys nothing (a lane-step costs the same at 50 lanes as at
    5000) and lockstep makes every run wait for the batch's slowest walk, so each CPU
    device runs its runs one after the other (width 1). An accelerator wants all of them
    at once (width 0 = the whole chunk).
    """
    return 1 if all(d.platform == "cpu" for d in devices) else 0


def _device_runs(keys, params, map_idx, valid, worlds, config: Config, width: int):
    """The runs of one device: ``lax.map`` over them, ``width`` at a time in a ``vmap``.

    ``worlds`` is a stack of maps of one shape (``legal uint32[M, X, Y, Z]``); run ``i``
    plans on map ``map_idx[i]`` (a single map is used as it is, never copied per run).
    ``valid bool[n]`` marks the padding of the last chunk; with width 1 a padded slot is
    skipped by a ``lax.cond`` and costs nothing.
    """
    TRACE_COUNT["sweep"] += 1
    n = keys.shape[0]
    single = worlds.legal.shape[0] == 1

    def one_run(k, p, m):
        w = jax.tree.map(lambda a: a[0] if single else a[m], worlds)
        return run(k, w, p, config)

    def one(kpmv):
        k, p, m, v = kpmv
        out_shape = jax.eval_shape(one_run, k, p, m)
        zeros = jax.tree.map(lambda a: jnp.zeros(a.shape, a.dtype), out_shape)
        return jax.lax.cond(v, lambda: one_run(k, p, m), lambda: zeros)

    if width == 0 or width >= n:
        return jax.vmap(one_run)(keys, params, map_idx)
    return jax.lax.map(one, (keys, params, map_idx, valid), batch_size=width if width > 1 else None)


_COMPILED: dict[tuple, Any] = {}
_MAX_COMPILED = 32


def run_batch(
    world_dev,
    keys,
    params: Params,
    config: Config,
    *,
    devices=None,
    width: int | None = None,
    valid=None,
    map_idx=None,
):
    """Run a batch of (key, params) pairs sharded over ``devices``: ``(output, compile_s)``.

    The batch axis is split over the devices with ``shard_map``; each device runs its share
    with :func:`_device_runs` (``width`` runs at a time, see :func:`default_width`). The
    batch size must be a multiple of the number of devices. With ``map_idx`` (``int[B]``)
    ``world_dev`` is a stack of maps of one shape (a leading map axis on every field) and
    run ``i`` plans on map ``map_idx[i]`` — several maps in one call, as a tune needs. One
    compilation per (map stack shape, config, batch size, devices, width).
    """
    devices = list(devices or jax.devices())
    width = default_width(devices) if width is None else int(width)
    b = keys.shape[0]
    if b % len(devices):
        raise ValueError(f"batch of {b} runs is not a multiple of {len(devices)} devices")
    if map_idx is None:
        world_dev = jax.tree.map(lambda a: a[None], world_dev)
        map_idx = np.zeros((b,), np.int32)
    mesh = jax.sharding.Mesh(np.array(devices), ("batch",))
    spec_b = jax.sharding.PartitionSpec("batch")
    spec_r = jax.sharding.PartitionSpec()
    shard_b = jax.sharding.NamedSharding(mesh, spec_b)
    valid = jnp.ones((b,), bool) if valid is None else jnp.asarray(valid, bool)
    valid = jax.device_put(valid, shard_b)
    keys = jax.device_put(keys, shard_b)
    params = jax.device_put(params, shard_b)
    map_idx = jax.device_put(jnp.asarray(map_idx, jnp.int32), shard_b)
    world_dev = jax.device_put(world_dev, jax.sharding.NamedSharding(mesh, spec_r))
    ck = (
        config,
        tuple(world_dev.legal.shape),
        tuple(world_dev.geo.shape),
        b,
        tuple(d.id for d in devices),
        width,
    )
    exe = _COMPILED.get(ck)
    compile_s = 0.0
    if exe is None:
        t0 = time.perf_counter()
        fn = jax.shard_map(
            lambda k, p, m, v, w: _device_runs(k, p, m, v, w, config, width),
            mesh=mesh,
            in_specs=(spec_b, spec_b, spec_b, spec_b, spec_r),
            out_specs=spec_b,
            check_vma=False,  # the worlds are replicated; the colony mixes them with per-run data
        )
        exe = jax.jit(fn).lower(keys, params, map_idx, valid, world_dev).compile()
        compile_s = time.perf_counter() - t0
        if len(_COMPILED) >= _MAX_COMPILED:  # keep a few programs, not every one ever made
            _COMPILED.pop(next(iter(_COMPILED)))
        _COMPILED[ck] = exe
    return jax.block_until_ready(exe(keys, params, map_idx, valid, world_dev)), compile_s


def _chunk_per_device(per_dev_total: int, width: int, target_chunks: int = 10) -> int:
    """Runs per device and chunk: about ``target_chunks`` chunks (progress and partial
    results), a multiple of ``width``."""
    c = max(1, -(-per_dev_total // target_chunks))
    return -(-c // width) * width


def _stack_params(sets: Sequence[Mapping[str, float]]) -> Params:
    cols = {k: np.array([s[k] for s in sets], np.float32) for k in Params._fields}
    return make_params(cols)


def _take(out: ColonyOutput, i: int) -> ColonyOutput:
    return jax.tree.map(lambda x: x[i], out)


def _run_record(r: PlanResult, set_i: int, seed: int) -> dict[str, Any]:
    d = r.to_dict()
    d.update(set=set_i, seed=seed)
    return d


def _record_result(d: Mapping[str, Any]) -> PlanResult:
    def num(v):
        return math.inf if v is None else float(v)

    return PlanResult(
        algorithm=d["algorithm"],
        success=bool(d["success"]),
        path=np.asarray(d["path"], dtype=np.int64).reshape(-1, 3),
        distance=num(d["distance"]),
        total_angle_deg=num(d["total_angle_deg"]),
        turns=int(d["turns"]),
        objective=num(d["objective"]),
        runtime_s=float(d["runtime_s"]),
        compile_s=float(d["compile_s"]),
        message=d["message"],
        history={k: np.array([num(x) for x in v]) for k, v in (d.get("history") or {}).items()},
        extras=d.get("extras", {}),
    )


def sweep(
    map_spec,
    start=None,
    goal=None,
    params_batch: Sequence[Mapping[str, float]] | SweepSpec | None = None,
    seeds: Sequence[int] = (0,),
    config: Config | None = None,
    *,
    algorithm: str = "tgaco",
    budget_mb: float = DEFAULT_BUDGET_MB,
    devices=None,
    width: int | None = None,
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    labels: Sequence[str] | None = None,
) -> SweepResult:
    """Run every (parameter set × seed) pair as one vmapped, jitted, sharded computation.

    Args:
      map_spec: as for :func:`tgaco_jax.plan` (name, file, ``MapData`` or array).
      start, goal: endpoints (default: the map's own).
      params_batch: a list of parameter dicts (missing keys take the algorithm's
        defaults), or a :class:`SweepSpec` (then ``seeds``/``config``/``algorithm``/map
        come from the spec).
      seeds: the seeds; every parameter set runs with every seed.
      config: the static config (default: the algorithm's).
      budget_mb: memory budget of one chunk (all devices together), MiB.
      devices: the devices to shard over (default ``jax.devices()``).
      width: runs one device advances in lockstep (a ``vmap``); 0 = the whole chunk;
        default :func:`default_width` (1 on CPUs, 0 on accelerators).
      out_dir: write ``manifest.json`` and one ``runs_LO_HI.json`` per chunk there.
      resume: reuse the runs already in ``out_dir`` (the sweep and the map must be the
        same; the chunking may differ) and run only the chunks with missing runs.
      progress: show a progress bar (runs done, runs/s, ETA).

    Each run's result equals ``plan(map, start, goal, params=set, config=config, seed=seed)``.
    """
    from .api import prepare_world

    if isinstance(params_batch, SweepSpec):
        spec = params_batch
    else:
        if algorithm not in COLONY_ALGORITHMS:
            raise ValueError(
                f"unknown colony algorithm {algorithm!r}; allowed: {', '.join(COLONY_ALGORITHMS)}"
            )
        cfg0, par0 = preset(algorithm)
        if not params_batch:
            raise ValueError("params_batch is empty; give at least one parameter set")
        sets = []
        for i, s in enumerate(params_batch):
            if isinstance(s, Params):
                s = {k: float(v) for k, v in s._asdict().items()}
            check_params(s, where=f"params_batch[{i}]")
            sets.append({**PAPER_DEFAULTS, **par0, **{k: float(v) for k, v in s.items()}})
        seeds = [check_seed(s, where="seeds") for s in seeds]
        if not seeds:
            raise ValueError("seeds must be a non-empty list of non-negative integers")
        if isinstance(config, Mapping):
            config = config_from_dict(config, base=cfg0)
        spec = SweepSpec(
            name="sweep",
            map=str(map_spec) if isinstance(map_spec, str | Path) else "array",
            config=config or cfg0,
            param_sets=sets,
            labels=list(labels) if labels else [f"set {i}" for i in range(len(sets))],
            seeds=list(seeds),
            algorithm=algorithm,
            start=None if start is None else [int(v) for v in np.asarray(start)],
            goal=None if goal is None else [int(v) for v in np.asarray(goal)],
        )
    cfg = spec.config
    md, world = prepare_world(
        map_spec if not isinstance(params_batch, SweepSpec) else spec.map,
        spec.start if start is None else start,
        spec.goal if goal is None else goal,
        cfg.rule,
    )
    geo = world_geo(world, cfg, [s["geodesic"] for s in spec.param_sets])
    dev_world = device_world(world, geo)

    devices = list(devices or jax.devices())
    nd = len(devices)
    per_run = run_memory_bytes(world.occupancy.shape, cfg)
    if not (isinstance(budget_mb, int | float) and math.isfinite(budget_mb) and budget_mb > 0):
        raise ValueError(f"budget_mb must be a finite positive number of MiB, got {budget_mb!r}")
    budget = float(budget_mb) * 2**20
    if per_run * nd > budget:
        raise ValueError(
            f"one run needs about {per_run / 2**20:.0f} MiB ({nd} device(s) run one each), more than the "
            f"budget of {budget_mb:g} MiB; raise the budget or lower n_ants"
        )
    n_runs = spec.n_runs
    width = default_width(devices) if width is None else int(width)
    if width < 0:
        raise ValueError(f"width must be >= 0 (0 = the whole chunk), got {width}")
    fit_per_dev = int(budget // (per_run * nd))  # runs that may be in flight on one device
    per_dev_total = -(-n_runs // nd)
    if width == 0:
        chunk = nd * min(fit_per_dev, per_dev_total)
    else:
        if width > fit_per_dev:
            raise ValueError(
                f"width {width} needs about {width * per_run * nd / 2**20:.0f} MiB, more than the budget of "
                f"{budget_mb:g} MiB; lower the width or raise the budget"
            )
        chunk = nd * _chunk_per_device(per_dev_total, width)
    n_chunks = -(-n_runs // chunk)

    set_idx = np.repeat(np.arange(len(spec.param_sets)), len(spec.seeds))
    run_seeds = np.tile(np.asarray(spec.seeds, np.int64), len(spec.param_sets))

    out_path = Path(out_dir) if out_dir is not None else None
    stored: dict[int, dict[str, Any]] = {}  # run index -> record, from earlier (interrupted) runs
    if out_path is not None:
        if out_path.exists() and not out_path.is_dir():
            raise ValueError(f"{out_path}: exists and is not a folder; choose another --out")
        manifest = out_path / "manifest.json"
        fp = spec.fingerprint(world)
        if manifest.exists():
            try:
                old = json.loads(manifest.read_text())
            except (json.JSONDecodeError, UnicodeDecodeError):
                raise ValueError(
                    f"{manifest}: not a readable sweep manifest; choose another --out"
                ) from None
            if old.get("fingerprint") != fp:
                raise ValueError(
                    f"{out_path}: holds a different sweep (fingerprint {old.get('fingerprint')}); choose another --out"
                )
            if not resume:
                raise ValueError(
                    f"{out_path}: already holds this sweep; pass --resume to continue it, or choose another --out"
                )
            for f in sorted(out_path.glob("runs_*.json")):
                doc = json.loads(f.read_text())
                for j, rec in enumerate(doc["runs"]):
                    i = int(doc["lo"]) + j
                    if (
                        i < n_runs
                        and rec.get("set") == int(set_idx[i])
                        and rec.get("seed") == int(run_seeds[i])
                    ):
                        stored[i] = rec
        else:
            write_json_atomic(
                manifest,
                {
                    "fingerprint": fp,
                    "name": spec.name,
                    "map": md.name,
                    "shape": list(world.occupancy.shape),
                    "start": [int(v) for v in world.start],
                    "goal": [int(v) for v in world.goal],
                    "algorithm": spec.algorithm,
                    "config": cfg.__dict__,
                    "param_sets": spec.param_sets,
                    "labels": spec.labels,
                    "seeds": spec.seeds,
                    "n_runs": n_runs,
                    "environment": environment(),
                },
            )
    done = {
        c
        for c in range(n_chunks)
        if all(i in stored for i in range(c * chunk, min((c + 1) * chunk, n_runs)))
    }

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n_runs, unit="run", desc=f"sweep {spec.name}", dynamic_ncols=True)
        bar.update(sum(min((c + 1) * chunk, n_runs) - c * chunk for c in done))

    records: list[dict[str, Any] | None] = [None] * n_runs
    for i, rec in stored.items():
        records[i] = rec
    compile_s = 0.0
    t_run = 0.0
    try:
        for c in range(n_chunks):
            if c in done:
                continue
            lo, hi = c * chunk, min((c + 1) * chunk, n_runs)
            idx = np.arange(lo, lo + chunk)
            valid = idx < n_runs
            idx = np.minimum(idx, n_runs - 1)  # pad the last chunk (skipped, see _device_runs)
            params = _stack_params([spec.param_sets[set_idx[i]] for i in idx])
            keys = jax.vmap(jax.random.key)(jnp.asarray(run_seeds[idx]))
            t0 = time.perf_counter()
            out, cs = run_batch(
                dev_world, keys, params, cfg, devices=devices, width=width, valid=valid
            )
            dt = time.perf_counter() - t0 - cs
            compile_s += cs
            t_run += dt
            host = jax.device_get(out)
            recs = []
            for j in range(hi - lo):
                i = lo + j
                p_i = jax.tree.map(lambda x, j=j: x[j], params)
                ps = spec.param_sets[set_idx[i]]
                r = colony_result(
                    spec.algorithm,
                    _take(host, j),
                    world,
                    p_i,
                    cfg,
                    runtime_s=dt / (hi - lo),
                    weights=(ps["lambda1"], ps["lambda2"]),
                )
                rec = _run_record(r, int(set_idx[i]), int(run_seeds[i]))
                records[i] = rec
                recs.append(rec)
            if out_path is not None:
                write_json_atomic(
                    out_path / f"runs_{lo:06d}_{hi:06d}.json", {"lo": lo, "hi": hi, "runs": recs}
                )
            if bar is not None:
                bar.update(hi - lo)
    finally:
        if bar is not None:
            bar.close()

    results = [_record_result(r) for r in records]  # type: ignore[arg-type]
    return SweepResult(
        spec=spec,
        results=results,
        set_index=set_idx,
        seeds=run_seeds,
        compile_s=compile_s,
        runtime_s=t_run,
        n_chunks=n_chunks,
        chunk_size=chunk,
        n_devices=nd,
    )


def summary_markdown(res: SweepResult) -> str:
    """A markdown table of :meth:`SweepResult.summary`."""
    lines = [
        "| set | runs | success | distance | total angle (deg) | turns | objective |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in res.summary():
        lines.append(
            f"| {row['label']} | {row['runs']} | {100 * row['success_rate']:.0f}% "
            f"| {row['distance_mean']:.2f} ± {row['distance_std']:.2f} "
            f"| {row['total_angle_deg_mean']:.1f} ± {row['total_angle_deg_std']:.1f} "
            f"| {row['turns_mean']:.1f} ± {row['turns_std']:.1f} "
            f"| {row['objective_mean']:.2f} ± {row['objective_std']:.2f} |"
        )
    return "\n".join(lines) + "\n"
