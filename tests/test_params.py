"""Static config, colony parameters and the problem: one constructor each, validated values,
TOML that matches."""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from tgaco_jax.engine.bounds import BOUNDS
from tgaco_jax.engine.deadlock import DEADLOCKS
from tgaco_jax.engine.deposits import DEPOSIT_RULES
from tgaco_jax.engine.heuristics import HEURISTICS
from tgaco_jax.engine.pheromone import PHEROMONES
from tgaco_jax.keys import parse_overrides
from tgaco_jax.params import (
    COLONY_DEFAULTS,
    COLONY_RANGES,
    PAPER_DEFAULTS,
    ColonyParams,
    Config,
    config_from_dict,
    load_toml,
    make_colony_params,
    preset,
    resolve,
)
from tgaco_jax.problem import PROBLEM_DEFAULTS, Problem, make_problem
from tgaco_jax.static import BOUNDS as BOUNDS_NAMES
from tgaco_jax.static import DEADLOCKS as DEADLOCK_NAMES
from tgaco_jax.static import DEPOSITS as DEPOSIT_NAMES
from tgaco_jax.static import HEURISTICS as HEURISTIC_NAMES
from tgaco_jax.static import PHEROMONES as PHEROMONE_NAMES

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_tgaco_toml_equals_the_built_in_defaults():
    """configs/tgaco.toml holds exactly the defaults the package uses (one source of truth, checked)."""
    d = load_toml(ROOT / "configs" / "tgaco.toml")
    assert {k: float(v) for k, v in d["params"].items()} == {
        k: v for k, v in COLONY_DEFAULTS.items() if k in d["params"]
    }
    # the other algorithms' own parameters: TGACO-plus's and the Ant System family's
    assert set(COLONY_DEFAULTS) - set(d["params"]) == {
        "straightness",
        "geodesic",
        "turn_penalty",
        "elite",
        "ranks",
        "p_best",
        "restart",
        "q0",
        "xi",
    }
    assert make_problem(d["problem"]) == Problem() and Problem().to_dict() == {
        **PROBLEM_DEFAULTS,
        "angle_unit": "deg",
    }
    assert d["rule"] == "strict"
    cfg = config_from_dict(d["config"])
    assert cfg == Config()


def test_shipped_aco_toml_equals_the_aco_preset():
    """configs/aco.toml is the classic ACO preset (edge pheromone, no anti-deadlock, Ant System
    deposit ranked by length) and holds no problem fields: ACO is scored like every planner."""
    d = load_toml(ROOT / "configs" / "aco.toml")
    cfg, par = preset("aco")
    assert config_from_dict(d["config"], base=Config()) == cfg
    assert cfg.deposit == "ant_system" and par == {}
    assert not set(d["params"]) & set(PROBLEM_DEFAULTS)


def test_config_names_are_the_plugin_registries():
    """Every name Config accepts is a registered plug-in, and every plug-in has a name there."""
    assert set(HEURISTIC_NAMES) == set(HEURISTICS)
    assert set(PHEROMONE_NAMES) == set(PHEROMONES)
    assert set(DEPOSIT_NAMES) == set(DEPOSIT_RULES)
    assert set(DEADLOCK_NAMES) == set(DEADLOCKS)
    assert set(BOUNDS_NAMES) == set(BOUNDS)


def test_params_are_float32_arrays_whatever_the_input():
    """make_colony_params converts ints, floats and numpy scalars to float32 arrays (no retraces)."""
    p = make_colony_params({"alpha": 2}, beta=np.float64(3.0))
    for v in p:
        assert isinstance(v, jnp.ndarray) and v.dtype == jnp.float32 and v.shape == ()
    assert (
        float(p.alpha) == 2.0
        and float(p.beta) == 3.0
        and float(p.rho) == np.float32(PAPER_DEFAULTS["rho"])
    )
    assert set(ColonyParams._fields) == set(COLONY_RANGES) == set(COLONY_DEFAULTS)


def test_problem_is_float64_on_the_host_and_float32_on_the_device():
    """Problem keeps the caller's exact values; its device copy is float32 scalars."""
    prob = Problem(lambda1=0.1, max_turn_deg=45)
    assert prob.lambda1 == 0.1 and isinstance(prob.max_turn_deg, float)
    dev = prob.device()
    assert dev.lambda1.dtype == jnp.float32 and float(dev.lambda1) == np.float32(0.1)
    assert prob.objective(10.0, 90.0) == pytest.approx(0.1 * 10 + 0.2 * 90)


def test_resolve_sorts_a_flat_params_dict_into_colony_and_problem():
    """A user's flat params dict holds both kinds; resolve gives each to its owner."""
    cfg, col, prob = resolve("tgaco-plus", {"alpha": 2.0, "lambda2": 0.5})
    assert float(col.alpha) == 2.0 and float(col.geodesic) == 12.0  # preset kept
    assert prob == Problem(lambda2=0.5) and cfg.geo_field
    with pytest.raises(ValueError, match="both in params and in problem"):
        resolve("tgaco", {"lambda1": 1.0}, problem=Problem())
    with pytest.raises(ValueError, match="problem field"):
        make_colony_params({"lambda1": 1.0})


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"rho": 1.5}, "'rho' = 1.5 is out of range"),
        ({"q": 0.0}, "'q' = 0 is out of range"),
        ({"alpha": math.nan}, "NaN"),
        ({"gamma": 1.0}, "unknown parameter 'gamma'"),
        ({"tau_min": 2.0, "tau_max": 1.0}, "tau_min must not exceed tau_max"),
    ],
)
def test_bad_parameter_values_are_one_clear_error(kw, msg):
    """Out-of-range, NaN and unknown parameters raise ValueError naming the key."""
    with pytest.raises(ValueError, match=msg):
        make_colony_params(kw)


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"max_pitch_deg": 91.0}, "max_pitch_deg = 91 is out of range"),
        ({"lambda1": -1.0}, "lambda1 = -1 is out of range"),
        ({"l_max": 0.0}, "l_max = 0 is out of range"),
        ({"max_turn_deg": math.nan}, "max_turn_deg = nan"),
        ({"speed": 1.0}, "unknown problem key 'speed'"),
    ],
)
def test_bad_problem_values_are_one_clear_error(kw, msg):
    """A problem field out of range (or unknown) raises ValueError naming it."""
    with pytest.raises(ValueError, match=msg):
        make_problem(kw)


def test_params_from_toml_table_names_the_file():
    """An unknown key or bad value read from a file names that file."""
    with pytest.raises(ValueError, match="my.toml"):
        make_colony_params({"beta": -1.0}, where="my.toml")
    with pytest.raises(ValueError, match="my.toml: unknown config key 'ants'"):
        config_from_dict({"ants": 3}, where="my.toml")
    with pytest.raises(ValueError, match="the corner rule belongs to the map"):
        config_from_dict({"rule": "none"}, where="my.toml")


@pytest.mark.parametrize(
    "kw",
    [
        {"n_ants": 0},
        {"n_iters": 1.5},
        {"heuristic": "diagonal"},
        {"pheromone": "cell"},
        {"max_steps": -1},
        {"postopt": 1},
    ],
)
def test_bad_config_values_are_rejected(kw):
    """Config validates every field on construction."""
    with pytest.raises(ValueError):
        Config(**kw)


def test_config_is_hashable_and_step_budget_follows_the_map():
    """Config is a static jit argument: hashable, equal by value; budget 4·(X+Y+Z) by default."""
    assert hash(Config()) == hash(Config()) and Config() == Config()
    assert (
        Config().steps_for((20, 20, 20)) == 240
        and Config(max_steps=77).steps_for((20, 20, 20)) == 77
    )


def test_overrides_split_params_from_config():
    """--set key=value goes to params or config by name, with types checked."""
    p, c = parse_overrides(["alpha=2", "n_ants=7", "lambda2=0.5", "postopt=true"])
    assert p == {"alpha": 2.0, "lambda2": 0.5} and c == {"n_ants": 7, "postopt": True}
    with pytest.raises(ValueError, match="n_ants must be of type int"):
        parse_overrides(["n_ants=many"])
