"""The walk at the edges of its budget: an ant whose last allowed step reaches the goal.

A corridor one cell wide: the only path is the straight one, ``L`` moves. With a step budget
of exactly ``L`` every ant reaches the goal on its last step, and the finished ants keep
stepping (no-ops) until their chunk ends; nothing they do may touch the path.
"""

from __future__ import annotations

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.grid import octile


@pytest.mark.parametrize("length", [11, 16])  # the goal reached mid-chunk, and at a chunk's end
def test_an_ant_reaching_the_goal_on_its_last_step_returns_the_whole_corridor(length):
    occ = np.zeros((1, 1, length + 1), bool)
    start, goal = (0, 0, 0), (0, 0, length)
    res = tj.plan(
        occ,
        start,
        goal,
        config={"n_ants": 4, "n_iters": 2, "max_steps": length, "chunk": 8},
        seed=5,
    )
    assert res.success
    np.testing.assert_array_equal(res.path, [(0, 0, z) for z in range(length + 1)])
    assert res.distance == length and res.total_angle_deg == 0.0
    assert np.all(res.history["success_rate"] == 1.0)
    # one step short: every ant runs out of budget one cell before the goal
    short = tj.plan(
        occ,
        start,
        goal,
        config={"n_ants": 4, "n_iters": 2, "max_steps": length - 1, "chunk": 8},
        seed=5,
    )
    assert not short.success and np.all(short.history["exhausted_rate"] == 1.0)


@pytest.mark.parametrize("offset", [(4, 0, 0), (4, 2, 1)])
def test_l_max_exactly_the_shortest_distance_admits_only_shortest_paths(offset):
    """Eq. (4) at its boundary: with L_max equal to the octile distance on an empty map, a
    move is a candidate only if it starts a shortest path, so every ant walks one (the same
    number of moves, 4 here: one of each diagonal kind and two axis moves for (4, 2, 1)) and
    none is stuck; 0.001 less (below the tolerance) and the straight path is cut too."""
    occ = np.zeros((7, 7, 7), bool)
    start = (1, 2, 3)
    goal = tuple(s + o for s, o in zip(start, offset, strict=True))
    d = float(octile(np.subtract(goal, start)))
    cfg = {"n_ants": 8, "n_iters": 2}
    res = tj.plan(occ, start, goal, config=cfg, problem={"l_max": d}, seed=1)
    assert res.success and res.distance == pytest.approx(d, abs=1e-5)
    assert np.all(res.history["success_rate"] == 1.0)
    np.testing.assert_array_equal(res.history["ant_steps"], [8 * 4, 8 * 4])
    cut = tj.plan(occ, start, goal, config=cfg, problem={"l_max": d - 2e-3}, seed=1)
    assert not cut.success and np.all(cut.history["stuck_rate"] == 1.0)
