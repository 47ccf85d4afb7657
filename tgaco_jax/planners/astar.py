"""A*: the exact shortest path on the 26-connected voxel grid (DESIGN §4, paper §4).

The baseline the paper compares TGACO with. The graph is the world model of DESIGN §1:
26 moves of length 1, √2 or √3, legal under the corner rule as given by the precomputed
26-bit legal-move mask (:func:`tgaco_jax.world.legal_move_mask`). The cost is the path
length ``Σ l_i`` of Eq. (4); the returned :class:`~tgaco_jax.result.PlanResult` still reports
every figure of Eq. (1) (angles, turns, objective), recomputed from the path by
:mod:`tgaco_jax.metrics`.

Implementation: the compiled search of :mod:`tgaco_jax.exact.states` over flat cell
indices (numba; a 4-ary heap, a paged store whose memory grows with the region touched,
the 3D octile heuristic, an early exit when the goal is taken from the heap). Ties in ``f``
are broken by the smaller heuristic (the deeper node), then by the smaller flat index, so
the result is deterministic and open maps expand few nodes. It reproduces the published
optimal costs of the MovingAI Warframe ``Simple`` scenarios (``tests/test_astar.py``);
its speed is in BENCHMARKS.md (``experiments/bench_exact.py``).
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import InputError
from ..exact import ready
from ..exact.status import FOUND, MEMORY
from ..grid import (
    MOVE_LENGTHS,
    N_MOVES,
    check_rule,
    flat_index,
    move_bits,
    octile,
    unflatten,
)
from ..memory import memory_message
from ..problem import pitch_mask
from ..result import PlanResult, failed_result, result_from_path
from ..world import as_occupancy, check_cell, legal_move_mask

__all__ = [
    "astar",
    "plan_astar",
    "astar_limit_hint",
    "octile_distance",
    "check_legal",
    "prepare_query",
    "search_cells",
]


def octile_distance(cells, goal) -> np.ndarray:
    """The 3D octile distance from ``cells`` (``int[..., 3]``) to ``goal`` (``int[3]``).

    :func:`tgaco_jax.grid.octile`: the length of the shortest 26-connected path on an empty
    grid, admissible and consistent for the step lengths 1, √2, √3 of DESIGN §1, and tight
    (exact) where no obstacle is in the way.
    """
    return octile(np.asarray(cells, dtype=np.int64) - np.asarray(goal, dtype=np.int64))


def check_legal(legal, shape: tuple[int, ...]) -> np.ndarray:
    """Validate a precomputed legal-move mask for a map of ``shape``; return it as ``uint32``."""
    lg = np.asarray(legal)
    if lg.shape != tuple(shape):
        raise InputError(
            f"legal-move mask has shape {lg.shape}, but the map has shape {tuple(shape)}"
        )
    if not np.issubdtype(lg.dtype, np.integer):
        raise InputError(f"legal-move mask must be an integer array, got dtype {lg.dtype}")
    return lg.astype(np.uint32, copy=False)


def prepare_query(occupancy, start, goal, rule: str, legal):
    """Validated ``(occupancy, start, goal, legal)`` of one exact query (A* and optimal)."""
    occ = as_occupancy(occupancy)
    check_rule(rule)
    s = check_cell(occ, start, what="start")
    g = check_cell(occ, goal, what="goal")
    if np.array_equal(s, g):
        raise InputError(f"start and goal are the same cell {tuple(int(v) for v in s)}")
    lg = legal_move_mask(occ, rule) if legal is None else check_legal(legal, occ.shape)
    return occ, s, g, lg


def search_cells(
    lg: np.ndarray, start, goal, allowed: int = (1 << N_MOVES) - 1, *, max_bytes: int | None = None
) -> tuple[np.ndarray | None, int, int]:
    """A* over flat cell indices, compiled (:func:`tgaco_jax.exact.states.search`); the
    moves of a cell are ``legal & allowed``.

    Returns ``(path, expanded, status)``: the flat indices of the shortest path (``None``
    when there is none), the number of expanded cells and the search's status
    (:data:`~tgaco_jax.exact.status.FOUND`, ``NO_ROUTE``, or ``MEMORY`` when its store and
    heap would pass ``max_bytes``). Ties in ``f`` go to the smaller heuristic (the deeper
    cell), then to the smaller flat index: the search is deterministic.
    """
    from ..exact.states import run_search  # numba: compiled (or loaded) on first use

    shape = lg.shape
    status, expanded, path = run_search(
        np.ascontiguousarray(lg).reshape(-1),
        shape,
        int(flat_index(np.asarray(start, np.int64), shape)),
        int(flat_index(np.asarray(goal, np.int64), shape)),
        [allowed],
        MOVE_LENGTHS[None, :],
        max_bytes=max_bytes,
    )
    return (path if status == FOUND else None), int(expanded), int(status)


def astar(
    occupancy,
    start,
    goal,
    *,
    rule: str = "strict",
    legal: np.ndarray | None = None,
    max_bytes: int | None = None,
) -> PlanResult:
    """The exact shortest path from ``start`` to ``goal`` (DESIGN §4, the paper's A* baseline).

    Minimises ``Σ l_i`` (Eq. 4's length, ``λ1 = 1, λ2 = 0`` in Eq. 1) over the 26-connected
    grid under the corner ``rule``, with the 3D octile heuristic (:func:`octile_distance`).
    The result reports the figures of Eq. (1) with the paper's defaults λ1 = 0.8, λ2 = 0.2.

    Args:
      occupancy: ``bool[X, Y, Z]``, True = blocked (DESIGN §1).
      start: the start cell, ``(x, y, z)`` or ``"x,y,z"``; inside the map and free.
      goal: the goal cell, likewise; different from ``start``.
      rule: corner rule, ``"strict"`` | ``"sides"`` | ``"none"``.
      legal: the precomputed ``uint32[X, Y, Z]`` legal-move mask of this map under ``rule``
        (:func:`~tgaco_jax.world.legal_move_mask`), to reuse it across queries; computed
        here when ``None``. It is trusted to match ``occupancy`` and ``rule``.
      max_bytes: the most memory the search's store and heap may take
        (:func:`~tgaco_jax.memory.search_bytes`); ``None``: no cap. A search that would
        pass it stops and fails, saying so.

    Returns:
      A :class:`~tgaco_jax.result.PlanResult` with ``algorithm = "astar"`` and
      ``extras = {"expanded": n}`` (nodes taken from the heap and expanded). When the goal
      is unreachable, a failed result whose message says so; never an exception.

    Raises:
      ValueError: a malformed map, an unknown rule, a start or goal outside the map or on a
        blocked cell, ``start == goal``, or a legal mask of the wrong shape.
    """
    t0 = time.perf_counter()
    occ, s, g, lg = prepare_query(occupancy, start, goal, rule, legal)
    compile_s = ready(search=True)  # numba's compile or cache load: not the search's time
    flat, expanded, status = search_cells(lg, s, g, max_bytes=max_bytes)
    runtime = time.perf_counter() - t0 - compile_s
    extras = {"expanded": expanded}
    if flat is None:
        why = (
            memory_message(expanded, max_bytes)
            if status == MEMORY
            else f"goal {tuple(int(v) for v in g)} is not reachable from start "
            f"{tuple(int(v) for v in s)} under rule {rule!r}"
        )
        return failed_result("astar", why, runtime_s=runtime, compile_s=compile_s, extras=extras)
    path = unflatten(flat, occ.shape)
    return result_from_path(
        "astar",
        path,
        lambda1=0.8,
        lambda2=0.2,
        runtime_s=runtime,
        compile_s=compile_s,
        message=f"shortest path, {len(path) - 1} moves, rule {rule!r}",
        extras=extras,
    )


def plan_astar(
    world, problem, *, params=None, config=None, seed: int = 0, max_bytes: int | None = None
) -> PlanResult:
    """The registry's A*: the shortest path on ``world`` under the pitch limit of ``problem``,
    scored with the problem's Eq. (1); ``max_bytes`` as :func:`astar`'s. ``params``,
    ``config`` and ``seed`` are unused."""
    # the pitch limit is a property of single moves: mask them out, and A* stays exact
    pitch_ok = pitch_mask(problem.max_pitch_deg)
    legal = world.legal & np.uint32(move_bits(pitch_ok))
    res = astar(
        world.occupancy, world.start, world.goal, rule=world.rule, legal=legal, max_bytes=max_bytes
    )
    if not res.success and not pitch_ok.all():
        res.message += f" with moves of pitch <= {problem.max_pitch_deg:g} deg"
    if res.success:  # score the shortest path with the problem's weights of Eq. (1)
        res.objective = problem.objective(res.distance, res.total_angle_deg)
    return res


def astar_limit_hint(problem_msg: str) -> str:
    """What to tell a user whose shortest path breaks a limit A* does not search under."""
    if "length" in problem_msg:
        return "the shortest path is longer than l_max, so no path fits"
    if "turn" in problem_msg:
        return "algorithm 'optimal' searches under the turn limit"
    return "astar does not search under this limit; a colony (tgaco) does"
