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
