"""The defects the restructure fixed stay fixed, and the golden results stay what they were.

* the corner rule lives in the world alone: a world made under any rule plans under it;
* the random draws are a function of (key, iteration, ant, step): the chunk size and a
  sweep's width leave every path and figure unchanged (the device count: test_batch.py);
* the planners still return the golden results recorded before the restructure
  (``experiments/golden.py``; a subset here, the whole record with the script).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.metrics import check_path
from tgaco_jax.sizes import size_of
from tgaco_jax.world import CORNER_RULES, make_world

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"n_ants": 8, "n_iters": 4}

# A 4×4×4 map with one blocked cell beside the body diagonal (0,0,0) → (1,1,1): the move is
# legal under "sides" and "none" (its axis neighbours are free) but not under "strict".
NOTCH = np.zeros((4, 4, 4), bool)
NOTCH[1, 1, 0] = True


@pytest.mark.parametrize("rule", CORNER_RULES)
@pytest.mark.parametrize("algorithm", ["tgaco", "aco", "tgaco-plus", "astar", "optimal"])
def test_a_world_plans_under_its_own_rule(rule, algorithm):
    """plan(World made under any rule) searches and checks under that rule, for every planner."""
    world = make_world(NOTCH, (0, 0, 0), (1, 1, 1), rule)
    res = tj.plan(world, algorithm=algorithm, config=SMALL if algorithm != "astar" else None)
    assert res.success, res.message
    assert check_path(res.path, world, problem=tj.Problem()) is None
    one_move = len(res.path) == 2  # the body diagonal itself
    assert one_move == (rule != "strict")
    strict = make_world(NOTCH, (0, 0, 0), (1, 1, 1), "strict")
    assert (check_path(res.path, strict) is None) == (rule == "strict")


def test_chunk_size_leaves_paths_and_figures_unchanged():
    """Config.chunk is a speed knob only: chunks of 1, 5 and 16 steps give the same result."""
    runs = [tj.plan("paper-20", config={**SMALL, "chunk": c}, seed=4) for c in (1, 5, 16)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.path, runs[0].path)
        assert r.objective == runs[0].objective
        for k in r.history:
            np.testing.assert_array_equal(r.history[k], runs[0].history[k])


def test_sweep_width_leaves_paths_and_figures_unchanged():
    """A sweep run equals plan() bit for bit (path, figures, history) whether the runs go one
    by one, three or all in lockstep."""
    sets = [{"alpha": 1.0}, {"beta": 5.0, "lambda2": 0.3}]
    kw = dict(params_batch=sets, seeds=[0, 3], config=SMALL, progress=False)
    by_width = {w: tj.sweep("paper-20", width=w, **kw) for w in (1, 3, 0)}
    for i, (s, seed) in enumerate([(s, seed) for s in sets for seed in (0, 3)]):
        single = tj.plan("paper-20", params=s, config=SMALL, seed=seed)
        for res in by_width.values():
            np.testing.assert_array_equal(res.results[i].path, single.path)
            assert res.results[i].objective == single.objective
            for k, v in single.history.items():  # bit for bit, the engine's own float32 too
                np.testing.assert_array_equal(res.results[i].history[k], v)


# The device count: tests/test_batch.py runs a sweep on 2 CPU devices and checks every run,
# history included, bit for bit against plan() on one.


GOLDEN = ROOT / "tests" / "golden" / "golden.json"


@pytest.mark.parametrize("key", ["tgaco/paper-20/0", "tgaco-plus/walls-20/1", "astar/paper-30/0"])
def test_golden_results_are_unchanged(key):
    """A few of the recorded golden plans come out exactly as recorded (every path and figure)."""
    sys.path.insert(0, str(ROOT / "experiments"))
    try:
        import golden
    finally:
        sys.path.pop(0)
    algorithm, name, seed = key.split("/")
    want = json.loads(GOLDEN.read_text())["plans"][key]
    got = golden.record(tj.plan(name, algorithm=algorithm, seed=int(seed)))
    assert golden.compare(want, got) == []


def test_the_program_cache_keeps_the_newest_few():
    """One bounded cache for every compiled program (plan's colony, the batched runs, the
    smoothing optimiser): at most ``size`` programs, the oldest forgotten first."""
    from tgaco_jax.cache import ProgramCache

    c = ProgramCache(size=2)
    c.put("a", 1)
    c.put("b", 2)
    assert c.get("a") == 1 and len(c) == 2
    c.put("c", 3)  # "a" was put first: it goes
    assert c.get("a") is None and c.get("b") == 2 and c.get("c") == 3 and len(c) == 2
    c.clear()
    assert len(c) == 0 and c.get("b") is None


def test_a_planner_registered_at_run_time_plans_everywhere(tmp_path):
    """A planner added with register() plans through tj.plan, tj.plan_many and an experiment
    row, called with the one planner signature; its results are checked like a built-in's."""
    from tgaco_jax.experiment import experiment_from_dict, run_experiment
    from tgaco_jax.planners import PLANNERS, Planner, get_planner, register

    calls = []

    def straight_then_astar(world, problem, *, params, config, seed, memory_budget_mb):
        calls.append(seed)
        res = get_planner("astar").plan(
            world,
            problem,
            params=params,
            config=config,
            seed=seed,
            memory_budget_mb=memory_budget_mb,
        )
        res.algorithm = "mine"
        return res

    register(Planner("mine", "exact", straight_then_astar, "shortest"))
    try:
        r = tj.plan("paper-20", algorithm="mine")
        assert (
            r.success
            and r.algorithm == "mine"
            and r.distance == tj.plan("paper-20", algorithm="astar").distance
        )
        many = tj.plan_many(
            "paper-20",
            [(0, 0, 0), (0, 0, 0)],
            [(19, 19, 19), (10, 0, 0)],
            algorithm="mine",
            seeds=[3, 4],
        )
        assert [m.success for m in many] == [True, True] and calls[-2:] == [3, 4]
        spec = experiment_from_dict(
            {"maps": {"m": {"map": "paper-20"}}, "rows": {"r": {"algorithm": "mine"}}, "seeds": 1}
        )
        res = run_experiment(spec, progress=False, fingerprint=False)
        assert [x["success"] for x in res.runs] == [True] and res.runs[0]["algorithm"] == "mine"
    finally:
        PLANNERS.pop("mine", None)


def test_a_heuristic_registered_at_run_time_plans_everywhere():
    """A heuristic added with register_heuristic() is selected by name in plan, plan_many and a
    sweep (η = 1 everywhere: the ants follow the pheromone and the limits alone)."""
    import jax.numpy as jnp

    from tgaco_jax import static
    from tgaco_jax.engine import heuristics as H

    flat = H.Heuristic(
        "flat",
        lambda p: jnp.zeros((27, 26), jnp.float32),
        lambda t, xyz, g: jnp.zeros((26,), jnp.float32),
    )
    H.register_heuristic(flat)
    try:
        with pytest.raises(ValueError, match="already registered"):
            H.register_heuristic(flat)
        occ = np.zeros((5, 5, 5), bool)
        occ[2, :4, :] = True
        cfg = {"heuristic": "flat", "n_ants": 6, "n_iters": 3}
        r = tj.plan(occ, (0, 0, 0), (4, 4, 4), config=cfg, seed=1)
        assert r.success and tj.check_path(r.path, occ, (0, 0, 0), (4, 4, 4)) is None
        many = tj.plan_many(occ, [(0, 0, 0)], [(4, 4, 4)], config=cfg, seeds=1)
        assert np.array_equal(many[0].path, r.path)  # the same run, batched
        sw = tj.sweep(
            occ,
            start=(0, 0, 0),
            goal=(4, 4, 4),
            params_batch=[{"alpha": 1.0}],
            seeds=[1],
            config=cfg,
            progress=False,
        )
        assert np.array_equal(sw.results[0].path, r.path)
    finally:
        H.HEURISTICS.pop("flat", None)
        if "flat" in static.HEURISTICS:
            static.HEURISTICS.remove("flat")


def test_a_colony_is_assembled_once_and_its_parts_agree(monkeypatch):
    """make_colony resolves the plug-ins once for a whole run (init, the step, the scan),
    and what it returns is what init / colony_step / run and memory.run_bytes use."""
    import jax

    from tgaco_jax.engine import colony as C
    from tgaco_jax.engine import plugins as P
    from tgaco_jax.memory import run_bytes
    from tgaco_jax.params import resolve

    cfg, params, prob = resolve("tgaco", None, {"n_ants": 5, "n_iters": 3}, None)
    from tgaco_jax.api import prepare_world

    world = prepare_world("paper-20")[1]
    dev, pd = C.device_world(world), prob.device()
    calls = []
    real = P.plugins_for
    monkeypatch.setattr(C, "plugins_for", lambda c: calls.append(c) or real(c))
    jax.eval_shape(lambda k: C.run(k, dev, pd, params, cfg), jax.random.key(0))
    assert calls == [cfg]  # one assembly for init, the step and the scan
    col = C.make_colony(cfg, dev.size)
    assert dev.size == size_of(world.occupancy.shape) == (9408, 254)  # paper-20's class
    assert col.plugins == real(cfg) and col.n_steps == dev.size.steps
    assert col.memory.total(cfg.n_ants, cfg.n_iters) == run_bytes(world.occupancy.shape, cfg)
    a = jax.jit(lambda k: col.run(k, dev, pd, params))(jax.random.key(1))
    b = jax.jit(lambda k: C.run(k, dev, pd, params, cfg))(jax.random.key(1))
    np.testing.assert_array_equal(a.best_cells, b.best_cells)
    assert float(a.best_objective) == float(b.best_objective)


def test_the_config_picks_the_deadlock_and_bias_plug_ins():
    from tgaco_jax.engine import bias, deadlock
    from tgaco_jax.engine.plugins import plugins_for
    from tgaco_jax.params import Config

    pick = {
        (d, m): plugins_for(Config(deadlock=d, dead_marks=m)).deadlock
        for d in ("backtrack", "fail")
        for m in ("walk", "release")
    }
    assert pick == {
        ("backtrack", "walk"): deadlock.BACKTRACK,
        ("backtrack", "release"): deadlock.RELEASE,
        ("fail", "walk"): deadlock.FAIL,
        ("fail", "release"): deadlock.FAIL,  # a failing ant never backtracks: no marks
    }
    assert deadlock.RELEASE.words == (1, deadlock.DEAD_LIST + 1)
    assert plugins_for(Config()).bias is bias.TURN
    assert plugins_for(Config(geo_field=True)).bias is bias.GEODESIC
    assert plugins_for(Config(geo_field=True, geo_scale="detour")).bias is bias.DETOUR
    assert plugins_for(Config(geo_scale="detour")).bias is bias.TURN  # no field, no pull


def test_the_program_options_change_no_result():
    """LLVM at -O2 (cache.PROGRAM_OPTIONS) gives the colony of XLA's default -O3 bit for bit;
    only CPU programs take it."""
    import jax

    from tgaco_jax.api import prepare_world
    from tgaco_jax.cache import PROGRAM_OPTIONS, program_options
    from tgaco_jax.engine import colony as C
    from tgaco_jax.params import resolve

    cfg, params, prob = resolve("tgaco", None, {"n_ants": 7, "n_iters": 5}, None)
    dev, pd = C.device_world(prepare_world("walls-20")[1]), prob.device()
    lowered = jax.jit(C.run, static_argnums=4).lower(jax.random.key(3), dev, pd, params, cfg)
    outs = [
        lowered.compile(opts)(jax.random.key(3), dev, pd, params)
        for opts in (None, PROGRAM_OPTIONS)
    ]
    for a, b in zip(jax.tree.leaves(outs[0]), jax.tree.leaves(outs[1]), strict=True):
        np.testing.assert_array_equal(a, b)

    class Gpu:
        platform = "gpu"

    assert program_options([Gpu()]) is None
    assert program_options(jax.devices("cpu")) == PROGRAM_OPTIONS
