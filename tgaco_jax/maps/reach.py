"""Reachability on a voxel map: the fewest moves between cells, by a vectorised BFS.

Used by the generators (every generated map keeps its goal reachable) and by the colony's
failure messages (is the goal reachable at all, and how many moves does it take).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..world import MOVES, N_MOVES, flat_index, legal_move_mask, parse_cell

__all__ = ["step_distances", "moves_between", "reachable", "cell_in"]


def _wavefront(legal: np.ndarray, start: np.ndarray, goal: np.ndarray | None) -> np.ndarray:
    """BFS over the legal-move mask from ``start``; ``int32[X*Y*Z]`` steps, -1 = not reached.

    Stops as soon as ``goal`` (when given) is reached. Each level is a handful of vectorised
    operations on the frontier's flat indices, so the cost is about 26 × the reached cells.
    """
    shape = legal.shape
    flat = legal.ravel()  # uint32[N]
    offsets = flat_index(MOVES.astype(np.int64), shape)  # int64[26], flat offset of each move
    dist = np.full(flat.size, -1, dtype=np.int32)  # int32[N]
    owner = np.empty(flat.size, dtype=np.int64)  # int64[N], scratch for removing duplicates
    s = int(flat_index(start.astype(np.int64), shape))
    g = None if goal is None else int(flat_index(goal.astype(np.int64), shape))
    dist[s] = 0
    frontier = np.array([s], dtype=np.int64)  # int64[F]
    level = 0
    while frontier.size and (g is None or dist[g] < 0):
        bits = flat[frontier]  # uint32[F]
        parts = [
            frontier[(bits >> np.uint32(m)) & np.uint32(1) != 0] + offsets[m]
            for m in range(N_MOVES)
        ]
        nxt = np.concatenate(parts)  # int64[M], may repeat cells
        nxt = nxt[dist[nxt] < 0]
        k = np.arange(nxt.size)
        owner[nxt] = k  # whichever write wins, exactly one copy of each cell matches: no sort
        nxt = nxt[owner[nxt] == k]
        level += 1
        dist[nxt] = level
        frontier = nxt
    return dist


def cell_in(shape: tuple[int, int, int], cell, what: str) -> np.ndarray:
    c = parse_cell(cell, what=what)
    if np.any(c < 0) or np.any(c >= np.array(shape)):
        raise InputError(
            f"{what} {tuple(int(v) for v in c)} is outside the map of shape {shape}; "
            f"allowed: 0 <= x < {shape[0]}, 0 <= y < {shape[1]}, 0 <= z < {shape[2]}"
        )
    return c


def step_distances(occupancy: np.ndarray, start, rule: str = "strict") -> np.ndarray:
    """The fewest moves from ``start`` to every cell under ``rule``, ``int32[X, Y, Z]``.

    ``-1`` marks cells that cannot be reached (blocked ones included). A vectorised BFS
    over :func:`tgaco_jax.world.legal_move_mask`; moves are directed (the ``sides`` rule is
    not symmetric for 3D diagonals), so this is the distance *from* ``start``.
    """
    legal = legal_move_mask(occupancy, rule)
    s = cell_in(legal.shape, start, "start")
    if np.asarray(occupancy).astype(bool)[tuple(s)]:
        return np.full(legal.shape, -1, dtype=np.int32)
    return _wavefront(legal, s, None).reshape(legal.shape)


def moves_between(
    occupancy: np.ndarray, start, goal, rule: str = "strict", *, legal: np.ndarray | None = None
) -> int:
    """The fewest moves from ``start`` to ``goal`` under ``rule`` (a BFS that stops at the
    goal), or ``-1`` when the goal cannot be reached."""
    legal = legal_move_mask(occupancy, rule) if legal is None else np.asarray(legal)
    occ = np.asarray(occupancy).astype(bool)
    s = cell_in(legal.shape, start, "start")
    g = cell_in(legal.shape, goal, "goal")
    if occ[tuple(s)] or occ[tuple(g)]:
        return -1
    if np.array_equal(s, g):
        return 0
    return int(_wavefront(legal, s, g)[flat_index(g.astype(np.int64), legal.shape)])


def reachable(
    occupancy: np.ndarray, start, goal, rule: str = "strict", *, legal: np.ndarray | None = None
) -> bool:
    """Whether ``goal`` can be reached from ``start`` with the 26 moves under ``rule``.

    Both cells must be inside the map; a blocked start or goal is never reachable.
    ``legal``: the map's legal-move mask under ``rule`` when the caller has it (a
    :class:`~tgaco_jax.world.World` does), else it is computed. Well under a second on a
    100³ map.
    """
    legal = legal_move_mask(occupancy, rule) if legal is None else np.asarray(legal)
    occ = np.asarray(occupancy).astype(bool)
    s = cell_in(legal.shape, start, "start")
    g = cell_in(legal.shape, goal, "goal")
    if occ[tuple(s)] or occ[tuple(g)]:
        return False
    if np.array_equal(s, g):
        return True
    return bool(_wavefront(legal, s, g)[flat_index(g.astype(np.int64), legal.shape)] >= 0)
