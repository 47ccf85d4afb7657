"""The exact searches in pure Python (heapq), as the package ran them before they were compiled.

Kept for two uses: the "before" of ``experiments/bench_exact.py`` (states a second, the same
query in the same run) and a step-for-step reference of :mod:`tgaco_jax.exact.states` in
``tests/test_exact_kernels.py`` (the same path, f and number of expanded states).

``search_cells``: A* over flat cells, the moves of a cell ``legal & allowed``;
``state_search``: A* over states ``cell·27 + d`` (``d`` the incoming move, 26 for the start),
``within`` a dict ``{cell: moves that stay in the tube}``. Ties in ``f`` go to the smaller
``h``, then to the smaller index.
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict
from typing import Any

import numpy as np

from tgaco_jax.grid import (
    MOVE_LENGTHS,
    MOVES,
    N_MOVES,
    NO_MOVE,
    flat_offsets,
    octile,
    octile_xyz,
)
from tgaco_jax.planners.optimal import move_costs

__all__ = ["search_cells", "state_search"]

N_DIRS = N_MOVES + 1
_NO_DIR = NO_MOVE
CLOSED_BYTES = 1 << 28


def octile_distance(cells, goal) -> np.ndarray:
    """The 3D octile distance from ``cells`` to ``goal``."""
    return octile(np.asarray(cells, dtype=np.int64) - np.asarray(goal, dtype=np.int64))


def search_cells(
    lg: np.ndarray, start, goal, allowed: int = (1 << N_MOVES) - 1
) -> tuple[list[int] | None, int]:
    """A* over flat cell indices; the moves of a cell are ``legal & allowed``.

    Returns the flat indices of the shortest path (``None`` when the goal is unreachable)
    and the number of expanded cells. Ties in ``f`` go to the smaller heuristic (the deeper
    cell), then to the smaller flat index: the search is deterministic.
    """
    shape = lg.shape
    n_cells = lg.size
    _, Y, Z = shape
    YZ = Y * Z
    sx, sy, sz = (int(v) for v in start)
    gx, gy, gz = (int(v) for v in goal)
    # The mask is read through a memoryview (no per-query copy of the map); the heuristic
    # is computed when a cell is first reached, so a query costs what it expands.
    mask = memoryview(np.ascontiguousarray(lg).reshape(-1).data)
    offsets = flat_offsets(shape).tolist()
    lengths = MOVE_LENGTHS.tolist()
    # legal mask -> tuple of (flat offset, step length), filled lazily (few distinct masks)
    moves_of: dict[int, tuple[tuple[int, float], ...]] = {}

    start_i = (sx * Y + sy) * Z + sz
    goal_i = (gx * Y + gy) * Z + gz
    inf = math.inf
    # Sparse per-query state (dicts): a query costs what it touches, not the map size.
    dist: dict[int, float] = {start_i: 0.0}
    hval: dict[int, float] = {}
    parent: dict[int, int] = {}
    closed = bytearray(n_cells)
    h0 = float(octile_distance(start, goal))
    heap = [(h0, h0, start_i)]
    push, pop = heapq.heappush, heapq.heappop
    expanded = 0
    found = False
    while heap:
        _, _, cur = pop(heap)
        if closed[cur]:
            continue
        if cur == goal_i:
            found = True
            break
        closed[cur] = 1
        expanded += 1
        gc = dist[cur]
        m = mask[cur] & allowed
        nbrs = moves_of.get(m)
        if nbrs is None:
            nbrs = tuple((offsets[k], lengths[k]) for k in range(N_MOVES) if m >> k & 1)
            moves_of[m] = nbrs
        for off, step in nbrs:
            nb = cur + off
            if closed[nb]:
                continue
            ng = gc + step
            dn = dist.get(nb, inf)
            if ng < dn:
                if dn == inf:  # first reached: its octile distance to the goal
                    x, r = divmod(nb, YZ)
                    y, z = divmod(r, Z)
                    hn = octile_xyz(x - gx, y - gy, z - gz)
                    hval[nb] = hn
                else:
                    hn = hval[nb]
                dist[nb] = ng
                parent[nb] = cur
                push(heap, (ng + hn, hn, nb))
    if not found:
        return None, expanded
    flat = [goal_i]
    while flat[-1] != start_i:
        flat.append(parent[flat[-1]])
    return flat[::-1], expanded


def _successor_table(shape, lambda1: float, lambda2: float):
    """``successors(bits, d)``: the ``(state offset, cell offset, cost, move)`` of every move
    in ``bits`` from a state entered by ``d`` (cached per distinct (bits, d))."""
    offsets = flat_offsets(shape).tolist()
    costs = move_costs(lambda1, lambda2)  # the package's table of Eq. (1)'s step costs
    table: dict[int, tuple[tuple[int, int, float, int], ...]] = {}

    def successors(bits: int, d: int) -> tuple[tuple[int, int, float, int], ...]:
        key = bits * N_DIRS + d
        out = table.get(key)
        if out is None:
            cd = costs[d]
            out = table[key] = tuple(
                (offsets[m] * N_DIRS + m - d, offsets[m], cd[m], m)
                for m in range(N_MOVES)
                if bits >> m & 1
            )
        return out

    return successors


def _state_heuristic(shape, goal, lambda1: float, lambda2: float):
    """``h(cell, d) = λ1·octile(cell, goal) + λ2·min(∠(d, goal − cell), 90°)`` (module
    docstring; 0 turn term for the start's "no move"), the octile term cached per cell."""
    _, Y, Z = shape
    YZ = Y * Z
    gx, gy, gz = (int(v) for v in goal)
    mv = MOVES.tolist()  # (26, 3) integer move vectors
    degrees, atan2, sqrt = math.degrees, math.atan2, math.sqrt
    shrink = 1.0 - 1e-12  # a hair below the angle bound keeps rounding from breaking consistency
    cinfo: dict[int, tuple[float, int, int, int]] = {}

    def heuristic(c: int, d: int) -> float:
        ci = cinfo.get(c)
        if ci is None:
            x, r = divmod(c, YZ)
            y, z = divmod(r, Z)
            vx, vy, vz = gx - x, gy - y, gz - z
            ci = cinfo[c] = (lambda1 * octile_xyz(vx, vy, vz), vx, vy, vz)
        hn, vx, vy, vz = ci
        if d == _NO_DIR:
            return hn
        dx, dy, dz = mv[d]
        cx, cy, cz = dy * vz - dz * vy, dz * vx - dx * vz, dx * vy - dy * vx
        dot = dx * vx + dy * vy + dz * vz
        if cx or cy or cz or dot < 0:  # a turn is needed
            ang = degrees(atan2(sqrt(cx * cx + cy * cy + cz * cz), dot))
            hn += lambda2 * (ang if ang < 90.0 else 90.0) * shrink
        return hn

    return heuristic


def state_search(
    lg: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    lambda1: float,
    lambda2: float,
    allowed: list[int],
    within: dict[int, int] | None = None,
    max_expanded: int | None = None,
    start_dir: int = NO_MOVE,
    goal_dir: int | None = None,
) -> tuple[int, dict[int, int], int]:
    """A* over states ``cell·27 + d`` (``d`` the incoming move, 26 for the start).

    ``within``: restrict the search to these cells, ``{cell: legal moves that stay among
    them}`` (:func:`~tgaco_jax.planners.refine.tube_moves`), instead of the whole map's
    legal mask; ``max_expanded``: give up (returning ``-2``) once that many states have been
    expanded without reaching the goal. ``start_dir``: the move that entered the start (its
    first move then pays that turn and is held to the turn limit; default none); ``goal_dir``:
    only the goal state entered by this move counts (the goal cell entered otherwise is a
    dead end); default any. Both let a stretch of a longer path be searched on its own.

    Returns the goal state reached (``-1`` if none), the parent links and the number of
    expanded states. Ties in ``f`` go to the smaller ``h``, then to the smaller state index.
    """
    shape = lg.shape
    _, Y, Z = shape
    sx, sy, sz = (int(v) for v in start)
    gx, gy, gz = (int(v) for v in goal)
    mask = memoryview(np.ascontiguousarray(lg).reshape(-1).data) if within is None else within
    successors = _successor_table(shape, lambda1, lambda2)
    heuristic = _state_heuristic(shape, goal, lambda1, lambda2)
    start_c = (sx * Y + sy) * Z + sz
    goal_c = (gx * Y + gy) * Z + gz
    start_s = start_c * N_DIRS + start_dir
    goal_s = -1 if goal_dir is None else goal_c * N_DIRS + goal_dir
    inf = math.inf

    # Sparse per-query state (dicts): memory grows with the states touched, not 27·X·Y·Z.
    dist: dict[int, float] = {start_s: 0.0}
    hval: dict[int, float] = {}
    parent: dict[int, int] = {}
    # 27 bytes a cell of the map, unless that is over CLOSED_BYTES (a 62 M-cell map: 1.7 GB)
    # or the search is held within a few thousand cells: then a dict of the states seen
    dense = within is None and lg.size * N_DIRS <= CLOSED_BYTES
    closed: Any = bytearray(lg.size * N_DIRS) if dense else defaultdict(int)
    h0 = heuristic(start_c, start_dir)
    heap = [(h0, h0, start_s)]
    push, pop = heapq.heappush, heapq.heappop
    expanded = 0
    while heap:
        _, _, cur = pop(heap)
        if closed[cur]:
            continue
        cell, d = divmod(cur, N_DIRS)
        if cell == goal_c:
            if goal_s < 0 or cur == goal_s:
                return cur, parent, expanded
            closed[cur] = 1  # the goal cell entered by another move: not an end, not a way on
            continue
        if expanded == max_expanded:
            return -2, parent, expanded
        closed[cur] = 1
        expanded += 1
        gc = dist[cur]
        for soff, coff, step, m in successors(mask[cell] & allowed[d], d):
            nb = cur + soff
            if closed[nb]:
                continue
            ng = gc + step
            dn = dist.get(nb, inf)
            if ng < dn:
                if dn == inf:  # first reached
                    hn = hval[nb] = heuristic(cell + coff, m)
                else:
                    hn = hval[nb]
                dist[nb] = ng
                parent[nb] = cur
                push(heap, (ng + hn, hn, nb))
    return -1, parent, expanded
