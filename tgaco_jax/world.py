"""The world model of paper §2.1: occupancy, the 26 moves, corner rules and legal-move masks.

Conventions (DESIGN §1):

* a map is ``bool[X, Y, Z]`` with **True = blocked**; outside the box is blocked;
* cells are integer ``(x, y, z)``; a cell is a point in space;
* a move goes to one of the 26 neighbours, in the fixed order of :data:`MOVES`;
* the corner rule decides which cells besides the target must be free:

  - ``"strict"`` (default, the MovingAI voxel benchmarks): every cell of the 2×2×2 (or
    2×2) box spanned by the two cells;
  - ``"sides"``: the axis neighbours of the move, i.e. the cells reached by each single
    non-zero component of the move (for a 3D diagonal the three face neighbours);
  - ``"none"``: only the target cell.

The legality of the 26 moves of every cell depends only on the map and the rule, so it is
computed once per map as a 26-bit mask per cell (:func:`legal_move_mask`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

__all__ = [
    "MOVES",
    "MOVE_LOOKUP",
    "octile",
    "MOVE_LENGTHS",
    "MOVE_PITCH_DEG",
    "TURN_DEG",
    "N_MOVES",
    "CORNER_RULES",
    "World",
    "as_occupancy",
    "check_rule",
    "parse_cell",
    "check_cell",
    "legal_move_mask",
    "corner_offsets",
    "make_world",
    "flat_index",
]

#: The 26 neighbour offsets, in the fixed order used everywhere (lexicographic in dx, dy, dz).
MOVES: np.ndarray = np.array(
    [m for m in itertools.product((-1, 0, 1), repeat=3) if m != (0, 0, 0)], dtype=np.int32
)  # (26, 3)
N_MOVES: int = 26
#: Step length of each move: 1, √2 or √3.
MOVE_LENGTHS: np.ndarray = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)  # (26,)
#: Pitch of each move in degrees, the geometric angle ``atan2(|dz|, hypot(dx, dy))``.
MOVE_PITCH_DEG: np.ndarray = np.degrees(
    np.arctan2(np.abs(MOVES[:, 2]), np.hypot(MOVES[:, 0], MOVES[:, 1]))
)  # (26,)


def _turn_table() -> np.ndarray:
    a = MOVES.astype(np.float64)
    cos = (a @ a.T) / np.outer(MOVE_LENGTHS, MOVE_LENGTHS)
    deg = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    # Exact values where the integer vectors say so: identical moves do not turn at all,
    # opposite moves reverse. Never threshold an acos (DESIGN §2).
    same = (MOVES[:, None, :] == MOVES[None, :, :]).all(-1)
    opposite = (MOVES[:, None, :] == -MOVES[None, :, :]).all(-1)
    deg[same] = 0.0
    deg[opposite] = 180.0
    return deg


#: ``TURN_DEG[a, b]``: the angle in degrees between move ``a`` and the next move ``b``.
TURN_DEG: np.ndarray = _turn_table()  # (26, 26)

#: ``MOVE_LOOKUP[dx+1, dy+1, dz+1]``: the index of move (dx, dy, dz) in :data:`MOVES`; −1 for (0, 0, 0).
MOVE_LOOKUP: np.ndarray = -np.ones((3, 3, 3), dtype=np.int32)  # (3, 3, 3)
MOVE_LOOKUP[tuple((MOVES + 1).T)] = np.arange(N_MOVES, dtype=np.int32)


def octile(delta):
    """The 3D octile distance of offsets ``delta`` (``int[..., 3]``, NumPy or JAX).

    With the sorted absolute offsets ``a ≥ b ≥ c``: ``a + (√2−1)·b + (√3−√2)·c``, the length
    of the shortest 26-move path on an empty grid: an admissible, consistent lower bound of
    Σ l_i, exact where nothing is in the way.
    """
    d = abs(delta)
    a = d.max(-1)
    c = d.min(-1)
    b = d.sum(-1) - a - c
    return a + (2.0**0.5 - 1.0) * b + (3.0**0.5 - 2.0**0.5) * c


CORNER_RULES: tuple[str, ...] = ("strict", "sides", "none")


class World(NamedTuple):
    """A map ready for planning. Arrays may be NumPy or JAX arrays.

    The legal-move mask already contains the map bounds, obstacles and the corner rule.
    """

    occupancy: np.ndarray  # bool[X, Y, Z], True = blocked
    legal: np.ndarray  # uint32[X, Y, Z], bit m set when move MOVES[m] is legal from the cell
    start: np.ndarray  # int32[3]
    goal: np.ndarray  # int32[3]
    rule: str = "strict"  # the corner rule the legal mask was computed under


def check_rule(rule: str) -> str:
    """Return ``rule`` if it is a known corner rule, else raise ``ValueError``."""
    if rule not in CORNER_RULES:
        raise ValueError(f"unknown corner rule {rule!r}; allowed: {', '.join(CORNER_RULES)}")
    return rule


def as_occupancy(array, *, name: str = "map", free_is_one: bool = False) -> np.ndarray:
    """Validate a 3D occupancy array and return it as ``bool[X, Y, Z]`` (True = blocked).

    Args:
      array: a boolean array, or a numeric array holding only 0 and 1.
      name: how the array is named in error messages (a file name, for example).
      free_is_one: the paper's convention (§2.1): 0 = obstacle, 1 = free. Off by default,
        where 1/True = blocked.
    """
    a = np.asarray(array)
    if a.ndim != 3:
        raise ValueError(f"{name}: occupancy must be a 3D array, got shape {a.shape}")
    if min(a.shape) < 1:
        raise ValueError(f"{name}: occupancy must have at least one cell per axis, got {a.shape}")
    if a.dtype == np.bool_:
        occ = a
    elif np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating):
        bad = ~((a == 0) | (a == 1))
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise ValueError(
                f"{name}: occupancy must be boolean-like (only 0 and 1), found {a[idx]!r} at {idx}"
            )
        occ = a.astype(bool)
    else:
        raise TypeError(
            f"{name}: occupancy must be a boolean or 0/1 numeric array, got dtype {a.dtype}"
        )
    if free_is_one:
        occ = ~occ
    return np.ascontiguousarray(occ)


def parse_cell(value, *, what: str = "cell") -> np.ndarray:
    """Turn ``"x,y,z"`` or a 3-sequence of integers into ``int32[3]``."""
    if isinstance(value, str):
        parts = [p.strip() for p in value.split(",")]
        try:
            vals = [int(p) for p in parts]
        except ValueError:
            raise ValueError(f"{what}: expected three integers 'x,y,z', got {value!r}") from None
    else:
        if any(isinstance(v, bool | np.bool_) for v in np.ravel(np.asarray(value, dtype=object))):
            raise ValueError(f"{what}: coordinates must be integers, not booleans, got {value!r}")
        arr = np.asarray(value)
        if arr.shape != (3,):
            raise ValueError(f"{what}: expected three integers (x, y, z), got {value!r}")
        if not np.issubdtype(arr.dtype, np.integer):
            if not np.all(np.asarray(arr, dtype=float) == np.round(np.asarray(arr, dtype=float))):
                raise ValueError(f"{what}: coordinates must be integers, got {value!r}")
        vals = [int(v) for v in arr]
    if len(vals) != 3:
        raise ValueError(f"{what}: expected three integers 'x,y,z', got {value!r}")
    if any(abs(v) > 2**31 - 1 for v in vals):
        raise ValueError(f"{what}: coordinates {tuple(vals)} are too large for any map")
    return np.array(vals, dtype=np.int32)


def check_cell(occupancy: np.ndarray, cell, *, what: str = "cell") -> np.ndarray:
    """Validate that ``cell`` lies inside the map and is free; return it as ``int32[3]``."""
    c = parse_cell(cell, what=what)
    shape = occupancy.shape
    if np.any(c < 0) or np.any(c >= np.array(shape)):
        raise ValueError(
            f"{what} {tuple(int(v) for v in c)} is outside the map of shape {tuple(shape)}; "
            f"allowed: 0 <= x < {shape[0]}, 0 <= y < {shape[1]}, 0 <= z < {shape[2]}"
        )
    if occupancy[tuple(c)]:
        raise ValueError(f"{what} {tuple(int(v) for v in c)} is on a blocked cell")
    return c


def corner_offsets(move: Sequence[int], rule: str) -> list[tuple[int, int, int]]:
    """Offsets (relative to the current cell) that must be free for ``move`` under ``rule``.

    The target offset itself is always included.
    """
    check_rule(rule)
    d = tuple(int(v) for v in move)
    if rule == "none":
        return [d]
    if rule == "sides":
        out = {d}
        for axis in range(3):
            if d[axis] != 0:
                e = [0, 0, 0]
                e[axis] = d[axis]
                out.add(tuple(e))
        return sorted(out)
    # strict: every cell of the box spanned by the two cells, except the current one
    choices = [(0, v) if v != 0 else (0,) for v in d]
    return sorted(e for e in itertools.product(*choices) if e != (0, 0, 0))


def legal_move_mask(occupancy: np.ndarray, rule: str = "strict") -> np.ndarray:
    """The 26-bit legal-move mask of every cell, ``uint32[X, Y, Z]`` (once per map).

    Bit ``m`` is set when ``MOVES[m]`` from this (free) cell stays inside the map, lands on
    a free cell and passes the corner rule. Blocked cells have mask 0.
    """
    occ = as_occupancy(occupancy)
    check_rule(rule)
    X, Y, Z = occ.shape
    free = np.pad(~occ, 1, constant_values=False)  # outside the box is blocked

    def free_at(e) -> np.ndarray:
        return free[1 + e[0] : 1 + e[0] + X, 1 + e[1] : 1 + e[1] + Y, 1 + e[2] : 1 + e[2] + Z]

    cache: dict[tuple[int, int, int], np.ndarray] = {}
    mask = np.zeros(occ.shape, dtype=np.uint32)
    here = ~occ
    for m, d in enumerate(MOVES):
        ok = here.copy()
        for e in corner_offsets(d, rule):
            if e not in cache:
                cache[e] = free_at(e)
            ok &= cache[e]
        mask |= ok.astype(np.uint32) << np.uint32(m)
    return mask


def flat_index(cells: np.ndarray, shape: Sequence[int]) -> np.ndarray:
    """Row-major flat index of ``cells`` (``int[..., 3]``) in a map of ``shape``."""
    c = np.asarray(cells)
    return (c[..., 0] * shape[1] + c[..., 1]) * shape[2] + c[..., 2]


def make_world(occupancy, start, goal, rule: str = "strict") -> World:
    """Validate a map, a start and a goal, and precompute the legal-move mask (NumPy)."""
    occ = as_occupancy(occupancy)
    s = check_cell(occ, start, what="start")
    g = check_cell(occ, goal, what="goal")
    if np.array_equal(s, g):
        raise ValueError(f"start and goal are the same cell {tuple(int(v) for v in s)}")
    return World(occupancy=occ, legal=legal_move_mask(occ, rule), start=s, goal=g, rule=rule)
