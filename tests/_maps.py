"""Small random problems shared by the test files (not a test module)."""

from __future__ import annotations

import numpy as np

#: The small map of the update-sequence tests: a block between start and goal.
BLOCK_SHAPE = (6, 6, 4)


def block_world():
    """A 6 × 6 × 4 map with a block between the corners (0, 0, 0) and (5, 5, 3): several ways
    round it, so several ants of a colony pay."""
    from tgaco_jax.world import make_world

    occ = np.zeros(BLOCK_SHAPE, bool)
    occ[2:4, 1:5, 0:3] = True
    return make_world(occ, (0, 0, 0), (5, 5, 3))


def random_map(seed: int, p_block: float, shape=(6, 6, 6)):
    """A random map with two distinct free cells (start, goal)."""
    rng = np.random.default_rng(seed)
    occ = rng.random(shape) < p_block
    free = np.argwhere(~occ)
    i, j = rng.choice(len(free), 2, replace=False)
    return occ, tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j])


#: A two-set, two-seed sweep file on paper-20 with tiny colonies (the CLI sweep tests).
SMALL_SWEEP_TOML = """
map = "paper-20"
seeds = 2
[config]
n_ants = 4
n_iters = 2
[axes]
beta = [3, 9]
"""
