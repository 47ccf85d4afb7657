"""The geodesic field's Dijkstra, compiled with numba: every cell's shortest way to the goal.

:func:`field_search` computes, in float32, the fixed point
``D[c] = min_m legal(c, m)·(l_m + D[c + m])`` from the goal outward, each cell expanded
once, by Dial's buckets of unit width (:func:`field_search`). A relaxation "pulls" along the
predecessor's own legal moves (``legal(u, m)`` with ``u + m = v``), so the field is right for
asymmetric rules too; under a symmetric rule the front cell's own word tells its
predecessors (``legal(u, m) = legal(v, -m)``), one read a cell instead of one a move.

Every move is at least 1 long and float32 rounding is monotone, so a popped value is final
and the result is the unique fixed point, bit for bit the field of any exact order of
relaxation (:mod:`~tgaco_jax.engine.geodesic` documents the pruning by ``D + h <= L``).
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["field_search", "nearest_octile32"]

_F32_SQRT2 = np.float32(2.0**0.5)
_F32_SQRT3 = np.float32(3.0**0.5)
_HALF = np.float32(0.5)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _octile32(dx, dy, dz):
    """:func:`tgaco_jax.grid.octile_xyz` of float32 offsets, with its float32 operations in
    its order (``max``/``min`` as ``(a + b ± |a − b|)·½``)."""
    ax, ay, az = abs(dx), abs(dy), abs(dz)
    hi_yz = (ay + az + abs(ay - az)) * _HALF
    lo_yz = (ay + az - abs(ay - az)) * _HALF
    hi = (ax + hi_yz + abs(ax - hi_yz)) * _HALF
    lo = (ax + lo_yz - abs(ax - lo_yz)) * _HALF
    mid = ax + ay + az - hi - lo
    return _F32_SQRT3 * lo + _F32_SQRT2 * (mid - lo) + (hi - mid)


@nb.njit(cache=True, inline="always", error_model="numpy")
def nearest_octile32(cell, dims, starts):
    """The float32 octile distance from flat ``cell`` to the nearest of ``starts``
    (``int64[K, 3]``), as ``engine.geodesic`` computes it in NumPy."""
    yz = dims[1] * dims[2]
    x = cell // yz
    r = cell - x * yz
    y = r // dims[2]
    z = r - y * dims[2]
    best = np.float32(np.inf)
    for k in range(starts.shape[0]):
        h = _octile32(
            np.float32(x - starts[k, 0]),
            np.float32(y - starts[k, 1]),
            np.float32(z - starts[k, 2]),
        )
        best = min(best, h)
    return best


@nb.njit(cache=True, error_model="numpy")
def _append(buckets, sizes, b, u):
    """Put cell ``u`` in ring bucket ``b``; returns the buckets (grown when full)."""
    if sizes[b] == buckets.shape[1]:
        grown = np.empty((3, 2 * buckets.shape[1]), np.int64)
        grown[:, : buckets.shape[1]] = buckets
        buckets = grown
    buckets[b, sizes[b]] = u
    sizes[b] += 1
    return buckets


@nb.njit(cache=True, error_model="numpy")
def field_search(lg, dims, goal, starts, bounds, symmetric, offsets, lengths, opposite):
    """Dial's Dijkstra from flat cell ``goal`` over the flat legal-move mask ``lg``.

    Bucket ``k`` holds the cells whose value lies in ``[k, k + 1)``. Every move is 1 to √3
    long, so a cell of bucket ``k`` lowers others into bucket ``k + 1`` or ``k + 2`` only,
    and when bucket ``k`` comes up its cells are final: three buckets in a ring, each cell
    expanded once, no heap.

    ``bounds = (limit, slack)`` (float32; ``starts`` empty: no pruning): a cell whose value
    plus its octile distance to the nearest start passes ``slack`` is never entered, and one
    entered above ``limit`` goes on the fringe (``engine.geodesic`` settles it).

    Returns ``(d, done, pruned, fringe)``: the values (``inf`` where never reached), which
    cells were expanded, whether a cell was left out (refused by ``slack`` and never
    entered another way: whatever the order of relaxation), the fringe cells (may repeat)."""
    n = lg.size
    prune = starts.shape[0] > 0
    limit, slack = bounds[0], bounds[1]
    d = np.full(n, np.inf, np.float32)
    done = np.zeros(n, np.bool_)
    fringe = np.empty(1024, np.int64)
    n_fringe = 0
    refused = np.zeros(n if prune else 0, np.bool_)
    buckets = np.empty((3, 1024), np.int64)
    sizes = np.zeros(3, np.int64)
    d[goal] = 0.0
    buckets = _append(buckets, sizes, 0, goal)
    k = 0
    while sizes[0] + sizes[1] + sizes[2] > 0:
        b = k % 3
        i = 0
        while i < sizes[b]:  # grows while the bucket is read: never (it gets k + 1, k + 2)
            v = buckets[b, i]
            i += 1
            if done[v]:  # a stale entry: the cell was lowered into an earlier bucket
                continue
            done[v] = True
            dv = d[v]
            word = lg[v]
            for m in range(26):
                if symmetric:  # the predecessors along m: the front cell's own move -m
                    if not (word >> opposite[m]) & 1:
                        continue
                    u = v - offsets[m]
                else:
                    u = v - offsets[m]
                    if u < 0 or u >= n or not (lg[u] >> m) & 1:
                        continue
                cand = dv + lengths[m]
                if not cand < d[u]:
                    continue
                if prune:
                    key = cand + nearest_octile32(u, dims, starts)
                    if not key <= slack:
                        refused[u] = True
                        continue
                    if key > limit:
                        if n_fringe == fringe.size:
                            grown = np.empty(2 * n_fringe, np.int64)
                            grown[:n_fringe] = fringe
                            fringe = grown
                        fringe[n_fringe] = u
                        n_fringe += 1
                d[u] = cand
                # cand lies in [k + 1, k + 1 + √3): bucket k + 1 or k + 2
                buckets = _append(buckets, sizes, (k + (1 if cand < k + 2 else 2)) % 3, u)
        sizes[b] = 0
        k += 1
    pruned = False
    for c in range(refused.size):
        if refused[c] and not done[c]:
            pruned = True
            break
    return d, done, pruned, fringe[:n_fringe]
