"""The exact optimum of the paper's objective, Eq. (1), under the limits of Eqs. (2)–(3).

DESIGN §4, "beyond the paper": the ceiling against which every ACO result is scored.
Eq. (1) charges ``λ1·l`` per move and ``λ2·θ`` per turn (θ in degrees, the angle between
consecutive moves, :data:`~tgaco_jax.world.TURN_DEG`), so the cost of a move depends on the
move before it. The search therefore runs over states ``(cell, incoming move)``: 26
incoming moves per cell plus one "no incoming move" state for the start, whose first move
pays no turn and is under no turn limit (Eq. 2 constrains the angles ``θ_j`` between two
moves only). From a state ``(c, d)`` the move ``m`` is allowed when it is legal from ``c``
under the corner rule (the legal-move mask of DESIGN §1), its pitch is within
``max_pitch_deg`` (Eq. 3) and ``TURN_DEG[d, m] ≤ max_turn_deg`` (Eq. 2); it leads to
``(c + m, m)`` at cost ``λ1·l_m + λ2·TURN_DEG[d, m]``.

The search is A* with a consistent heuristic, hence exact:

``h(c, d) = λ1·octile(c, goal) + λ2·min(∠(d, goal − c), 90°)``

(the angle term is 0 for the start state and at the goal). The first term bounds the
length of any path (DESIGN §4). The second bounds its total turn: every later move ``m_j``
satisfies ``Σθ ≥ ∠(d, m_j)`` (angles between directions obey the triangle inequality),
and if all ``∠(d, m_j) ≤ α ≤ 90°`` the displacement ``goal − c = Σ m_j`` lies in the convex
cone of half-angle ``α`` around ``d``, so ``∠(d, goal − c) ≤ α ≤ Σθ``; otherwise
``Σθ > 90°``. It is consistent because a move from ``(c, d)`` to ``(c + m, m)`` changes the
first term by at most ``λ1·l_m`` and the second by at most ``λ2·∠(d, m)``
(``∠(d, v) ≤ ∠(d, m) + ∠(m, v) ≤ ∠(d, m) + ∠(m, v − m)``).

Implementation: the compiled search of :mod:`tgaco_jax.exact.states` over flat state
indices ``cell·27 + d`` (numba; a 4-ary heap ordered by ``(f, h, state)``, a paged store
whose memory grows with the region touched: 16 B a state of a touched page, 24 B a queued
entry, under the cap ``max_bytes``). A cell-level A* first checks reachability under the
pitch limit, so an unreachable goal fails at once. Its speed on the built-in maps is in
BENCHMARKS.md (``experiments/bench_exact.py``); the effort grows with how much turning the
map forces, which the heuristic cannot see.
"""

from __future__ import annotations

import time

import numpy as np

from ..exact import ready
from ..exact.status import FOUND, MEMORY
from ..grid import (
    MOVE_LENGTHS,
    N_MOVES,
    NO_MOVE,
    TURN_DEG,
    flat_index,
    move_bits,
    unflatten,
)
from ..memory import memory_message
from ..metrics import first_revisit
from ..problem import make_problem, pitch_mask, turn_mask
from ..result import PlanResult, failed_result, result_from_path
from .astar import prepare_query, search_cells

__all__ = ["N_DIRS", "allowed_masks", "move_costs", "optimal", "plan_optimal", "state_search"]

_NO_DIR = NO_MOVE  # the direction index of the start state (no incoming move)
N_DIRS = N_MOVES + 1


def allowed_masks(max_turn_deg: float, max_pitch_deg: float) -> list[int]:
    """For each incoming direction (and the start's "none"), the bit mask of next moves
    within the pitch limit (Eq. 3) and the turn limit (Eq. 2)."""
    pitch_ok = pitch_mask(max_pitch_deg)  # (26,)
    turn_ok = turn_mask(max_turn_deg)  # (26, 26)
    out = []
    for d in range(N_DIRS):
        ok = pitch_ok.copy()
        if d != _NO_DIR:
            ok &= turn_ok[d]
        out.append(move_bits(ok))
    return out


def move_costs(lambda1: float, lambda2: float) -> list[list[float]]:
    """``cost[d][m] = λ1·l_m + λ2·θ(d, m)`` of Eq. (1); no turn term from the start state."""
    out = []
    for d in range(N_DIRS):
        turn = np.zeros(N_MOVES) if d == _NO_DIR else TURN_DEG[d]
        out.append((lambda1 * MOVE_LENGTHS + lambda2 * turn).tolist())
    return out


def state_search(
    lg: np.ndarray,
    start: np.ndarray,
    goal: np.ndarray,
    lambda1: float,
    lambda2: float,
    allowed: list[int],
    within: tuple[np.ndarray, np.ndarray] | None = None,
    max_expanded: int | None = None,
    start_dir: int = NO_MOVE,
    goal_dir: int | None = None,
    max_bytes: int | None = None,
) -> tuple[int, np.ndarray | None, int]:
    """A* over states ``cell·27 + d`` (``d`` the incoming move, 26 for the start), compiled
    (:func:`tgaco_jax.exact.states.search`).

    ``within``: restrict the search to a tube, ``(cells, words)``: its sorted flat cells and
    each one's legal moves that stay among them
    (:func:`~tgaco_jax.planners.refine.tube_moves`), instead of the whole map's legal mask;
    ``max_expanded``: give up (status ``BUDGET``) once that many states have been expanded
    without reaching the goal. ``start_dir``: the move that entered the start (its first move
    then pays that turn and is held to the turn limit; default none); ``goal_dir``: only the
    goal state entered by this move counts (the goal cell entered otherwise is a dead end);
    default any. Both let a stretch of a longer path be searched on its own. ``max_bytes``:
    the memory cap of its store and heap (status ``MEMORY`` when it would pass it).

    Returns ``(status, path, expanded)``: the status of :mod:`tgaco_jax.exact.status`, the
    flat cells of the optimal route (``None`` unless ``FOUND``) and the number of expanded
    states. Ties in ``f`` go to the smaller ``h``, then to the smaller state index.
    """
    from ..exact.states import run_search  # numba: compiled (or loaded) on first use

    shape = lg.shape
    tube, words = (None, np.ascontiguousarray(lg).reshape(-1)) if within is None else within
    status, expanded, path = run_search(
        words,
        shape,
        int(flat_index(np.asarray(start, np.int64), shape)),
        int(flat_index(np.asarray(goal, np.int64), shape)),
        allowed,
        np.asarray(move_costs(lambda1, lambda2)),
        lambda1=lambda1,
        lambda2=lambda2,
        tube=tube,
        start_dir=start_dir,
        goal_dir=-1 if goal_dir is None else goal_dir,
        max_expanded=max_expanded,
        max_bytes=max_bytes,
    )
    return int(status), (path if status == FOUND else None), int(expanded)


def optimal(
    occupancy,
    start,
    goal,
    *,
    rule: str = "strict",
    lambda1: float = 0.8,
    lambda2: float = 0.2,
    max_turn_deg: float = 90.0,
    max_pitch_deg: float = 90.0,
    legal: np.ndarray | None = None,
    angle_unit: str = "deg",
    max_bytes: int | None = None,
) -> PlanResult:
    """The path of least ``f = λ1·Σ l_i + λ2·Σ θ_j`` (Eq. 1, θ in ``angle_unit``), exactly.

    Subject to every ``θ_j ≤ max_turn_deg`` (Eq. 2) and every move's pitch
    ``atan2(|dz|, hypot(dx, dy)) ≤ max_pitch_deg`` (Eq. 3, DESIGN §2), with the 26 moves
    and the corner ``rule`` of DESIGN §1. A* over states ``(cell, incoming move)``; see the
    module docstring for the heuristic and why it is exact. With ``lambda2 = 0`` (and no
    binding limit) the distance equals :func:`~tgaco_jax.planners.astar.astar`'s.

    Args:
      occupancy: ``bool[X, Y, Z]``, True = blocked.
      start: the start cell ``(x, y, z)`` or ``"x,y,z"``, inside the map and free.
      goal: the goal cell, likewise; different from ``start``.
      rule: corner rule, ``"strict"`` | ``"sides"`` | ``"none"``.
      lambda1: λ1 of Eq. (1), weight of the length, ``≥ 0``.
      lambda2: λ2 of Eq. (1), weight of the total turn angle per ``angle_unit``, ``≥ 0``.
      max_turn_deg: the turn limit of Eq. (2), degrees in ``[0, 180]``.
      max_pitch_deg: the pitch limit of Eq. (3), degrees in ``[0, 90]``.
      legal: the precomputed legal-move mask of this map under ``rule`` (reused if given).
      angle_unit: ``"deg"`` or ``"rad"``, the unit of θ in Eq. (1).
      max_bytes: the most memory the search's store and heap may take
        (:func:`~tgaco_jax.memory.search_bytes`); ``None``: no cap. A search that would
        pass it stops and fails, saying so.

    Returns:
      A :class:`~tgaco_jax.result.PlanResult` with ``algorithm = "optimal"``, the figures
      of Eq. (1) with ``lambda1``/``lambda2``, and ``extras = {"expanded": n}`` (states
      expanded). When no path satisfies the limits, a failed result that says so.

    Raises:
      ValueError: malformed inputs (as :func:`~tgaco_jax.planners.astar.astar`), or a λ or
        limit out of range.
    """
    t0 = time.perf_counter()
    prob = make_problem(
        lambda1=lambda1,
        lambda2=lambda2,
        max_turn_deg=max_turn_deg,
        max_pitch_deg=max_pitch_deg,
        angle_unit=angle_unit,
        where="optimal",
    )
    occ, s, g, lg = prepare_query(occupancy, start, goal, rule, legal)
    compile_s = ready(search=True)  # numba's compile or cache load: not the search's time
    res = _solve(occ, s, g, lg, prob, rule, max_bytes, t0 + compile_s)
    res.compile_s = compile_s
    return res


def _solve(occ, s, g, lg, prob, rule: str, max_bytes, t0: float) -> PlanResult:
    """The searches of :func:`optimal`, timed from ``t0``."""
    allowed = allowed_masks(prob.max_turn_deg, prob.max_pitch_deg)
    # Cheap pre-check on cells (pitch limit only): an unreachable goal fails at once
    # instead of after exhausting all 27 states of every reachable cell.
    cells, checked, status = search_cells(lg, s, g, allowed[_NO_DIR], max_bytes=max_bytes)
    if cells is None:
        runtime = time.perf_counter() - t0
        if status == MEMORY:
            return _failed(memory_message(checked, max_bytes), runtime, 0)
        why = f"max_pitch_deg {prob.max_pitch_deg:g}"
        return _unreachable(s, g, rule, why, runtime, 0)
    status, path, expanded = state_search(
        lg, s, g, prob.lambda1, prob.lambda2_per_deg, allowed, max_bytes=max_bytes
    )
    runtime = time.perf_counter() - t0
    if path is None:
        if status == MEMORY:
            return _failed(memory_message(expanded, max_bytes), runtime, expanded)
        why = f"max_turn_deg {prob.max_turn_deg:g} and max_pitch_deg {prob.max_pitch_deg:g}"
        return _unreachable(s, g, rule, why, runtime, expanded)
    return _optimum(unflatten(path, occ.shape), prob, rule, runtime, expanded)


def _optimum(path: np.ndarray, prob, rule: str, runtime: float, expanded: int):
    """The optimum's result, from the cells of its path."""
    return result_from_path(
        "optimal",
        path,
        problem=prob,
        runtime_s=runtime,
        message=(
            f"exact optimum of Eq. (1), λ1 = {prob.lambda1:g}, λ2 = {prob.lambda2:g} per "
            f"{prob.angle_unit}, "
            f"rule {rule!r}, max_turn_deg {prob.max_turn_deg:g}, "
            f"max_pitch_deg {prob.max_pitch_deg:g}"
        ),
        extras={"expanded": expanded},
    )


def _unreachable(s, g, rule: str, why: str, runtime: float, expanded: int) -> PlanResult:
    return _failed(
        f"goal {tuple(int(v) for v in g)} is not reachable from start "
        f"{tuple(int(v) for v in s)} under rule {rule!r} with {why}",
        runtime,
        expanded,
    )


def _failed(message: str, runtime: float, expanded: int) -> PlanResult:
    return failed_result("optimal", message, runtime_s=runtime, extras={"expanded": expanded})


def plan_optimal(
    world, problem, *, params=None, config=None, seed: int = 0, max_bytes: int | None = None
) -> PlanResult:
    """The registry's exact optimum of ``problem``'s Eq. (1) on ``world`` under its turn and
    pitch limits (L_max is checked afterwards); ``max_bytes`` as :func:`optimal`'s.
    ``params``, ``config`` and ``seed`` are unused.

    The search runs over (cell, incoming move) states, so its optimum is a route that may
    pass a cell twice when a tight turn limit makes a loop the cheapest way to turn. A path
    visits each cell at most once (:func:`~tgaco_jax.metrics.check_path`), so such a route
    is no answer: the result is then a failure whose ``extras["lower_bound"]`` is the
    route's f, a lower bound of every path's f (exact over simple paths is NP-hard).
    """
    res = optimal(
        world.occupancy,
        world.start,
        world.goal,
        rule=world.rule,
        lambda1=problem.lambda1,
        lambda2=problem.lambda2,
        max_turn_deg=problem.max_turn_deg,
        max_pitch_deg=problem.max_pitch_deg,
        legal=world.legal,
        angle_unit=problem.angle_unit,
        max_bytes=max_bytes,
    )
    loop = first_revisit(res.path) if res.success else None
    if loop is None:
        return res
    return failed_result(
        "optimal",
        f"the f-optimal route passes a cell twice ({loop}): a loop is its cheapest way to turn "
        f"under max_turn_deg {problem.max_turn_deg:g}; its f = {res.objective:.6g} is a lower "
        "bound of every path's f, and no path is certified optimal",
        runtime_s=res.runtime_s,
        extras={**res.extras, "lower_bound": res.objective},
    )
