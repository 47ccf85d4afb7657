"""Small random problems shared by the test files (not a test module)."""

from __future__ import annotations

import numpy as np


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
