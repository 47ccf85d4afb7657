"""Path metrics and the validity check of paper §2.2 (Eqs. 1–4). NumPy, used by every planner.

A path is ``int[K, 3]``, the cells from start to goal, each step one of the 26 moves.
Angles are in degrees (the paper's tables report degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError, show
from .grid import (
    MOVE_LENGTHS,
    MOVE_LOOKUP,
    MOVE_PITCH_DEG,
    MOVES,
    TURN_DEG,
    check_rule,
    corner_offsets,
)
from .problem import ANGLE_TOL_DEG, LENGTH_TOL, Problem, make_problem, pitch_mask, turn_mask
from .world import World, as_occupancy

__all__ = [
    "PathMetrics",
    "move_indices",
    "segment_lengths",
    "distance",
    "turn_angles_deg",
    "total_angle_deg",
    "attitude_changes",
    "ATTITUDE_COUNTS",
    "pitch_angles_deg",
    "objective",
    "path_metrics",
    "check_path",
    "is_valid_path",
    "first_revisit",
]

#: re-exported from :mod:`tgaco_jax.problem`, where the limits live
__all__ += ["ANGLE_TOL_DEG", "LENGTH_TOL"]


def _as_path(path) -> np.ndarray:
    try:
        p = np.asarray(path)
    except (ValueError, TypeError):  # ragged lists: cells of different lengths
        raise InputError(f"a path must be an array of shape (K, 3), got {show(path)}") from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"a path must be an array of shape (K, 3), got shape {p.shape}")
    if p.shape[0] == 0:
        raise InputError("a path must contain at least one cell")
    if p.dtype.kind not in "iuf" or (p.dtype.kind == "u" and p.dtype.itemsize == 8):
        raise InputError(
            f"a path must hold integer cell coordinates (int64 at most), got dtype {p.dtype}"
        )
    if not np.issubdtype(p.dtype, np.integer):
        if not np.all(np.isfinite(p)) or not np.all(p == np.round(p)):
            raise InputError("a path must hold integer cell coordinates")
        p = p.astype(np.int64)
    return p.astype(np.int64)


def move_indices(path) -> np.ndarray:
    """Index into :data:`MOVES` of every step of ``path``, ``int[K-1]``.

    Raises ``ValueError`` naming the first step that is not one of the 26 moves.
    """
    p = _as_path(path)
    d = np.diff(p, axis=0)
    bad = np.abs(d).max(axis=1, initial=0) > 1 if len(d) else np.zeros(0, bool)
    if len(d):
        bad |= (d == 0).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"step {i} from {tuple(int(v) for v in p[i])} to {tuple(int(v) for v in p[i + 1])} "
            "is not one of the 26 moves"
        )
    return MOVE_LOOKUP[tuple((d + 1).T)].astype(np.int64) if len(d) else np.zeros(0, np.int64)


def segment_lengths(path) -> np.ndarray:
    """``l_i`` of Eq. (1): the length of every step (1, √2 or √3)."""
    return MOVE_LENGTHS[move_indices(path)]


def distance(path) -> float:
    """``Σ l_i``, the path length (Eqs. 1 and 4)."""
    return float(segment_lengths(path).sum())


def turn_angles_deg(path) -> np.ndarray:
    """``θ_j`` of Eq. (1): the angle between consecutive moves, in degrees, ``float[K-2]``."""
    m = move_indices(path)
    if len(m) < 2:
        return np.zeros(0)
    return TURN_DEG[m[:-1], m[1:]]


def total_angle_deg(path) -> float:
    """``Σ θ_j`` in degrees."""
    return float(turn_angles_deg(path).sum())


#: The ways of counting a path's attitude changes (:func:`attitude_changes`).
ATTITUDE_COUNTS: tuple[str, ...] = ("moves", "axes", "heading_climb")


def attitude_changes(path, count: str = "moves") -> int:
    """A path's attitude changes, counted one of three ways (``count``):

    * ``moves`` (the project's ``turns``): the steps whose move vector differs from the
      previous one, the number of ``θ_j > 0``;
    * ``axes``: for every turn, how many of the move's three components (dx, dy, dz)
      change — a turn from (1, 0, 0) to (1, 1, 0) is 1, to (0, 1, 0) or (1, 1, 1) is 2;
    * ``heading_climb``: heading (the horizontal direction, when both moves have one) and
      climb (the pitch, signed) counted as separate changes — a level 45° turn is 1, a turn
      from (1, 0, 0) to (1, 1, 1) is 2.

    The paper does not say how it counts (its tables give Σθ per change of 31–34° in 8 of 9
    rows, below the smallest turn between two moves, 35.26°, so it does not count ``moves``):
    ``experiments/attitude.py`` measures which count fits its ratio. Integer move vectors
    throughout, never an ``acos`` (DESIGN §2).
    """
    if count not in ATTITUDE_COUNTS:
        raise InputError(f"unknown attitude count {count!r}; allowed: {', '.join(ATTITUDE_COUNTS)}")
    m = move_indices(path)
    if len(m) < 2:
        return 0
    a, b = MOVES[m[:-1]].astype(np.int64), MOVES[m[1:]].astype(np.int64)
    if count == "moves":
        return int(np.count_nonzero(m[1:] != m[:-1]))
    if count == "axes":
        return int(np.count_nonzero(a != b))
    # heading: the horizontal direction (dx, dy) up to its length, compared by the cross and
    # dot products (exact on integers); climb: the pitch's sign and size (dz against |dx, dy|)
    ha, hb = a[:, :2], b[:, :2]
    both = ha.any(1) & hb.any(1)
    cross = ha[:, 0] * hb[:, 1] - ha[:, 1] * hb[:, 0]
    dot = (ha * hb).sum(1)
    heading = both & ((cross != 0) | (dot < 0))
    climb = (a[:, 2] != b[:, 2]) | (np.abs(ha).sum(1) != np.abs(hb).sum(1))
    climb &= ~((a[:, 2] == 0) & (b[:, 2] == 0))
    return int(np.count_nonzero(heading) + np.count_nonzero(climb))


def pitch_angles_deg(path) -> np.ndarray:
    """The pitch of every step, ``atan2(|dz|, hypot(dx, dy))`` in degrees (Eq. 3).

    Eq. (3) divides ``|b_i|`` by the segment length, which is the sine of the pitch, and
    compares it with a tangent; we use the true geometric angle instead.
    """
    return MOVE_PITCH_DEG[move_indices(path)]


def objective(
    path, lambda1: float = 0.8, lambda2: float = 0.2, *, problem: Problem | None = None
) -> float:
    """Eq. (1): ``f = λ1·Σ l_i + λ2·Σ θ_j``; ``problem`` gives λ1, λ2 and the unit of θ
    (without it θ is in degrees)."""
    if problem is not None:
        return problem.objective(distance(path), total_angle_deg(path))
    return float(lambda1 * distance(path) + lambda2 * total_angle_deg(path))


@dataclass(frozen=True)
class PathMetrics:
    """The figures every planner reports about its path (DESIGN §5)."""

    distance: float  # Σ l_i
    total_angle_deg: float  # Σ θ_j, degrees
    turns: int  # attitude changes, the number of θ_j > 0
    objective: float  # Eq. (1)
    axis_changes: int  # attitude changes counted per changed component (see attitude_changes)
    heading_climb_changes: int  # heading and climb changes counted apart
    max_turn_deg: float  # the largest θ_j (0 for paths with fewer than two steps)
    max_pitch_deg: float  # the largest pitch of a step
    n_cells: int  # K


def path_metrics(
    path, lambda1: float = 0.8, lambda2: float = 0.2, *, problem: Problem | None = None
) -> PathMetrics:
    """Compute all metrics of ``path`` at once; ``problem`` gives λ1, λ2 of Eq. (1) and the
    unit of θ in it (without it θ is in degrees; ``total_angle_deg`` is degrees either way)."""
    if problem is not None:
        lambda1, lambda2 = problem.lambda1, problem.lambda2_per_deg
    m = move_indices(path)
    dist = float(MOVE_LENGTHS[m].sum())
    theta = TURN_DEG[m[:-1], m[1:]] if len(m) > 1 else np.zeros(0)
    ang = float(theta.sum())
    return PathMetrics(
        distance=dist,
        total_angle_deg=ang,
        turns=int(np.count_nonzero(m[1:] != m[:-1])) if len(m) > 1 else 0,
        objective=float(lambda1 * dist + lambda2 * ang),
        axis_changes=attitude_changes(path, "axes"),
        heading_climb_changes=attitude_changes(path, "heading_climb"),
        max_turn_deg=float(theta.max(initial=0.0)),
        max_pitch_deg=float(MOVE_PITCH_DEG[m].max(initial=0.0)),
        n_cells=int(len(m) + 1),
    )


_CORNER_TABLES: dict[str, np.ndarray] = {}


def _corner_table(rule: str) -> np.ndarray:
    """``int[26, 7, 3]``: for each move, the offsets that must be free under ``rule``
    (:func:`~tgaco_jax.world.corner_offsets`), padded with the target offset."""
    if rule not in _CORNER_TABLES:
        t = np.zeros((26, 7, 3), np.int64)
        for mi, d in enumerate(MOVES):
            offs = corner_offsets(d, rule)
            t[mi] = offs + [tuple(int(v) for v in d)] * (7 - len(offs))
        _CORNER_TABLES[rule] = t
    return _CORNER_TABLES[rule]


def check_path(
    path,
    occupancy,
    start=None,
    goal=None,
    *,
    rule: str = "strict",
    problem: Problem | None = None,
    max_turn_deg: float = 180.0,
    max_pitch_deg: float = 90.0,
    l_max: float = math.inf,
) -> str | None:
    """The project's validity check. Returns ``None`` for a valid path, else the first violation.

    Checked in order: shape and integer cells; running from ``start`` to ``goal``; every
    cell inside the map and free; every step one of the 26 moves; no cell visited twice; no
    corner cut under ``rule``; every turn ``θ_j ≤ max_turn_deg`` (Eq. 2); every pitch
    ``≤ max_pitch_deg`` (Eq. 3); ``Σ l_i ≤ l_max`` (Eq. 4).

    ``occupancy`` may be a :class:`~tgaco_jax.world.World`: then its start, goal and corner
    rule are checked (``start``, ``goal`` and ``rule`` must not be given as well). With a
    ``problem`` its limits are checked; without one, the keyword limits (by default no turn,
    pitch or length limit).
    """
    if isinstance(occupancy, World):
        if start is not None or goal is not None or rule != "strict":
            raise InputError("check_path: a World carries its start, goal and rule; pass none")
        occupancy, start, goal, rule = (
            occupancy.occupancy,
            occupancy.start,
            occupancy.goal,
            occupancy.rule,
        )
    if problem is not None:
        if not isinstance(problem, Problem):
            problem = make_problem(problem, where="check_path: problem")
        max_turn_deg, max_pitch_deg = problem.max_turn_deg, problem.max_pitch_deg
        l_max = problem.l_max
    else:
        make_problem(  # the keyword limits mean what a Problem's do
            max_turn_deg=max_turn_deg, max_pitch_deg=max_pitch_deg, l_max=l_max, where="check_path"
        )
    check_rule(rule)
    occ = as_occupancy(occupancy)
    try:
        p = _as_path(path)
    except ValueError as e:
        return str(e)
    if start is not None and tuple(p[0]) != tuple(int(v) for v in start):
        return f"path starts at {_c(p[0])}, not at the start {_c(start)}"
    if goal is not None and tuple(p[-1]) != tuple(int(v) for v in goal):
        return f"path ends at {_c(p[-1])}, not at the goal {_c(goal)}"
    msg = _cells_problem(p, occ)
    if msg is not None:
        return msg
    try:
        m = move_indices(p)
    except ValueError as e:
        return str(e)
    return (
        first_revisit(p)
        or _corner_problem(p, m, occ, rule)
        or _limit_problem(p, m, max_turn_deg, max_pitch_deg, l_max)
    )


def _c(cell) -> tuple[int, ...]:
    return tuple(int(v) for v in cell)


def _cells_problem(p: np.ndarray, occ: np.ndarray) -> str | None:
    """The first cell outside the map or blocked."""
    shape = np.array(occ.shape)
    outside = np.any((p < 0) | (p >= shape), axis=1)
    inside = np.where(outside[:, None], 0, p)
    bad = outside | occ[tuple(inside.T)]
    if not bad.any():
        return None
    i = int(np.argmax(bad))
    if outside[i]:
        return f"cell {i} {_c(p[i])} is outside the map of shape {tuple(occ.shape)}"
    return f"cell {i} {_c(p[i])} is blocked"


def first_revisit(path) -> str | None:
    """The first step of ``path`` that returns to a cell it has visited, said in words, or
    ``None`` when every cell is visited once (a path is simple)."""
    p = np.asarray(path).reshape(-1, 3)
    _, first, inverse = np.unique(p, axis=0, return_index=True, return_inverse=True)
    earlier = first[inverse.ravel()]  # (K,) the first index of each cell's coordinates
    again = np.flatnonzero(earlier != np.arange(len(p)))
    if len(again) == 0:
        return None
    k = int(again[0])
    return (
        f"step {k - 1} from {_c(p[k - 1])} to {_c(p[k])} revisits cell {int(earlier[k])}; "
        "a path visits each cell at most once"
    )


def _corner_problem(p: np.ndarray, m: np.ndarray, occ: np.ndarray, rule: str) -> str | None:
    """The first step that cuts a corner under ``rule``."""
    if not len(m):
        return None
    shape = np.array(occ.shape)
    offs = _corner_table(rule)[m]  # (K-1, 7, 3): the cells each step needs free
    cells = p[:-1, None, :] + offs
    out = np.any((cells < 0) | (cells >= shape), axis=2)
    safe = np.where(out[..., None], 0, cells)
    cut = out | occ[tuple(np.moveaxis(safe, -1, 0))]
    if not cut.any():
        return None
    i, k = (int(v) for v in np.argwhere(cut)[0])
    return (
        f"step {i} from {_c(p[i])} to {_c(p[i + 1])} "
        f"cuts the corner at {_c(cells[i, k])} under rule {rule!r}"
    )


def _limit_problem(p, m, max_turn_deg, max_pitch_deg, l_max) -> str | None:
    """The first turn (Eq. 2), pitch (Eq. 3) or the length (Eq. 4) over its limit."""
    if len(m) > 1:
        theta = TURN_DEG[m[:-1], m[1:]]
        over = ~turn_mask(max_turn_deg, theta)
        if over.any():
            j = int(np.argmax(over))
            return f"turn {j} at cell {_c(p[j + 1])} is {theta[j]:.2f} deg > max_turn_deg {max_turn_deg:g}"
    pitch = MOVE_PITCH_DEG[m]
    over = ~pitch_mask(max_pitch_deg, pitch)
    if over.any():
        i = int(np.argmax(over))
        return (
            f"step {i} from {_c(p[i])} pitches {pitch[i]:.2f} deg > max_pitch_deg {max_pitch_deg:g}"
        )
    dist = float(MOVE_LENGTHS[m].sum())
    if dist > l_max + LENGTH_TOL:
        return f"path length {dist:.4f} > l_max {l_max:g}"
    return None


def is_valid_path(path, occupancy, start=None, goal=None, **limits) -> bool:
    """``True`` when :func:`check_path` finds no violation."""
    return check_path(path, occupancy, start, goal, **limits) is None
