"""Scoring parameter sets on the map family: every run of an evaluation in batched calls."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import jax
import numpy as np

from ..batch.plan import DEFAULT_BUDGET_MB, plan_chunks
from ..batch.runner import ColonyOutput, run_chunk
from ..params import check_params
from .family import Family
from .spec import TuneSpec

__all__ = ["Evaluator", "evaluate", "scores"]


class Evaluator:
    """Every evaluation of a tune through one compiled program of ``chunk`` runs.

    The chunk is the ES step's batch (candidates × training maps × seeds, rounded up to
    the devices), so a step is one call; the grid and test evaluations are padded into
    chunks of the same size (padded slots are skipped), and the whole tune compiles once.
    With width 0 a chunk larger than the budget allows is cut to what fits (a step then
    takes several calls); the budget checks are :func:`tgaco_jax.batch.plan.plan_chunks`'.
    """

    def __init__(
        self, spec: TuneSpec, family: Family, *, budget_mb: float, devices=None, width=None
    ):
        self.spec, self.family = spec, family
        self.devices = list(devices or jax.devices())
        step_runs = (2 * spec.pairs + 1) * family.n_train * spec.seeds_per_map
        self.chunk, self.width = plan_chunks(
            spec.shape,
            spec.config,
            step_runs,
            budget_mb=budget_mb,
            devices=self.devices,
            width=width,
            target_chunks=None,  # a step is one call
        )
        self.compile_s = 0.0
        self.run_s = 0.0
        self.calls = 0
        self.traces = 0  # how often the batched program was traced (1: compiled once)

    def __call__(self, sets: Sequence[Mapping[str, float]], map_idx, seeds) -> ColonyOutput:
        """Run ``sets[i]`` on map ``map_idx[i]`` with colony seed ``seeds[i]`` (host output)."""
        map_idx = np.asarray(map_idx, np.int32)
        seeds = np.asarray(seeds, np.int64)
        outs = []
        for lo in range(0, len(sets), self.chunk):
            dev, cfg = self.family.dev, self.spec.config  # the stacked maps: run i on map_idx[i]
            out, cs, dt, tr = run_chunk(
                dev,
                sets,
                seeds,
                lo,
                self.chunk,
                cfg,
                self.devices,
                self.width,
                map_idx=map_idx,
                where="tune",
            )
            self.compile_s += cs
            self.run_s += dt
            self.calls += 1
            self.traces += tr
            outs.append(out)
        return jax.tree.map(lambda *a: np.concatenate(a), *outs)


def scores(f: np.ndarray, ref: np.ndarray, penalty: float) -> np.ndarray:
    """The score of every run: ``f / f_ref`` (Eq. 1 over the map's reference), or the penalty."""
    f = np.asarray(f, np.float64)
    return np.where(np.isfinite(f), f / ref, penalty)


def evaluate(
    spec: TuneSpec,
    family: Family,
    sets: Sequence[Mapping[str, float]],
    maps: Sequence[int] | np.ndarray,
    seeds: Sequence[int] | np.ndarray,
    *,
    evaluator: Evaluator | None = None,
    budget_mb: float = DEFAULT_BUDGET_MB,
) -> dict[str, np.ndarray]:
    """Every parameter set on every map (indices into ``family``) with every colony seed.

    Returns ``objective float[S, M, K]`` (inf = failure), ``score float[S, M, K]``
    (``f / f_ref`` or the penalty) and ``fitness float[S]`` (the mean score), for ``S``
    sets, ``M`` maps and ``K`` seeds — all runs in batched calls of one compiled program.
    """
    ev = evaluator or Evaluator(spec, family, budget_mb=budget_mb)
    S, M, K = len(sets), len(maps), len(seeds)
    for i, s in enumerate(sets):
        check_params(s, where=f"{spec.where}: set {i}")
    grid = np.meshgrid(np.arange(S), np.arange(M), np.arange(K), indexing="ij")
    si, mi, ki = (g.ravel() for g in grid)
    map_idx = np.asarray(maps, np.int32)
    out = ev([sets[int(i)] for i in si], map_idx[mi], np.asarray(seeds, np.int64)[ki])
    f = np.asarray(out.best_objective, np.float64).reshape(S, M, K)
    score = scores(f, family.ref[map_idx][None, :, None], spec.fail_penalty)
    return {"objective": f, "score": score, "fitness": score.mean(axis=(1, 2)), "output": out}
