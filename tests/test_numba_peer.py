"""The compiled peer of experiments/numba_tgaco.py (the benchmark's; numba is a core dependency).

Its two forms of Eq. (6) — products of tables (the benchmark's baseline) and log space (the
engine's arithmetic) — draw one number a forward step in the same order, so a seed must give
both the same walks: the same best path and f. Where the products underflow (τ0 and α far
from the paper's), the tables form falls back to log space and must still agree. Every path returned
passes the project's validity check.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from tgaco_jax.maps import random_boxes
from tgaco_jax.metrics import check_path
from tgaco_jax.params import PAPER_DEFAULTS, Config
from tgaco_jax.world import make_world

_PATH = Path(__file__).resolve().parents[1] / "experiments" / "numba_tgaco.py"
_spec = importlib.util.spec_from_file_location("numba_tgaco", _PATH)
peer = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(peer)

CFG = Config(n_ants=6, n_iters=6)


@pytest.fixture(scope="module")
def world():
    # 35 % boxes: the walks need backtracking now and then
    return make_world(random_boxes((7, 7, 7), fill=0.35, seed=0), (0, 0, 0), (6, 6, 6))


@pytest.mark.parametrize(
    "params",
    [
        {},  # the paper's defaults: the products stay in range
        {"alpha": 2.0, "beta": 5.0, "max_turn_deg": 60.0, "l_max": 16.0},
        # τ^α underflows to 0 in float64 until a cell is deposited on: the first iteration's
        # steps fall back to log space
        {"tau0": 1e-100, "alpha": 4.0},
    ],
)
def test_tables_and_log_space_give_the_same_walks(world, params):
    for seed in (0, 1):
        a = peer.run(world, CFG, seed=seed, params=params, variant="tables")
        b = peer.run(world, CFG, seed=seed, params=params, variant="log")
        assert a.success and b.success
        assert a.ant_steps == b.ant_steps
        np.testing.assert_array_equal(a.path, b.path)
        assert a.objective == pytest.approx(b.objective, rel=1e-12)
        p = {**PAPER_DEFAULTS, **params}
        limits = {k: p[k] for k in ("max_turn_deg", "max_pitch_deg", "l_max")}
        assert check_path(a.path, world, **limits) is None


def test_rejects_an_unknown_variant(world):
    with pytest.raises(ValueError, match="variant must be 'tables' or 'log'"):
        peer.run(world, CFG, variant="fast")
