"""The geodesic distance-to-goal field: the exact shortest-path length from every cell to the goal.

Computed once per map and query: the fixed point ``D[c] = min_m legal(c, m)·(l_m + D[c + m])``
by a compiled Dijkstra (:mod:`tgaco_jax.exact.field`; every cell expanded once). Each relaxation "pulls" along the predecessor's own legal moves, so the field
is right for asymmetric rules too (``sides`` is asymmetric on body diagonals). With the
query's start the search is pruned to the cells that lie on a path from the start at most
``radius`` times the shortest (:func:`geodesic_field`); the radius shrinks on a big map to fit
a budget of cells. Cells outside, and cells that cannot reach the goal, get a large finite
value (never ``inf``, so that a zero weight times the field is exactly zero).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import InputError
from ..grid import (
    MOVE_LENGTHS,
    MOVES,
    SYMMETRIC_RULES,
    check_rule,
    flat_offsets,
    octile,
    octile_xyz,
)

__all__ = [
    "GEO_CELLS",
    "GEO_MIN_RADIUS",
    "GEO_RADIUS",
    "FieldInfo",
    "geodesic_field",
    "unreachable_value",
    "detour_excess",
]


#: the move opposite each move (``MOVES[_OPPOSITE[m]] == -MOVES[m]``)
_OPPOSITE = np.array([int(np.flatnonzero((MOVES == -mv).all(1))[0]) for mv in MOVES], np.int64)


def unreachable_value(shape) -> float:
    """The finite stand-in distance of cells that cannot reach the goal."""
    return float(4.0 * np.sqrt(3.0) * sum(shape))


#: The field reaches at most ``GEO_RADIUS`` times the start's distance from the goal (see
#: :func:`geodesic_field`): every path at most this many times the shortest stays inside.
GEO_RADIUS = 2.0
#: The least radius whatever the budget: every path within 5 % of the shortest is inside.
GEO_MIN_RADIUS = 1.05
#: The default budget of cells (``Config.geo_cells``): about 2 s of search on one core, about
#: what a colony's own run costs on a big map.
GEO_CELLS = 2**22
#: A search whose bound falls short of ``radius·D(start)`` by less than this factor is kept
#: (its actual radius is reported) instead of run again with the exact bound.
_BOUND_TOLERANCE = 1.02


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """What a geodesic field covers: ``radius`` (every path from a start at most this many
    times its shortest lies inside; ``inf``: the whole map), ``cells`` (cells with their exact
    value), ``bound`` (the pruning bound L, ``inf`` without one), ``passes`` (searches run:
    a second when the first bound, guessed from the free-space distance, fell short)."""

    radius: float
    cells: int
    bound: float
    passes: int

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def geodesic_field(
    legal,
    goal,
    starts=None,
    radius: float = GEO_RADIUS,
    rule: str | None = None,
    *,
    max_cells: int | None = None,
    with_info: bool = False,
):
    """``float32[N]``: the shortest-path length from every cell to ``goal`` (flattened).

    ``legal`` is the map's legal-move mask (``uint32[X, Y, Z]``, see
    :func:`tgaco_jax.world.legal_move_mask`); the corner rule is already in it. Exact: a
    Dijkstra in float32 from the goal outward (module docstring).

    With ``starts`` (cells ``[K, 3]``) the search keeps only the cells ``x`` with
    ``D(x) + h(x) <= L``, where ``h(x)`` is the octile distance from ``x`` to the nearest start
    and ``L = radius · max D(start)``. Every cell on a path of length ``P <= L`` from a start
    to the goal is kept (along the path, ``D(x) <= P − |start..x| <= P − h(x)``), and every kept
    cell's own shortest way to the goal stays among the kept cells (``D + h`` does not grow
    along it), so each kept cell has its exact value — the same float32 value, bit for bit,
    as the whole-map field — and the rest get the stand-in of cells that cannot reach the
    goal: to the colony a wall around the paths at most ``radius`` times the shortest. ``L``
    is not known before the search (it needs ``D(start)``): the first search guesses it from
    the free-space (octile) distance and a second one runs with the exact bound when the
    guess falls more than 2 % short. ``starts=None`` or ``radius=inf``: the whole map.

    ``max_cells``: a budget (``None`` or 0: none). When the map has more cells, ``radius``
    is lowered (not below :data:`GEO_MIN_RADIUS`) until the kept region, estimated in free
    space from a sample of the map, holds at most this many cells; obstacles that lengthen
    the way can make it bigger. On the paper's maps nothing changes (they are smaller than the default budget
    and the radius-2 region covers every cell there); on a long query of a 62 M-cell map the
    radius comes out near 1.04 (BENCHMARKS.md).

    ``rule``: the corner rule ``legal`` was made under, when known. Under a rule whose
    moves are reversible (:data:`~tgaco_jax.grid.SYMMETRIC_RULES`) the search reads each
    cell's word once instead of once a move (about 1.5× faster on 62 M cells); ``None``
    assumes nothing. The field is the same either way.

    ``with_info``: return ``(field, FieldInfo)``.
    """
    if not float(radius) >= 1.0:  # NaN too
        raise InputError(
            f"geodesic_field: radius must be a number >= 1 (times the shortest path), got {radius!r}"
        )
    if max_cells is not None and (isinstance(max_cells, bool) or int(max_cells) < 0):
        raise InputError(f"geodesic_field: max_cells must be an integer >= 0, got {max_cells!r}")
    lg = np.ascontiguousarray(np.asarray(legal, np.uint32))
    goal = np.asarray(goal, np.int64).reshape(3)
    sym = rule is not None and check_rule(rule) in SYMMETRIC_RULES
    st = None if starts is None else np.asarray(starts, np.int64).reshape(-1, 3)
    if st is None or not np.isfinite(radius):
        d, cells, _, _ = _dijkstra(lg, goal, None, np.inf, symmetric=sym)
        info = FieldInfo(np.inf, cells, np.inf, 1)
    else:
        d, info = _pruned_field(lg, goal, st, float(radius), max_cells, sym)
    field = jax.device_put(d)  # one copy (jnp.asarray makes a slower one)
    return (field, info) if with_info else field


def _pruned_field(lg, goal, starts, radius, max_cells, symmetric):
    """The search pruned at ``L = radius·max D(start)`` (see :func:`geodesic_field`)."""
    shape = lg.shape
    budget = np.inf
    if max_cells and lg.size > max_cells:
        budget = _budget_bound(lg, goal, starts, max_cells)

    def bound_for(longest: float) -> tuple[float, float]:  # (radius, bound) for D(start)
        rho = min(radius, max(GEO_MIN_RADIUS, budget / longest))
        return rho, rho * longest

    flat_starts = (starts[:, 0] * shape[1] + starts[:, 1]) * shape[2] + starts[:, 2]
    # the first guess: D(start) as in free space (a lower bound)
    _, bound = bound_for(max(float(octile((starts - goal).astype(np.float64)).max()), 1.0))
    passes = 0
    while True:
        passes += 1
        d, cells, pruned, done = _dijkstra(lg, goal, starts, bound, symmetric)
        if not pruned:  # nothing left out: every cell that can reach the goal has its value
            return d, FieldInfo(np.inf, cells, bound, passes)
        if done[flat_starts].all():
            longest = max(float(d[flat_starts].max()), 1.0)
            rho, want = bound_for(longest)
            if bound * _BOUND_TOLERANCE >= want:
                return d, FieldInfo(bound / longest, cells, bound, passes)
            bound = want
        else:  # a start lies beyond the bound, so D(start) > bound: guess 10 % beyond it
            bound = max(bound_for(1.1 * bound)[1], 1.1 * bound)


def _budget_bound(lg, goal, starts, max_cells: int) -> float:
    """The bound ``L`` whose free-space region (``octile(goal, x) + h(x) <= L`` over the free
    cells: a superset of the kept region, as ``D >= octile``) holds ``max_cells`` cells,
    estimated on a sample of about 2^18 cells; ``inf`` when every free cell fits."""
    shape = lg.shape
    stride = max(1, int(np.ceil((lg.size / 2**18) ** (1.0 / 3.0))))
    axes = [np.arange(0, s, stride) for s in shape]
    x, y, z = np.meshgrid(*axes, indexing="ij", sparse=True)
    free = lg[::stride, ::stride, ::stride] != 0
    h = _nearest_octile(x, y, z, starts)
    key = (octile_xyz(x - goal[0], y - goal[1], z - goal[2]) + h)[free]
    n = max_cells // stride**3
    if n >= key.size:
        return np.inf
    return float(np.partition(key, n)[n])


def _nearest_octile(x, y, z, starts) -> np.ndarray:
    """The octile distance from cells ``(x, y, z)`` (broadcastable arrays) to the nearest start."""
    dists = [
        octile_xyz(
            (x - s[0]).astype(np.float32),
            (y - s[1]).astype(np.float32),
            (z - s[2]).astype(np.float32),
        )
        for s in starts
    ]
    return dists[0] if len(dists) == 1 else np.minimum.reduce(np.broadcast_arrays(*dists))


def _dijkstra(
    legal: np.ndarray,
    goal: np.ndarray,
    starts=None,
    bound: float = np.inf,
    symmetric: bool = False,
):
    """The field by the compiled Dijkstra (:func:`tgaco_jax.exact.field.field_search`):
    ``(d, cells, pruned, done)`` with ``d`` the stand-in outside the kept region, ``cells``
    the number of cells with their value, ``pruned`` whether any cell was left out by ``bound``.

    Each kept cell is expanded once, in the order of its value, pulling its predecessors
    ``u`` (``legal(u, m)`` and ``u + m = v``) down to ``l_m + D[v]``. The values are the fixed
    point ``D[c] = min_m legal(c, m)·(l_m + D[c + m])`` in float32, the same field bit for bit
    as relaxing the whole map until nothing changes (the fixed point of positive steps is
    unique).

    With ``starts`` and a finite ``bound``, a predecessor whose value plus its octile
    distance to the nearest start exceeds ``bound`` (and a margin of float rounding: ``D + h``
    cannot grow along a shortest way, but its float32 sum can by an ulp or two) is never
    entered; the cells entered within the margin but beyond ``bound`` are dropped at the end
    unless their final value is inside (see :func:`geodesic_field` for why the kept cells'
    values stay exact).

    ``symmetric``: the rule makes ``legal(u, m)`` equal ``legal(u + m, -m)`` (``strict`` and
    ``none``; not ``sides``), so a front cell's own word says which predecessors may move
    onto it."""
    from ..exact.field import field_search  # numba: compiled (or loaded) on first use

    shape = legal.shape
    prune = starts is not None and np.isfinite(bound)
    limit = np.float32(bound)
    slack = np.float32(bound * (1.0 + 1e-5) + 1e-2) if np.isfinite(bound) else limit
    pulled = np.asarray(starts if prune else np.empty((0, 3)), np.int64).reshape(-1, 3)
    g = int((goal[0] * shape[1] + goal[1]) * shape[2] + goal[2])
    d, done, pruned, fringe = field_search(
        legal.reshape(-1),
        np.asarray(shape, np.int64),
        g,
        pulled,
        np.array([limit, slack], np.float32),
        symmetric,
        flat_offsets(shape).astype(np.int64),
        MOVE_LENGTHS.astype(np.float32),
        _OPPOSITE,
    )
    if len(fringe):  # kept for the float margin only: out unless their final value is inside
        f = np.unique(fringe)
        out = f[d[f] + _cell_octile(f, shape[1] * shape[2], shape[2], pulled) > limit]
        if len(out):
            d[out], done[out], pruned = np.inf, False, True
    np.copyto(d, np.float32(unreachable_value(shape)), where=~done)  # one pass, in place
    return d, int(done.sum()), bool(pruned), done


def _cell_octile(flat, yz: int, z_len: int, starts) -> np.ndarray:
    """:func:`_nearest_octile` of the cells with flat indices ``flat``."""
    x = flat // yz
    r = flat - x * yz
    y = r // z_len
    return _nearest_octile(x, y, r - y * z_len, starts)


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
