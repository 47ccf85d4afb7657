"""The Ant System family (engine/deposits.py) against an independent pheromone update.

As ``tests/test_colony_sequence.py`` does for TGACO and the Ant System: each iteration the
engine's own walked ants are scored on the host, and a dense float64 NumPy τ gets the rule
of Dorigo & Stützle (2004) — evaporate every entry by (1 − ρ), then deposit on the edges
each paying path used:

* elitist AS: every successful ant ``Q / L_k``, the best-so-far path ``e·Q / L_bs``;
* rank-based AS: the ``w − 1`` best ants ``(w − r)·Q / L_r`` by rank r (ties by index), the
  best-so-far path ``w·Q / L_bs``;
* MAX–MIN AS: the iteration-best ant ``Q / L_ib``, within bounds that follow the best-so-far
  path, the trails restarting at τ_max.

The engine's τ (lazy evaporation, dense or slotted store) must equal it after every
iteration; and each planner plans a valid path through ``tj.plan`` and the command line,
with its own and with TGACO's target heuristic.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import jax
import numpy as np
import pytest
from _maps import BLOCK_SHAPE, block_world

import tgaco_jax as tj
from tgaco_jax.api import prepare_world
from tgaco_jax.cli import main as cli_main
from tgaco_jax.engine.ant import REACHED
from tgaco_jax.engine.colony import colony_step, device_world, init
from tgaco_jax.engine.deposits import elitist_amounts, rank_amounts
from tgaco_jax.engine.paths import path_distance
from tgaco_jax.engine.pheromone import true_tau
from tgaco_jax.maps import load_3dmap, load_3dscen
from tgaco_jax.metrics import check_path, path_metrics
from tgaco_jax.params import COLONY_DEFAULTS, ColonyParams, resolve
from tgaco_jax.problem import Problem
from tgaco_jax.world import make_world

SHAPE = BLOCK_SHAPE
N = math.prod(SHAPE)


_world = block_world


def _cells(flat):
    return np.stack(np.unravel_index(np.asarray(flat), SHAPE), axis=-1)


def _run(algorithm: str, params: dict, n_iters: int):
    """The engine's iterations with their ants, and the dense reference τ they must match."""
    cfg, p, prob = resolve(
        algorithm,
        {"rho": 0.3, "q": 10.0, "tau0": 1.0, **params},
        {"n_ants": 12, "n_iters": n_iters},
    )
    dev = device_world(_world())
    step = jax.jit(colony_step(dev, prob.device(), p, cfg, with_ants=True))
    s = init(jax.random.key(3), dev, prob.device(), p, cfg)
    for _ in range(n_iters):
        s, (_, ants) = step(s)
        yield p, s, ants


def _edges(cells, moves):
    """The edges (cell, move out of it) of a path given as its cells and entering moves."""
    return [(int(cells[d]), int(moves[d + 1])) for d in range(len(cells) - 1)]


def _pay(tau, cells, moves, amount):
    """Add ``amount`` on every edge of a path (a path uses each edge once)."""
    for e in _edges(cells, moves):
        tau[e] += amount


def _paid(ants):
    """``(ant, cells, moves, length L_k, engine's float32 cost)`` of every arrived ant."""
    ok = np.asarray(ants.status) == REACHED
    cost32 = np.asarray(path_distance(ants.counts))
    out = []
    for a in np.flatnonzero(ok):
        d = int(ants.depth[a])
        cells = np.asarray(ants.stack[a, : d + 1])
        length = path_metrics(_cells(cells), problem=Problem()).distance
        out.append((int(a), cells, np.asarray(ants.moves[a, : d + 1]), length, cost32[a]))
    return out


def _engine_tau(s, p, ref_shape, t):
    got = np.asarray(true_tau(s.tau, p.rho, p.tau_min))
    if s.tau.slot is not None:  # the slotted store: rows of the cells that got a deposit
        slot = np.asarray(s.tau.slot)[:N]
        dense = np.full(ref_shape, float(p.tau0) * (1 - float(p.rho)) ** (t + 1))
        dense[slot >= 0] = got[slot[slot >= 0]]
        return dense
    return got[:N]


def _best(s):
    d = int(s.best_depth)
    cells = np.asarray(s.best_cells[: d + 1])
    return cells, np.asarray(s.best_moves[: d + 1]), path_metrics(_cells(cells)).distance


@pytest.mark.parametrize("elite", [0.0, 4.0])
def test_elitist_as_deposits_every_ant_and_e_times_the_best_so_far(elite):
    ref = np.full((N, 26), 1.0)
    paid = 0
    for t, (p, s, ants) in enumerate(_run("eas", {"elite": elite}, 4)):
        q, rho = float(p.q), float(p.rho)
        ref *= 1 - rho
        for _, cells, moves, length, _ in _paid(ants):
            _pay(ref, cells, moves, q / length)
            paid += 1
        if math.isfinite(float(s.best_f)):
            cells, moves, length = _best(s)
            _pay(ref, cells, moves, elite * q / length)
        np.testing.assert_allclose(_engine_tau(s, p, ref.shape, t), ref, rtol=2e-5)
    assert paid >= 4


@pytest.mark.parametrize("w", [1.0, 3.0, 6.0])
def test_rank_based_as_deposits_by_rank_and_w_times_the_best_so_far(w):
    ref = np.full((N, 26), 1.0)
    ranked = 0
    for t, (p, s, ants) in enumerate(_run("ras", {"ranks": w}, 4)):
        q, rho = float(p.q), float(p.rho)
        ref *= 1 - rho
        arrived = _paid(ants)
        order = sorted(arrived, key=lambda r: (r[4], r[0]))  # the engine's cost, then index
        for r, (_, cells, moves, length, _) in enumerate(order, start=1):
            if r <= w - 1:
                _pay(ref, cells, moves, (w - r) * q / length)
                ranked += 1
        if math.isfinite(float(s.best_f)):
            cells, moves, length = _best(s)
            _pay(ref, cells, moves, w * q / length)
        np.testing.assert_allclose(_engine_tau(s, p, ref.shape, t), ref, rtol=2e-5)
    assert ranked >= (4 if w > 1 else 0)


def test_the_amounts_by_hand():
    """Four ants (one failed), costs 10, 8, 8 and a best-so-far of 5, Q = 10."""
    p = ColonyParams(**{**COLONY_DEFAULTS, "q": 10.0, "elite": 3.0, "ranks": 3.0})
    cost = np.array([10.0, 8.0, np.inf, 8.0], np.float32)
    ok = np.array([True, True, False, True])
    ants, best = elitist_amounts(False, p, cost, ok, np.float32(5.0))
    np.testing.assert_allclose(ants, [1.0, 1.25, 0.0, 1.25])
    assert float(best) == pytest.approx(6.0)
    ants, best = rank_amounts(False, p, cost, ok, np.float32(5.0))
    # ranks: ant 1 (8, the lower index) 1st, ant 3 (8) 2nd, ant 0 (10) 3rd: w - 1 = 2 pay
    np.testing.assert_allclose(ants, [0.0, 2 * 1.25, 0.0, 1 * 1.25])
    assert float(best) == pytest.approx(6.0)


@pytest.mark.parametrize("algorithm", ["eas", "ras", "mmas", "acs"])
def test_each_variant_plans_a_valid_path(algorithm):
    """With its own heuristic here; with TGACO's in the command-line test below."""
    world = _world()
    res = tj.plan(world, algorithm=algorithm, config={"n_ants": 10, "n_iters": 4}, seed=2)
    assert res.success and res.algorithm == algorithm
    assert check_path(res.path, world, problem=tj.Problem()) is None


def _mmas_bounds(q, rho, p_best, best_len, n_moves, prev_min):
    """Eqs. (3.12)–(3.13) of Dorigo & Stützle (2004), τ_min held at its largest so far."""
    tau_max = q / (rho * best_len)
    root = p_best ** (1.0 / max(n_moves, 1))
    tau_min = tau_max * (1 - root) / ((13.0 - 1.0) * root)
    return min(max(tau_min, prev_min), tau_max), tau_max


@pytest.mark.parametrize("restart", [2.0, 25.0])
def test_mmas_deposits_the_iteration_best_within_its_bounds_and_restarts(restart):
    """The iteration-best ant alone deposits Q/L_ib; the bounds follow the best-so-far path;
    the trails restart at τ_max after the first path and after ``restart`` iterations without
    a better one. The engine applies iteration t's bounds to what it reads and updates in t:
    an entry that receives a deposit becomes min(max(τ, τ_min)·(1 − ρ) + Δ, τ_max); every
    read is max(τ, τ_min)."""
    n_iters, ref = 8, np.full((N, 26), 1.0)
    best, prev_min, since, restarts = math.inf, 0.0, 0, 0
    for t, (p, s, ants) in enumerate(_run("mmas", {"restart": restart, "rho": 0.1}, n_iters)):
        q, rho, p_best = float(p.q), float(p.rho), float(p.p_best)
        arrived = _paid(ants)
        had = math.isfinite(best)
        new_best = min([best, *(r[3] for r in arrived)])
        since = 0 if new_best < best else since + 1
        best = new_best
        delta = np.zeros_like(ref)
        if arrived:
            ib = min(arrived, key=lambda r: (r[4], r[0]))  # the engine's cost, then index
            _pay(delta, ib[1], ib[2], q / ib[3])
        if math.isfinite(best):
            tau_min, tau_max = _mmas_bounds(q, rho, p_best, best, int(s.best_depth), prev_min)
            prev_min = tau_min
        else:
            tau_min, tau_max = float(p.tau_min), float(p.tau_max)
        np.testing.assert_allclose(np.asarray(s.bounds), [tau_min, tau_max], rtol=1e-5)
        hit = delta > 0
        ref = np.where(hit, np.minimum(np.maximum(ref, tau_min) * (1 - rho) + delta, tau_max), ref)
        ref = np.where(hit, ref, ref * (1 - rho))
        if math.isfinite(best) and ((not had) or since >= restart):
            ref[:] = tau_max
            since = 0
            restarts += 1
        assert int(s.since) == since
        got = np.maximum(_engine_tau(s, p, ref.shape, t), tau_min)
        np.testing.assert_allclose(got, np.maximum(ref, tau_min), rtol=2e-5, err_msg=f"t={t}")
    assert restarts >= (2 if restart == 2.0 else 1)


def test_mmas_bounds_by_hand():
    """L_bs = 40, ρ = 0.02, Q = 10: τ_max = 12.5; p_best = 0.05 over 20 moves:
    0.05^(1/20) = 0.860891659…, τ_min = 12.5·0.139108341/(12·0.860891659) = 0.168319…"""
    from tgaco_jax.engine.bounds import mmas_tau_max, mmas_tau_min

    tau_max = float(mmas_tau_max(10.0, 0.02, 40.0))
    assert tau_max == pytest.approx(12.5)
    root = 0.05 ** (1 / 20)
    assert float(mmas_tau_min(tau_max, 0.05, 20)) == pytest.approx(
        12.5 * (1 - root) / (12 * root), rel=1e-6
    )
    assert float(mmas_tau_min(tau_max, 0.05, 20)) == pytest.approx(0.168319, rel=1e-5)


DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "warframe"


@pytest.mark.parametrize("algorithm", ["eas", "ras", "mmas", "acs"])
def test_the_command_line_plans_each_variant_on_paper_30(algorithm, tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = ["plan", "--map", "paper-30", "--algorithm", algorithm, "--json", str(out)]
    rc = cli_main([*argv, "--set", "n_iters=5", "--set", "heuristic=target"])
    assert rc in (0, None), capsys.readouterr().err
    res = json.loads(out.read_text())
    assert res["algorithm"] == algorithm and res["success"], res["message"]
    world = prepare_world("paper-30")[1]
    assert check_path(np.asarray(res["path"]), world, problem=tj.Problem()) is None


def test_each_variant_plans_a_valid_path_on_a_movingai_level():
    if not (DATA / "Simple.3dmap").exists():
        pytest.skip(f"MovingAI benchmark files not found under {DATA}")
    occ = load_3dmap(DATA / "Simple.3dmap")
    scen = load_3dscen(DATA / "Simple.3dmap.3dscen", shape=occ.shape)[100]
    world = make_world(occ, scen.start, scen.goal)
    for algorithm in ("eas", "ras", "mmas", "acs"):
        res = tj.plan(world, algorithm=algorithm, config={"n_iters": 5}, seed=1)
        assert res.success, (algorithm, res.message)
        assert check_path(res.path, world, problem=tj.Problem()) is None
        assert res.distance >= scen.optimal_cost - 1e-3


@pytest.mark.parametrize("n_ants, layout", [(1, "edge"), (12, "edge"), (12, "node")])
def test_acs_local_updates_in_lockstep_and_the_best_so_far_global_update(n_ants, layout):
    """ACS (Dorigo & Stützle 2004, §3.4.1). A stuck ant fails (no backtrack), so an ant's
    k-th step is the k-th move of its stack: step by step, every ant that moved along an
    edge pulls it to ``τ0 + (1 − ξ)^c·(τ − τ0)`` (``c`` ants on it in that step; with one ant
    the sequential rule); then the best-so-far path alone, ``τ ← (1 − ρ)·τ + ρ·Q/L_bs`` on its
    edges (with node pheromone: the cells entered, and the best path's cells); no other entry
    evaporates."""
    cfg, p, prob = resolve(
        "acs",
        {"q": 10.0, "tau0": 0.5, "xi": 0.2},
        {"n_ants": n_ants, "n_iters": 4, "pheromone": layout},
    )
    node = layout == "node"
    dev = device_world(_world())
    step = jax.jit(colony_step(dev, prob.device(), p, cfg, with_ants=True))
    s = init(jax.random.key(3), dev, prob.device(), p, cfg)
    tau0, xi, rho, q = (float(v) for v in (p.tau0, p.xi, p.rho, p.q))
    ref = np.full(N if node else (N, 26), tau0)
    moved = 0
    for t in range(4):
        s, (_, ants) = step(s)
        depth = np.asarray(ants.depth)
        stack, moves = np.asarray(ants.stack), np.asarray(ants.moves)
        for k in range(1, int(depth.max()) + 1):
            entries = [
                stack[a, k] if node else (stack[a, k - 1], moves[a, k])
                for a in range(n_ants)
                if depth[a] >= k
            ]
            for e in set(entries):
                c = entries.count(e)
                ref[e] = tau0 + (1 - xi) ** c * (ref[e] - tau0)
            moved += len(entries)
        if math.isfinite(float(s.best_f)):
            cells, bmoves, length = _best(s)
            for e in cells if node else _edges(cells, bmoves):
                ref[e] = (1 - rho) * ref[e] + rho * q / length
        np.testing.assert_allclose(np.asarray(s.tau.store)[:N], ref, rtol=2e-5, err_msg=f"t={t}")
    assert moved > 0 and s.tau.slot is None


def test_the_pseudo_random_rule_is_the_arg_max_at_q0_1_and_the_roulette_at_q0_0():
    from tgaco_jax.engine.rules import pseudo_random_pick, roulette

    rng = np.random.default_rng(0)
    for _ in range(40):
        mask = rng.random(26) < 0.5
        mask[rng.integers(26)] = True
        w = np.where(mask, rng.random(26).astype(np.float32), 0.0).astype(np.float32)
        u = np.float32(rng.random())
        assert int(pseudo_random_pick(w, mask, u, np.float32(1.0))) == int(
            np.argmax(np.where(mask, w, -1.0))
        )
        assert int(pseudo_random_pick(w, mask, u, np.float32(0.0))) == int(roulette(w, mask, u))
    # q0 = 0.5: u below it is greedy; u above draws the roulette with (u − 0.5)/0.5
    w = np.array([0.2, 1.0, 0.5] + [0.0] * 23, np.float32)
    mask = w > 0
    assert int(pseudo_random_pick(w, mask, np.float32(0.3), np.float32(0.5))) == 1
    assert int(pseudo_random_pick(w, mask, np.float32(0.55), np.float32(0.5))) == int(
        roulette(w, mask, np.float32(0.1))
    )
