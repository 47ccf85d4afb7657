"""Tests of the TGACO colony through ``tgaco_jax.api.plan``: valid paths under the limits,
determinism per seed, compile-once, failures as results, and quality against A*.

The random tests share one map shape and one :class:`Config`, so the colony compiles once.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from _maps import random_map
from hypothesis import given, settings
from hypothesis import strategies as st

from tgaco_jax.api import plan
from tgaco_jax.maps import load_map
from tgaco_jax.metrics import check_path, path_metrics
from tgaco_jax.params import Config

SHAPE = (6, 6, 6)
CFG = Config(n_ants=8, n_iters=3)
HS = settings(max_examples=25)
SQ2, SQ3 = math.sqrt(2.0), math.sqrt(3.0)


def octile(a, b) -> float:
    lo, mid, hi = sorted(abs(int(x) - int(y)) for x, y in zip(a, b, strict=True))
    return SQ3 * lo + SQ2 * (mid - lo) + (hi - mid)


def assert_no_nan(res):
    """No NaN in the figures or the history of a result (inf is allowed on failure)."""
    for v in (res.distance, res.total_angle_deg, res.objective, res.runtime_s, res.compile_s):
        assert not math.isnan(v)
    assert res.history is not None
    for k, v in res.history.items():
        v = np.asarray(v)
        assert v.shape == (CFG.n_iters,) or k not in ("best_objective", "success_rate"), k
        assert not np.isnan(v).any(), k


# --------------------------------------------------------------------------- 6. valid paths


@st.composite
def colony_problem(draw):
    occ, start, goal = random_map(
        draw(st.integers(0, 2**32 - 1)), draw(st.sampled_from([0.0, 0.15, 0.3]))
    )
    l_max = draw(
        st.one_of(
            st.just(math.inf),
            st.floats(1.0, 1.8).map(lambda f: f * octile(start, goal)),
        )
    )
    params = {
        "alpha": draw(st.floats(0.0, 3.0)),
        "beta": draw(st.floats(0.0, 9.0)),
        "rho": draw(st.floats(0.0, 1.0)),
        "max_turn_deg": float(draw(st.sampled_from([45, 90, 135, 180]))),
        "max_pitch_deg": float(draw(st.sampled_from([45, 90]))),
        "l_max": l_max,
    }
    return occ, start, goal, params, draw(st.integers(0, 1000))


@HS
@given(colony_problem())
def test_every_returned_path_is_valid_under_rule_and_limits(problem):
    """A successful plan passes check_path (rule, turn, pitch, L_max); a failure says why; no NaN."""
    occ, start, goal, params, seed = problem
    res = plan(occ, start, goal, algorithm="tgaco", params=params, config=CFG, seed=seed)
    assert_no_nan(res)
    h = res.history
    assert np.all((h["success_rate"] >= 0) & (h["success_rate"] <= 1))
    best = h["best_objective"]
    assert np.all(best[1:] <= best[:-1])  # best-so-far never gets worse
    if res.success:
        problem_ = check_path(
            res.path,
            occ,
            start,
            goal,
            rule="strict",
            max_turn_deg=params["max_turn_deg"],
            max_pitch_deg=params["max_pitch_deg"],
            l_max=params["l_max"],
        )
        assert problem_ is None, problem_
        assert len({tuple(c) for c in res.path}) == len(res.path)  # each cell at most once
        m = path_metrics(res.path)
        assert res.distance == pytest.approx(m.distance)
        assert res.objective == pytest.approx(0.8 * m.distance + 0.2 * m.total_angle_deg)
        # the engine's own Eq. (1) score of its best path agrees with metrics
        assert h["best_objective"][-1] == pytest.approx(res.objective, rel=1e-5)
        assert np.isfinite([res.distance, res.total_angle_deg, res.objective]).all()
    else:
        assert res.message
        assert len(res.path) == 0 and res.objective == math.inf
        assert np.all(h["best_objective"] == math.inf)


# --------------------------------------------------------------------------- 7. determinism

SEED_MAP = np.zeros(SHAPE, bool)
SEED_MAP[2:4, 0:5, 0:4] = True  # a wall with gaps above and beside it
SEED_MAP[0:2, 3:5, 1:3] = True


def test_same_seed_same_path_and_different_seeds_vary():
    """The same seed gives the same path; over six seeds at least two best paths differ."""
    kw = dict(algorithm="tgaco", params={"beta": 3.0}, config=CFG)
    paths = [plan(SEED_MAP, (0, 0, 0), (5, 5, 5), seed=s, **kw).path for s in range(6)]
    again = plan(SEED_MAP, (0, 0, 0), (5, 5, 5), seed=2, **kw).path
    np.testing.assert_array_equal(again, paths[2])
    assert len({p.tobytes() for p in paths}) >= 2


# --------------------------------------------------------------------------- 8. compile once


def test_compile_once_per_shape_and_config():
    """Other dynamic params on a same-shape map neither retrace nor compile; a new Config does."""
    shape = (7, 6, 5)
    cfg = Config(n_ants=8, n_iters=3, chunk=7)  # used by no other test: the first call traces
    occ1, s1, g1 = random_map(11, 0.15, shape)
    occ2, s2, g2 = random_map(12, 0.25, shape)
    r1 = plan(occ1, s1, g1, algorithm="tgaco", config=cfg)
    assert r1.extras["traces"] == 1 and r1.compile_s > 0
    r2 = plan(
        occ2,
        s2,
        g2,
        algorithm="tgaco",
        config=cfg,
        seed=5,
        params={
            "alpha": 2.0,
            "beta": 4.0,
            "rho": 0.5,
            "max_turn_deg": 135.0,
            "max_pitch_deg": 45.0,
            "l_max": 30.0,
        },
    )
    assert r2.extras["traces"] == 0 and r2.compile_s == 0.0
    r3 = plan(occ1, s1, g1, algorithm="tgaco", config=cfg.replace(n_ants=9))
    assert r3.extras["traces"] == 1 and r3.compile_s > 0


# --------------------------------------------------------------------------- 9. failure is a result


def test_enclosed_goal_fails_with_a_reachability_reason():
    """A goal walled in on all 26 sides: success=False, the message says it is not reachable."""
    occ = np.zeros(SHAPE, bool)
    occ[2:5, 2:5, 2:5] = True
    occ[3, 3, 3] = False
    res = plan(occ, (0, 0, 0), (3, 3, 3), algorithm="tgaco", config=CFG)
    assert not res.success
    assert "reachab" in res.message.lower()
    assert_no_nan(res)
    assert np.all(res.history["success_rate"] == 0)


@pytest.mark.parametrize(
    "goal, params",
    [
        ((0, 0, 5), {"max_pitch_deg": 0.0}),  # the goal is above, no move may climb
        ((5, 5, 5), {"l_max": 5.0}),  # octile distance 5√3 ≈ 8.66 > L_max
        ((5, 3, 1), {"max_turn_deg": 0.0}),  # only straight lines, and none leads there
    ],
)
def test_limits_that_forbid_every_path_give_a_prompt_failure(goal, params):
    """Limits that rule out every path: success=False with a message, no NaN, returns promptly."""
    t0 = time.perf_counter()
    res = plan(np.zeros(SHAPE, bool), (0, 0, 0), goal, algorithm="tgaco", params=params, config=CFG)
    assert time.perf_counter() - t0 < 10.0
    assert not res.success and res.message
    assert "limit" in res.message
    assert_no_nan(res)
    assert np.all(res.history["best_objective"] == math.inf)


# --------------------------------------------------------------------------- objective edge case


def test_zero_objective_path_does_not_poison_the_pheromone():
    """λ1 = 0 is allowed: a straight path (f = 0) must not stop later ants from succeeding."""
    occ = np.ones(SHAPE, bool)
    occ[:, 0, 0] = False  # a straight corridor: the only path has no turn, so f = λ2·0 = 0
    res = plan(occ, (0, 0, 0), (5, 0, 0), params={"lambda1": 0.0}, config=CFG)
    assert res.success and res.objective == 0.0
    assert_no_nan(res)
    assert np.all(res.history["success_rate"] == 1.0)


# --------------------------------------------------------------------------- 10. quality vs A*


@pytest.mark.parametrize("name", ["paper-20", "paper-30"])
def test_tgaco_distance_within_five_percent_of_astar_on_paper_maps(name):
    """Paper defaults (50 ants × 50 iterations): best TGACO distance ≤ 1.05 × A*'s, valid path."""
    md = load_map(name)
    res = plan(name, algorithm="tgaco", seed=0)
    ref = plan(name, algorithm="astar")
    assert res.success and ref.success
    assert check_path(res.path, md.occupancy, md.start, md.goal, max_turn_deg=90.0) is None
    assert ref.distance <= res.distance + 1e-9
    assert res.distance <= 1.05 * ref.distance
