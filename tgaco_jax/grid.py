"""The geometry of the 26-connected voxel grid, once: moves, lengths, pitch, turns, indexing.

Every module that needs a move table, an octile distance or a flat index takes it from
here (NumPy constants; the JAX code wraps them with ``jnp.asarray`` where it needs them).

* :data:`MOVES` — the 26 neighbour offsets in one fixed order (lexicographic in dx, dy, dz);
* :data:`MOVE_LENGTHS`, :data:`MOVE_PITCH_DEG`, :data:`TURN_DEG` — the step length ``l``,
  the pitch of Eq. (3) and the turn angle ``θ`` of Eq. (1)/(2) between two moves;
* :data:`NO_MOVE` and :data:`TURN_EXT` — the "incoming move" of a start cell (no turn);
* :func:`octile` — the exact free-space path length, the admissible heuristic of every
  search; :func:`flat_index`, :func:`unflatten`, :func:`flat_offsets` — row-major indexing.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .errors import InputError

__all__ = [
    "MOVES",
    "N_MOVES",
    "NO_MOVE",
    "MOVE_LOOKUP",
    "MOVE_LENGTHS",
    "MOVE_TYPE",
    "TYPE_LENGTHS",
    "MOVE_PITCH_DEG",
    "TURN_DEG",
    "TURN_EXT",
    "TURN_CLASS",
    "TURN_CLASS_DEG",
    "CORNER_RULES",
    "SYMMETRIC_RULES",
    "check_rule",
    "corner_offsets",
    "octile",
    "octile_xyz",
    "flat_index",
    "flat_offsets",
    "unflatten",
    "move_bits",
]

#: The 26 neighbour offsets, in the fixed order used everywhere (lexicographic in dx, dy, dz).
MOVES: np.ndarray = np.array(
    [m for m in itertools.product((-1, 0, 1), repeat=3) if m != (0, 0, 0)], dtype=np.int32
)  # (26, 3)
N_MOVES: int = 26
#: The "incoming move" of the start cell: no previous move, so no turn.
NO_MOVE: int = 26
#: Step length of each move: 1, √2 or √3.
MOVE_LENGTHS: np.ndarray = np.sqrt((MOVES**2).sum(axis=1)).astype(np.float64)  # (26,)
#: The kind of each move: 0 axis (length 1), 1 face diagonal (√2), 2 body diagonal (√3).
MOVE_TYPE: np.ndarray = (np.abs(MOVES).sum(1) - 1).astype(np.int32)  # (26,)
#: The length of each kind of move, ``float32[3]``: ``Σ l_i = counts @ TYPE_LENGTHS``.
TYPE_LENGTHS: np.ndarray = np.array([1.0, np.sqrt(2.0), np.sqrt(3.0)], np.float32)  # (3,)
#: Pitch of each move in degrees, the geometric angle ``atan2(|dz|, hypot(dx, dy))`` (Eq. 3).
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


#: ``TURN_DEG[a, b]``: the angle θ in degrees between move ``a`` and the next move ``b``.
TURN_DEG: np.ndarray = _turn_table()  # (26, 26)
#: :data:`TURN_DEG` with a zero row and column for :data:`NO_MOVE`, ``float32[27, 27]``.
TURN_EXT: np.ndarray = np.zeros((27, 27), np.float32)  # (27, 27)
TURN_EXT[:26, :26] = TURN_DEG

#: The distinct turn angles between two moves, ``float32[K]`` (0° first), and the class of
#: every pair: ``TURN_EXT[a, b] == TURN_CLASS_DEG[TURN_CLASS[a, b]]``. A sum of turns is then
#: ``counts @ TURN_CLASS_DEG`` with integer counts: exact and the same in every order.
TURN_CLASS_DEG: np.ndarray = np.unique(TURN_EXT)  # (K,)
TURN_CLASS: np.ndarray = np.searchsorted(TURN_CLASS_DEG, TURN_EXT).astype(np.int32)  # (27, 27)

#: ``MOVE_LOOKUP[dx+1, dy+1, dz+1]``: the index of move (dx, dy, dz) in :data:`MOVES`; −1 for (0, 0, 0).
MOVE_LOOKUP: np.ndarray = -np.ones((3, 3, 3), dtype=np.int32)  # (3, 3, 3)
MOVE_LOOKUP[tuple((MOVES + 1).T)] = np.arange(N_MOVES, dtype=np.int32)

CORNER_RULES: tuple[str, ...] = ("strict", "sides", "none")
#: The rules under which every legal move can be undone: ``legal(c, m) == legal(c + m, -m)``
#: (``strict``: both ways span the same box; ``none``: both ends free). ``sides`` is not one:
#: a body diagonal checks the axis neighbours of its own start.
SYMMETRIC_RULES: tuple[str, ...] = ("strict", "none")


def check_rule(rule: str) -> str:
    """Return ``rule`` if it is a known corner rule, else raise ``ValueError``."""
    if rule not in CORNER_RULES:
        raise InputError(f"unknown corner rule {rule!r}; allowed: {', '.join(CORNER_RULES)}")
    return rule


def corner_offsets(move: Sequence[int], rule: str) -> list[tuple[int, ...]]:
    """Offsets (relative to the current cell) that must be free for ``move`` under ``rule``.

    The target offset itself is always included (DESIGN §1):

    * ``strict``: every cell of the 2×2×2 (or 2×2) box spanned by the two cells;
    * ``sides``: the axis neighbours of the move (each single non-zero component);
    * ``none``: only the target cell.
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
    choices = [(0, v) if v != 0 else (0,) for v in d]
    return sorted(e for e in itertools.product(*choices) if e != (0, 0, 0))


_SQRT2 = 2.0**0.5
_SQRT3 = 3.0**0.5


def octile_xyz(dx, dy, dz):
    """The 3D octile distance of the offset ``(dx, dy, dz)``: Python numbers, NumPy or JAX arrays.

    With the sorted absolute offsets ``a ≥ b ≥ c``: ``√3·c + √2·(b − c) + (a − b)``, the
    length of the shortest 26-move path on an empty grid (``c`` body diagonals, ``b − c``
    face diagonals, ``a − b`` axis moves): an admissible, consistent lower bound of Σ l_i,
    exact where nothing is in the way. Written with ``abs`` and arithmetic only (no sort, no
    reduction over a size-3 axis), so one function serves NumPy and the compiled walk; the numba
    searches of :mod:`tgaco_jax.exact` sum it in the same order.
    """
    ax, ay, az = abs(dx), abs(dy), abs(dz)
    hi = _max(ax, _max(ay, az))
    lo = _min(ax, _min(ay, az))
    mid = ax + ay + az - hi - lo
    return _SQRT3 * lo + _SQRT2 * (mid - lo) + (hi - mid)


def _max(a, b):
    return (a + b + abs(a - b)) * 0.5


def _min(a, b):
    return (a + b - abs(a - b)) * 0.5


def octile(delta):
    """:func:`octile_xyz` of offsets ``delta`` (``[..., 3]``, NumPy or JAX)."""
    return octile_xyz(delta[..., 0], delta[..., 1], delta[..., 2])


def flat_index(cells, shape: Sequence[int]):
    """Row-major flat index of ``cells`` (``int[..., 3]``, NumPy or JAX) in a map of ``shape``."""
    return (cells[..., 0] * shape[1] + cells[..., 1]) * shape[2] + cells[..., 2]


def flat_offsets(shape: Sequence[int]) -> np.ndarray:
    """The flat-index offset of every move in a row-major map of ``shape``, ``int64[26]``."""
    _, Y, Z = (int(v) for v in shape)
    return MOVES.astype(np.int64) @ np.array([Y * Z, Z, 1], np.int64)


def unflatten(flat, shape: Sequence[int]) -> np.ndarray:
    """Cells ``int64[K, 3]`` of the flat indices ``flat`` in a map of ``shape``."""
    idx = np.asarray(flat, dtype=np.int64)
    return np.stack(np.unravel_index(idx, tuple(shape)), axis=-1).astype(np.int64)


def move_bits(ok) -> int:
    """The 26-bit mask (as in a legal-move mask) of the moves where ``ok bool[26]`` holds."""
    return int(sum(1 << m for m in range(N_MOVES) if ok[m]))
