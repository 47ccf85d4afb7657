"""Tests of classic ACO (DESIGN §4) and of the exact optimum as the ceiling of every colony.

ACO: valid paths on random maps with both heuristics (``goal``, ``step``), a stuck ant fails
(no anti-deadlock), and the preset is the classic one (edge pheromone, Ant System deposit,
distance objective). Optimal: never worse than a colony on the same objective and limits,
and with λ2 = 0 (no binding turn limit) exactly A*'s length.

The random tests share one map shape and one colony size, so each colony variant compiles
once; the ACO config is passed as a dict so that it is merged with the ``aco`` preset.
"""

from __future__ import annotations

import math

import numpy as np
from _maps import random_map
from hypothesis import given, settings
from hypothesis import strategies as st

from tgaco_jax.api import plan
from tgaco_jax.metrics import check_path, objective
from tgaco_jax.params import preset

SHAPE = (6, 6, 6)
SIZE = {"n_ants": 8, "n_iters": 4}
HS = settings(max_examples=20)


@st.composite
def problems(draw):
    occ, start, goal = random_map(
        draw(st.integers(0, 2**32 - 1)), draw(st.sampled_from([0.0, 0.15, 0.3]))
    )
    turn = float(draw(st.sampled_from([45, 90, 135, 180])))
    return occ, start, goal, turn, draw(st.integers(0, 1000))


def pocket_map():
    """A dead-end tube aimed at the goal: from the start (0, 2, 2) the move into the tube is
    the one closest to the goal, and the tube ends in a wall one cell short of it."""
    occ = np.zeros(SHAPE, bool)
    occ[1:5, 1:4, 1:4] = True  # a 4 x 3 x 3 block between start and goal ...
    occ[1:4, 2, 2] = False  # ... with a tube along x that ends at the wall x = 4
    return occ, (0, 2, 2), (5, 2, 2)


# --------------------------------------------------------------------------- ACO paths


@HS
@given(problems(), st.sampled_from(["goal", "step"]))
def test_aco_paths_are_valid_under_rule_and_turn_limit(problem, heuristic):
    """Every ACO path runs start → goal through free cells, cuts no corner, turns ≤ the limit."""
    occ, start, goal, turn, seed = problem
    res = plan(
        occ,
        start,
        goal,
        algorithm="aco",
        params={"max_turn_deg": turn},
        config={**SIZE, "heuristic": heuristic},
        seed=seed,
    )
    assert res.algorithm == "aco"
    if res.success:
        assert check_path(res.path, occ, start, goal, rule="strict", max_turn_deg=turn) is None
        # ACO ranks its ants by length: its best-so-far history is the returned path's
        # length, while the result is scored with the problem's f like every planner's
        assert math.isclose(res.history["best_objective"][-1], res.distance, rel_tol=1e-6)
        want = 0.8 * res.distance + 0.2 * res.total_angle_deg
        assert math.isclose(res.objective, want, rel_tol=1e-12)
    else:
        assert len(res.path) == 0 and res.objective == math.inf and res.message


def test_aco_preset_is_classic_aco():
    """The aco preset: edge pheromone, goal heuristic, a stuck ant fails, Ant System deposit
    (ranked and paid by length); no change to the problem."""
    cfg, par = preset("aco")
    assert cfg.pheromone == "edge"
    assert cfg.heuristic == "goal"
    assert cfg.deadlock == "fail"
    assert cfg.deposit == "ant_system"
    assert par == {}
    assert preset("tgaco")[0].pheromone == "node"


def test_stuck_aco_ant_fails_where_tgaco_backtracks():
    """In a dead-end tube TGACO's anti-deadlock brings every ant home; ACO's stuck ants fail."""
    occ, start, goal = pocket_map()
    tg = plan(occ, start, goal, algorithm="tgaco", config=SIZE, seed=0)
    assert tg.success
    assert np.all(tg.history["success_rate"] == 1.0)
    for heuristic in ("goal", "step"):
        aco = plan(
            occ, start, goal, algorithm="aco", config={**SIZE, "heuristic": heuristic}, seed=0
        )
        assert np.mean(aco.history["success_rate"]) < 1.0, heuristic
        if aco.success:  # the paths that did arrive went round the block
            assert check_path(aco.path, occ, start, goal, max_turn_deg=90.0) is None
    # the same colony with backtracking switched on never loses an ant here
    back = plan(occ, start, goal, algorithm="aco", config={**SIZE, "deadlock": "backtrack"}, seed=0)
    assert np.all(back.history["success_rate"] == 1.0)


# --------------------------------------------------------------------------- optimal


@HS
@given(problems(), st.floats(0.1, 2.0), st.floats(0.0, 0.5))
def test_optimal_is_never_worse_than_a_colony(problem, lambda1, lambda2):
    """For the same λ1, λ2 and turn limit, f(optimal) ≤ f(tgaco) and f(optimal) ≤ f(aco)."""
    occ, start, goal, turn, seed = problem
    params = {"lambda1": lambda1, "lambda2": lambda2, "max_turn_deg": turn}
    opt = plan(occ, start, goal, algorithm="optimal", params=params)
    for alg, cfg in (("tgaco", SIZE), ("aco", dict(SIZE))):
        res = plan(occ, start, goal, algorithm=alg, params=params, config=cfg, seed=seed)
        if res.success:
            # optimal fails only where its exact route loops (a bound, not a path)
            assert opt.success or "lower_bound" in opt.extras, (alg, opt.message)
            best = opt.objective if opt.success else opt.extras["lower_bound"]
            f_colony = objective(res.path, lambda1, lambda2)
            assert math.isclose(res.objective, f_colony, rel_tol=1e-5, abs_tol=1e-4)
            assert best <= f_colony + 1e-6 * max(1.0, f_colony), alg


@HS
@given(problems())
def test_optimal_with_lambda2_zero_is_astar_length(problem):
    """With λ2 = 0 and no binding turn limit, the optimum of f is the shortest length."""
    occ, start, goal, _, _ = problem
    opt = plan(
        occ,
        start,
        goal,
        algorithm="optimal",
        params={"lambda1": 1.0, "lambda2": 0.0, "max_turn_deg": 180.0},
    )
    ast = plan(occ, start, goal, algorithm="astar")
    assert opt.success == ast.success
    if ast.success:
        assert math.isclose(opt.distance, ast.distance, rel_tol=1e-9, abs_tol=1e-9)
        assert math.isclose(opt.objective, ast.distance, rel_tol=1e-9, abs_tol=1e-9)
