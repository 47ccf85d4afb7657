"""The geodesic distance-to-goal field: the exact shortest-path length from every cell to the goal.

Computed once per map with a vectorised wavefront in JAX: Bellman–Ford relaxations of all
cells at once, ``D[c] ← min(D[c], min_m legal(c, m) · (l_m + D[c + m]))``, in a
``lax.while_loop`` until nothing changes. Each relaxation "pulls" along the cell's own legal
moves, so the field is right for asymmetric rules too (``sides`` is asymmetric on body
diagonals). Cells that cannot reach the goal get a large finite value (never ``inf``, so
that a zero weight times the field is exactly zero).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import MOVE_LENGTHS, MOVES, octile

__all__ = ["geodesic_field", "unreachable_value", "detour_excess"]


def unreachable_value(shape) -> float:
    """The finite stand-in distance of cells that cannot reach the goal."""
    return float(4.0 * np.sqrt(3.0) * sum(shape))


@jax.jit
def _relax(legal, goal):
    X, Y, Z = legal.shape
    big = jnp.float32(unreachable_value((X, Y, Z)))
    d0 = jnp.full((X, Y, Z), jnp.inf, jnp.float32).at[goal[0], goal[1], goal[2]].set(0.0)
    bits = [((legal >> m) & 1).astype(bool) for m in range(26)]

    def sweep(d):
        pad = jnp.pad(d, 1, constant_values=jnp.inf)
        best = d
        for m, (dx, dy, dz) in enumerate(MOVES):
            nb = jax.lax.dynamic_slice(pad, (1 + dx, 1 + dy, 1 + dz), (X, Y, Z))
            best = jnp.minimum(best, jnp.where(bits[m], nb + np.float32(MOVE_LENGTHS[m]), jnp.inf))
        return best

    def cond(c):
        _, changed, i = c
        return changed & (i < X * Y * Z)

    def body(c):
        d, _, i = c
        nd = sweep(d)
        return nd, jnp.any(nd < d), i + 1

    d, _, _ = jax.lax.while_loop(cond, body, (d0, jnp.bool_(True), jnp.int32(0)))
    return jnp.where(jnp.isfinite(d), d, big)


def geodesic_field(legal, goal) -> jax.Array:
    """``float32[N]``: the shortest-path length from every cell to ``goal`` (flattened).

    ``legal`` is the map's legal-move mask (``uint32[X, Y, Z]``, see
    :func:`tgaco_jax.world.legal_move_mask`); the corner rule is already in it.
    """
    d = _relax(jnp.asarray(legal, jnp.uint32), jnp.asarray(goal, jnp.int32))
    return d.reshape(-1)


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
