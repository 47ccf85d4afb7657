"""The colony's iterations against an independent pheromone update (NumPy, float64, eager).

Each iteration the engine's own walked ants (``colony_step(..., with_ants=True)``) are
scored on the host, and the reference applies the paper's update to a dense τ: evaporate
every entry by (1 − ρ), then deposit — Eq. (11) for TGACO (early iterations: the best-so-far
path only, ``Q / f_best``; later: every successful ant, ``Q / f_k``; node pheromone) and
Eq. (7) for classic ACO (every successful ant, ``Q / L_k`` on the edges it used). The
engine's τ (lazy evaporation, slotted store) must equal it after every iteration; a swapped
phase, a deposit of ``Q·L_k``, or a frozen τ fails here.
"""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest
from _maps import BLOCK_SHAPE, block_world

from tgaco_jax.engine.ant import EXHAUSTED, FAILED, REACHED
from tgaco_jax.engine.colony import colony_step, device_world, init
from tgaco_jax.engine.pheromone import true_tau
from tgaco_jax.metrics import path_metrics
from tgaco_jax.params import resolve
from tgaco_jax.problem import Problem
from tgaco_jax.sizes import size_of

SHAPE = BLOCK_SHAPE


_world = block_world


def _flat_to_cells(flat):
    return np.stack(np.unravel_index(np.asarray(flat), SHAPE), axis=-1)


def _sequence(algorithm: str, n_iters: int, early_fraction: float):
    world = _world()
    cfg, p, prob = resolve(
        algorithm,
        {"rho": 0.3, "q": 10.0, "tau0": 1.0},
        {"n_ants": 12, "n_iters": n_iters, "early_fraction": early_fraction},
    )
    dev = device_world(world)
    pd = prob.device()
    step = jax.jit(colony_step(dev, pd, p, cfg, with_ants=True))
    s = init(jax.random.key(5), dev, pd, p, cfg)
    return world, cfg, p, prob, step, s


def _check_stats(stats, ants, fs, best_f):
    """The iteration's figures from its own ants: best so far, iteration best, mean f of the
    successful ants, the shares reaching, stuck and out of steps, the steps walked."""
    status = np.asarray(ants.status)
    n = len(status)
    assert float(stats.best_objective) == pytest.approx(best_f, rel=1e-5)
    if fs:
        assert float(stats.iter_best_objective) == pytest.approx(min(fs), rel=1e-5)
        assert float(stats.mean_objective) == pytest.approx(np.mean(fs), rel=1e-5)
    else:
        assert math.isinf(float(stats.mean_objective))
    assert float(stats.success_rate) == pytest.approx(np.mean(status == REACHED))
    assert float(stats.stuck_rate) == pytest.approx(np.mean(status == FAILED))
    assert float(stats.exhausted_rate) == pytest.approx(np.mean(status == EXHAUSTED))
    assert float(stats.ant_steps) == int(np.asarray(ants.steps).sum())
    assert n == 12


def test_tgaco_plus_iterations_run_with_the_geodesic_field():
    """TGACO-plus's colony (geodesic field on the device, detour-scaled pull) runs its steps
    and keeps its figures consistent with its ants."""
    from tgaco_jax.engine.geodesic import geodesic_field

    world = _world()
    cfg, p, prob = resolve("tgaco-plus", None, {"n_ants": 12, "n_iters": 3})
    geo = geodesic_field(world.legal, world.goal, rule=world.rule)
    dev = device_world(world, geo)
    assert dev.geo.shape == (size_of(SHAPE).cells,)
    pd = prob.device()
    step = jax.jit(colony_step(dev, pd, p, cfg, with_ants=True))
    s = init(jax.random.key(2), dev, pd, p, cfg)
    best_f = math.inf
    for _ in range(3):
        s, (stats, ants) = step(s)
        fs = [path_metrics(_flat_to_cells(c), problem=prob).objective for c, _ in _paths(ants)]
        best_f = min([best_f, *fs])
        _check_stats(stats, ants, fs, best_f)
    assert math.isfinite(best_f)


def _paths(ants):
    ok = np.asarray(ants.status) == REACHED
    out = []
    for a in np.flatnonzero(ok):
        d = int(ants.depth[a])
        out.append((np.asarray(ants.stack[a, : d + 1]), np.asarray(ants.moves[a, : d + 1])))
    return out


def test_tgaco_follows_eq_11_early_then_late():
    n_iters, early_fraction = 6, 1 / 3  # iterations 0 and 1 are early
    world, cfg, p, prob, step, s = _sequence("tgaco", n_iters, early_fraction)
    n_early = round(early_fraction * n_iters)
    rho, q = float(p.rho), float(p.q)
    ref = np.full(math.prod(SHAPE), float(p.tau0))
    best_f = math.inf
    for t in range(n_iters):
        s, (stats, ants) = step(s)
        paths = _paths(ants)
        fs = [path_metrics(_flat_to_cells(c), problem=prob).objective for c, _ in paths]
        best_f = min([best_f, *fs])
        _check_stats(stats, ants, fs, best_f)
        ref *= 1 - rho
        if t < n_early:  # the best-so-far path alone, Q / f_best
            d = int(s.best_depth)
            best_cells = np.asarray(s.best_cells[: d + 1])
            assert float(s.best_f) == pytest.approx(best_f, rel=1e-5)
            if math.isfinite(best_f):
                ref[best_cells] += q / best_f
        else:  # every successful ant, Q / f_k
            for (cells, _), f in zip(paths, fs, strict=True):
                ref[cells] += q / f
        got = np.asarray(true_tau(s.tau, p.rho, p.tau_min))[: math.prod(SHAPE)]  # the map's cells
        np.testing.assert_allclose(got, ref, rtol=2e-5, err_msg=f"iteration {t}")
    assert len(paths) >= 2  # several ants paid: a swapped phase would change τ


def test_aco_deposits_q_over_l_on_its_edges():
    n_iters = 4
    world, cfg, p, prob, step, s = _sequence("aco", n_iters, 1 / 3)
    rho, q = float(p.rho), float(p.q)
    ref = np.full((math.prod(SHAPE), 26), float(p.tau0))
    paid = 0
    for t in range(n_iters):
        s, (stats, ants) = step(s)
        ref *= 1 - rho
        for cells, moves in _paths(ants):
            length = path_metrics(_flat_to_cells(cells), problem=Problem()).distance
            for d in range(len(cells) - 1):  # the edge (cell d, the move out of it)
                ref[cells[d], moves[d + 1]] += q / length
            paid += 1
        got = np.asarray(true_tau(s.tau, p.rho, p.tau_min))
        if s.tau.slot is not None:  # the slotted store: rows of the cells that got a deposit
            slot = np.asarray(s.tau.slot)[: math.prod(SHAPE)]  # the map's cells
            dense = np.full_like(ref, np.nan)
            rows = slot >= 0
            dense[rows] = got[slot[rows]]
            dense[~rows] = float(p.tau0) * (1 - rho) ** (t + 1)
            got = dense
        got = got[: math.prod(SHAPE)]
        np.testing.assert_allclose(got, ref, rtol=2e-5, err_msg=f"iteration {t}")
    assert paid >= 2


@pytest.mark.parametrize("max_steps, seed, want", [(6, 0, [0, 0, 0, 0]), (7, 1, [3, 1, 4, 9])])
def test_figures_of_iterations_where_few_or_no_ants_arrive(max_steps, seed, want):
    """A short step budget: no walk arrives (mean f is inf), or exactly one does in the second
    iteration (its f is the mean); the figures still come from the iteration's own ants."""
    world = _world()
    cfg, p, prob = resolve("tgaco", None, {"n_ants": 12, "n_iters": 4, "max_steps": max_steps})
    dev = device_world(world)
    pd = prob.device()
    step = jax.jit(colony_step(dev, pd, p, cfg, with_ants=True))
    s = init(jax.random.key(seed), dev, pd, p, cfg)
    best_f, arrived = math.inf, []
    for _ in range(4):
        s, (stats, ants) = step(s)
        fs = [path_metrics(_flat_to_cells(c), problem=prob).objective for c, _ in _paths(ants)]
        best_f = min([best_f, *fs])
        arrived.append(len(fs))
        _check_stats(stats, ants, fs, best_f)
    assert arrived == want


def test_the_detour_scaled_pull_vanishes_where_nothing_bends_the_way():
    """geo_scale = "detour" scales TGACO-plus's geodesic pull by D(start)/octile − 1: 0 on an
    empty map, so the colony is the one without a pull, iteration for iteration; without a
    geodesic field the setting changes nothing."""
    import tgaco_jax as tj

    occ = np.zeros(SHAPE, bool)
    cfg = {"n_ants": 12, "n_iters": 4, "geo_scale": "detour"}
    pulled = tj.plan(occ, (0, 0, 0), (5, 5, 3), algorithm="tgaco-plus", config=cfg, seed=4)
    free = tj.plan(
        occ,
        (0, 0, 0),
        (5, 5, 3),
        algorithm="tgaco-plus",
        config=cfg,
        params={"geodesic": 0.0},
        seed=4,
    )
    for k in ("best_objective", "mean_objective", "ant_steps"):
        np.testing.assert_array_equal(pulled.history[k], free.history[k])
    fixed = tj.plan(
        occ,
        (0, 0, 0),
        (5, 5, 3),
        algorithm="tgaco-plus",
        config={**cfg, "geo_scale": "fixed"},
        seed=4,
    )
    assert not np.array_equal(
        fixed.history["ant_steps"], free.history["ant_steps"]
    ) or not np.array_equal(fixed.path, free.path)
    plain = tj.plan(occ, (0, 0, 0), (5, 5, 3), config={"n_ants": 12, "n_iters": 4}, seed=4)
    detour = tj.plan(
        occ,
        (0, 0, 0),
        (5, 5, 3),
        config={"n_ants": 12, "n_iters": 4, "geo_scale": "detour"},
        seed=4,
    )
    np.testing.assert_array_equal(plain.path, detour.path)
