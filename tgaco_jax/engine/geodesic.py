"""The geodesic distance-to-goal field: the exact shortest-path length from every cell to the goal.

Computed once per map by Bellman–Ford relaxation to the fixed point
``D[c] = min_m legal(c, m)·(l_m + D[c + m])``, as a worklist in NumPy: each round relaxes only
the predecessors of the cells whose distance fell in the last one. Each relaxation "pulls"
along the predecessor's own legal moves, so the field is right for asymmetric rules too
(``sides`` is asymmetric on body diagonals). Cells that cannot reach the goal get a large finite value (never ``inf``, so
that a zero weight times the field is exactly zero).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import MOVE_LENGTHS, flat_offsets, octile

__all__ = ["geodesic_field", "unreachable_value", "detour_excess"]


def unreachable_value(shape) -> float:
    """The finite stand-in distance of cells that cannot reach the goal."""
    return float(4.0 * np.sqrt(3.0) * sum(shape))


def geodesic_field(legal, goal) -> jax.Array:
    """``float32[N]``: the shortest-path length from every cell to ``goal`` (flattened).

    ``legal`` is the map's legal-move mask (``uint32[X, Y, Z]``, see
    :func:`tgaco_jax.world.legal_move_mask`); the corner rule is already in it. Exact: a
    worklist Bellman–Ford in float32 from the goal outward (module docstring).
    """
    lg = np.ascontiguousarray(np.asarray(legal, np.uint32))
    return jnp.asarray(_frontier_relax(lg, np.asarray(goal, np.int64)))


def _frontier_relax(legal: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The field by relaxing only what changed: from the cells whose distance fell in the
    last round, pull every predecessor ``u`` with ``legal(u, m)`` and ``u + m = v`` down to
    ``l_m + D[v]``; the cells lowered form the next round. It reaches the fixed point
    ``D[c] = min_m legal(c, m)·(l_m + D[c + m])`` of the whole-map sweep (the same float32
    values: the minimum over paths of the same monotone sums), touching each cell a few
    times instead of once per sweep (62 M cells: 46 s instead of 140–160 s)."""
    shape = legal.shape
    n = legal.size
    lg = legal.reshape(-1)
    off = flat_offsets(shape)
    lengths = MOVE_LENGTHS.astype(np.float32)
    d = np.full(n, np.inf, np.float32)
    g = int((goal[0] * shape[1] + goal[1]) * shape[2] + goal[2])
    d[g] = 0.0
    front = np.array([g], np.int64)
    while len(front):
        lowered = []
        for m in range(26):
            u = front - off[m]  # the predecessors of the front along move m
            inside = (u >= 0) & (u < n)
            u, v = u[inside], front[inside]
            ok = ((lg[u] >> np.uint32(m)) & 1).astype(bool)
            u, v = u[ok], v[ok]
            cand = d[v] + lengths[m]
            better = cand < d[u]
            if better.any():
                np.minimum.at(d, u[better], cand[better])
                lowered.append(u[better])
        front = np.unique(np.concatenate(lowered)) if lowered else np.zeros(0, np.int64)
    return np.where(np.isfinite(d), d, np.float32(unreachable_value(shape)))


def detour_excess(geo, start, goal, shape):
    """How much the obstacles bend the way from ``start`` to ``goal``: ``D(start) / octile − 1``.

    0 when the shortest path is as short as in empty space; 1 when it is twice as long.
    Clipped to [0, 10] (an unreachable start would give the large stand-in value). Traceable.
    """
    X, Y, Z = shape
    start = jnp.asarray(start, jnp.int32)
    free_space = octile((jnp.asarray(goal, jnp.int32) - start).astype(jnp.float32))
    d_start = geo[(start[0] * Y + start[1]) * Z + start[2]]
    return jnp.clip(d_start / jnp.maximum(free_space, 1.0) - 1.0, 0.0, 10.0)
