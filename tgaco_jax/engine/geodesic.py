"""The geodesic distance-to-goal field: the exact shortest-path length from every cell to the goal.

Computed once per map: the fixed point ``D[c] = min_m legal(c, m)·(l_m + D[c + m])`` by
Dial's bucketed Dijkstra in NumPy (one bucket of unit width a vectorised step; every cell
expanded once). Each relaxation "pulls"
along the predecessor's own legal moves, so the field is right for asymmetric rules too
(``sides`` is asymmetric on body diagonals). Cells that cannot reach the goal get a large finite value (never ``inf``, so
that a zero weight times the field is exactly zero).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import MOVE_LENGTHS, MOVES, SYMMETRIC_RULES, check_rule, flat_offsets, octile

__all__ = ["GEO_RADIUS", "geodesic_field", "unreachable_value", "detour_excess"]


def unreachable_value(shape) -> float:
    """The finite stand-in distance of cells that cannot reach the goal."""
    return float(4.0 * np.sqrt(3.0) * sum(shape))


#: The field reaches ``GEO_RADIUS`` times the start's distance from the goal (see
#: :func:`geodesic_field`): every path at most this many times the shortest stays inside.
GEO_RADIUS = 2.0


def geodesic_field(
    legal, goal, starts=None, radius: float = GEO_RADIUS, rule: str | None = None
) -> jax.Array:
    """``float32[N]``: the shortest-path length from every cell to ``goal`` (flattened).

    ``legal`` is the map's legal-move mask (``uint32[X, Y, Z]``, see
    :func:`tgaco_jax.world.legal_move_mask`); the corner rule is already in it. Exact: a
    bucketed Dijkstra in float32 from the goal outward (module docstring).

    With ``starts`` (cells ``[K, 3]``) the search stops once it has passed ``radius`` times
    the largest distance of a start: every cell within that distance of the goal has its
    exact value — a cell on any path of length ``L`` from a start to the goal is at most
    ``L`` from the goal, so every path at most ``radius`` times the shortest lies inside —
    and the cells beyond get the stand-in of cells that cannot reach the goal. On a short
    query of a big map this is the work of the query's neighbourhood, not of the map; where
    the ball holds the whole map (the paper's maps) the field is the same as without.
    ``starts=None`` or ``radius=inf``: the whole map.

    ``rule``: the corner rule ``legal`` was made under, when known. Under a rule whose
    moves are reversible (:data:`~tgaco_jax.grid.SYMMETRIC_RULES`) the search reads each
    cell's word once instead of once a move (about 1.5× faster on 62 M cells); ``None``
    assumes nothing. The field is the same either way.
    """
    lg = np.ascontiguousarray(np.asarray(legal, np.uint32))
    st = None if starts is None else np.asarray(starts, np.int64).reshape(-1, 3)
    sym = rule is not None and check_rule(rule) in SYMMETRIC_RULES
    return jnp.asarray(
        _bucketed_dijkstra(lg, np.asarray(goal, np.int64), st, float(radius), symmetric=sym)
    )


def _bucketed_dijkstra(
    legal: np.ndarray,
    goal: np.ndarray,
    starts=None,
    radius: float = np.inf,
    symmetric: bool = False,
) -> np.ndarray:
    """The field by Dial's bucketed Dijkstra, vectorised a bucket at a time.

    Bucket ``k`` holds the cells whose distance lies in ``[k, k + 1)``. Every move is at
    least 1 long, so when bucket ``k`` comes up its cells are final (a lower value could
    only come from a cell below ``k``, already expanded): each reachable cell is expanded
    exactly once, pulling its predecessors ``u`` (``legal(u, m)`` and ``u + m = v``) down
    to ``l_m + D[v]`` into bucket ``k + 1`` or ``k + 2``. The values are the fixed point
    ``D[c] = min_m legal(c, m)·(l_m + D[c + m])`` in float32 — the same field, bit for bit,
    as relaxing the whole map until nothing changes (the fixed point of positive steps is
    unique) — with one expansion a cell instead of one each time it is lowered (62 M cells:
    see BENCHMARKS.md).

    ``symmetric``: the rule makes ``legal(u, m)`` equal ``legal(u + m, -m)`` (``strict`` and
    ``none``; not ``sides``), so a front cell's own word says which predecessors may move
    onto it — one gather a cell instead of a bounds check and a gather a cell and move. An
    entry of bucket ``k`` that is not yet final always has ``floor(D) = k`` (a cell lowered
    below its bucket is expanded, and final, before that bucket comes up), so ``done`` alone
    tells a stale entry."""
    shape = legal.shape
    n = legal.size
    idx_t = np.int32 if n < 2**31 - 1 else np.int64
    lg = legal.reshape(-1)
    off = flat_offsets(shape).astype(idx_t)
    lengths = MOVE_LENGTHS.astype(np.float32)
    bits = [np.uint32(1 << m) for m in range(26)]
    opposite = [int(np.flatnonzero((MOVES == -MOVES[m]).all(1))[0]) for m in range(26)]
    d = np.full(n, np.inf, np.float32)
    done = np.zeros(n, bool)
    stamp = np.zeros(n, np.int32)
    g = int((goal[0] * shape[1] + goal[1]) * shape[2] + goal[2])
    d[g] = 0.0
    buckets: dict[int, list[np.ndarray]] = {0: [np.array([g], idx_t)]}
    if starts is not None and np.isfinite(radius):
        sf = (starts[:, 0] * shape[1] + starts[:, 1]) * shape[2] + starts[:, 2]
    else:
        sf = None
    limit = np.inf  # the last bucket to expand, known once every start is final
    while buckets:
        k = min(buckets)
        if k > limit:
            break
        parts = buckets.pop(k)
        front = parts[0] if len(parts) == 1 else np.concatenate(parts)
        front = front[~done[front]]  # drop stale entries: cells already final
        if not len(front):
            continue
        if len(parts) > 1:  # one entry a cell, without a sort: the last write of each cell wins
            idx = np.arange(len(front), dtype=np.int32)
            stamp[front] = idx
            front = front[stamp[front] == idx]
        done[front] = True
        if sf is not None and not np.isfinite(limit) and done[sf].all():
            limit = radius * float(d[sf].max())
        df = d[front]
        words = lg[front] if symmetric else None
        for m in range(26):
            if words is not None:  # the predecessors along m: the front's own move -m
                ok = (words & bits[opposite[m]]) != 0
                u, cand = front[ok] - off[m], df[ok] + lengths[m]
            else:
                u = front - off[m]
                inside = (u >= 0) & (u < n)
                if not inside.all():
                    u, v_d = u[inside], df[inside]
                else:
                    v_d = df
                ok = (lg[u] & bits[m]) != 0
                u, cand = u[ok], v_d[ok] + lengths[m]
            better = cand < d[u]
            if not better.any():
                continue
            u, cand = u[better], cand[better]
            d[u] = cand  # the front is unique, so is u = front - off[m]: no minimum.at
            # cand lies in [k + 1, k + 1 + √3): bucket k + 1 or k + 2
            near = cand < k + 2
            for kb, sel in ((k + 1, near), (k + 2, ~near)):
                if sel.any():
                    buckets.setdefault(kb, []).append(u[sel])
    if np.isfinite(limit):  # beyond the ball: treated as cells that cannot reach the goal
        d[~done] = np.inf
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
