"""The heuristics of Eq. (5), Eqs. (8)-(9) and classic grid ACO, by hand (found by mutation
testing of ``engine/heuristics.py``, TESTING.md)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from tgaco_jax.engine import heuristics as H
from tgaco_jax.grid import MOVE_LENGTHS, MOVES


def test_step_table_is_minus_log_of_the_step_length_for_every_pattern():
    t = np.asarray(H.log_eta_table("step", 0.02, 0.98))
    assert t.shape == (27, 26)
    np.testing.assert_allclose(t, np.broadcast_to(-np.log(MOVE_LENGTHS), (27, 26)), rtol=1e-6)


def test_target_table_without_weights_is_the_floor():
    t = np.asarray(H.log_eta_table("target", 0.0, 0.0))
    np.testing.assert_allclose(t, np.full((27, 26), math.log(1e-12)), rtol=1e-6)
    assert H.ETA_FLOOR == 1e-12


def test_goal_heuristic_is_minus_log_of_the_distance_to_the_goal():
    goal = jnp.asarray([3, 4, 0], jnp.int32)
    nxt = jnp.asarray([[0, 0, 0], [3, 4, 0], [3, 4, 1], [2, 4, 0]], jnp.int32)
    got = np.asarray(H.log_eta_goal(nxt, goal))
    # distances 5, 0 (-> 0.5), 1, 1
    np.testing.assert_allclose(got, -np.log([5.0, 0.5, 1.0, 1.0]), rtol=1e-6, atol=1e-7)


def test_goal_plugin_reads_the_neighbours_of_the_current_cell():
    xyz = jnp.asarray([1, 1, 1], jnp.int32)
    goal = jnp.asarray([4, 1, 1], jnp.int32)
    got = np.asarray(H.GOAL.log_eta(H.GOAL.table(None), xyz, goal))
    want = -np.log(
        np.maximum(np.linalg.norm(np.asarray(goal) - (np.asarray(xyz) + MOVES), axis=1), 0.5)
    )
    np.testing.assert_allclose(got, want, rtol=1e-6)
    best = int(np.argmax(got))
    assert tuple(MOVES[best]) == (1, 0, 0)  # the move straight at the goal


@pytest.mark.parametrize("kind", ["tgaco", "none", ""])
def test_an_unknown_table_heuristic_is_refused(kind):
    with pytest.raises(ValueError, match="no table heuristic"):
        H.log_eta_table(kind, 0.02, 0.98)
