"""Static config and dynamic parameters: one constructor, validated values, TOML that matches."""

from __future__ import annotations

import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from tgaco_jax.params import (
    PAPER_DEFAULTS,
    PARAM_RANGES,
    Config,
    Params,
    config_from_dict,
    load_toml,
    make_params,
    params_from_dict,
    parse_overrides,
    preset,
)

ROOT = Path(__file__).resolve().parents[1]


def test_shipped_tgaco_toml_equals_the_built_in_defaults():
    """configs/tgaco.toml holds exactly the defaults the package uses (one source of truth, checked)."""
    d = load_toml(ROOT / "configs" / "tgaco.toml")
    assert {k: float(v) for k, v in d["params"].items()} == {
        k: v for k, v in PAPER_DEFAULTS.items() if k in d["params"]
    }
    assert set(PAPER_DEFAULTS) - set(d["params"]) == {"straightness", "geodesic"}
    cfg = config_from_dict(d["config"])
    assert cfg == Config()


def test_shipped_aco_toml_equals_the_aco_preset():
    """configs/aco.toml is the classic ACO preset (edge pheromone, no anti-deadlock, distance f)."""
    d = load_toml(ROOT / "configs" / "aco.toml")
    cfg, par = preset("aco")
    assert config_from_dict(d["config"], base=Config()) == cfg
    assert d["params"]["lambda1"] == par["lambda1"] and d["params"]["lambda2"] == par["lambda2"]


def test_params_are_float32_arrays_whatever_the_input():
    """make_params converts ints, floats and numpy scalars to float32 arrays (no retraces)."""
    p = make_params({"alpha": 2}, beta=np.float64(3.0))
    for v in p:
        assert isinstance(v, jnp.ndarray) and v.dtype == jnp.float32 and v.shape == ()
    assert (
        float(p.alpha) == 2.0
        and float(p.beta) == 3.0
        and float(p.rho) == np.float32(PAPER_DEFAULTS["rho"])
    )
    assert set(Params._fields) == set(PARAM_RANGES) == set(PAPER_DEFAULTS)


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"rho": 1.5}, "'rho' = 1.5 is out of range"),
        ({"q": 0.0}, "'q' = 0 is out of range"),
        ({"max_pitch_deg": 91.0}, "max_pitch_deg"),
        ({"alpha": math.nan}, "NaN"),
        ({"gamma": 1.0}, "unknown parameter 'gamma'"),
        ({"tau_min": 2.0, "tau_max": 1.0}, "tau_min must not exceed tau_max"),
    ],
)
def test_bad_parameter_values_are_one_clear_error(kw, msg):
    """Out-of-range, NaN and unknown parameters raise ValueError naming the key."""
    with pytest.raises(ValueError, match=msg):
        make_params(kw)


def test_params_from_toml_table_names_the_file():
    """An unknown key or bad value read from a file names that file."""
    with pytest.raises(ValueError, match="my.toml"):
        params_from_dict({"beta": -1.0}, where="my.toml")
    with pytest.raises(ValueError, match="my.toml: unknown config key 'ants'"):
        config_from_dict({"ants": 3}, where="my.toml")


@pytest.mark.parametrize(
    "kw",
    [
        {"n_ants": 0},
        {"n_iters": 1.5},
        {"rule": "diagonal"},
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
    p, c = parse_overrides(["alpha=2", "n_ants=7", "rule=sides", "postopt=true"])
    assert p == {"alpha": 2.0} and c == {"n_ants": 7, "rule": "sides", "postopt": True}
    with pytest.raises(ValueError, match="n_ants must be of type int"):
        parse_overrides(["n_ants=many"])
