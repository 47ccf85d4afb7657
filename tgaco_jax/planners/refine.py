"""Tube refinement of a colony's path: the exact optimum of f among the cells near it.

A colony finds *where* a good path runs — which side of each obstacle, through which gap —
but its walks are local, and on open real levels its best path overshoots the point where
the optimum bends and then turns more sharply (docs/real-maps.md).
:func:`refine_path` keeps the colony's corridor and fixes the rest: it runs the exact search
of :mod:`~tgaco_jax.planners.optimal` (A* over ``(cell, incoming move)`` states, Eq. 1 under
the turn and pitch limits of Eqs. 2–3) restricted to the *tube* of the path — every cell
within Chebyshev distance ``radius`` of one of its cells — with the map's own legal-move
mask (bounds, obstacles, corner rule), so a move is taken only between two tube cells.

What it guarantees:

* the colony's path lies in its own tube and satisfies every limit, so the tube's optimum
  has ``f`` no larger: the result is never worse than the colony's path;
* the result is the colony's path unchanged when the tube's optimal route passes a cell
  twice (a path visits each cell once), breaks ``L_max`` (Eq. 4), or is not better by more
  than float noise;
* its cost is that of a search over ``27 × |tube|`` states, ``|tube| ≤ K·(2r+1)³`` for a
  ``K``-cell path — thousands of states, not the map's ``27·X·Y·Z`` — so a 62 M-cell map
  costs what a small one does.

It runs on the host after the compiled colony, on the one returned path (it is a function
of that path and the problem alone, so a seed still gives one result), and only when the
static config says ``refine = "tube"`` (the TGACO-plus preset; off for ``tgaco`` and ``aco``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..exact.status import BUDGET
from ..grid import MOVES, NO_MOVE, flat_offsets, unflatten
from ..metrics import first_revisit, move_indices, path_metrics
from ..problem import Problem
from .optimal import allowed_masks, state_search

__all__ = ["Refined", "tube_cells", "tube_moves", "refine_path", "refine"]


def tube_cells(path, shape, radius: int) -> np.ndarray:
    """The sorted flat indices of every in-map cell within Chebyshev distance ``radius`` of a
    cell of ``path`` (``int[K, 3]``)."""
    p = np.asarray(path, dtype=np.int64).reshape(-1, 3)
    # a radius past the map's largest side reaches every cell: the tube is the whole map
    r = min(int(radius), max(int(v) for v in shape))
    n = int(np.prod(shape))
    if len(p) * (2 * r + 1) ** 3 > max(4 * n, 1 << 22):
        # a wide tube: dilate the path's cells by the cube (separable, linear in the map)
        from scipy import ndimage

        mask = np.zeros(tuple(int(v) for v in shape), bool)
        mask[p[:, 0], p[:, 1], p[:, 2]] = True
        return np.flatnonzero(ndimage.maximum_filter(mask, size=2 * r + 1, mode="constant"))
    ax = np.arange(-r, r + 1)
    ball = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)
    cells = (p[:, None, :] + ball[None, :, :]).reshape(-1, 3)
    dims = np.asarray(shape, dtype=np.int64)
    cells = cells[np.all((cells >= 0) & (cells < dims), axis=1)]
    return np.unique(np.ravel_multi_index(cells.T, tuple(int(v) for v in shape)))


def tube_moves(legal: np.ndarray, tube: np.ndarray) -> np.ndarray:
    """``uint32[len(tube)]``: for every cell of ``tube`` (sorted flat indices) its legal
    moves (``legal``, the map's mask) whose target is in ``tube`` too."""
    shape = legal.shape
    flat = legal.reshape(-1)
    bits = flat[tube].astype(np.int64)
    xyz = unflatten(tube, shape)
    dims = np.asarray(shape, dtype=np.int64)
    offsets = flat_offsets(shape)
    for m, mv in enumerate(MOVES.astype(np.int64)):
        on = (bits >> m) & 1 == 1
        if not on.any():
            continue
        dst_xyz = xyz + mv
        inside = np.all((dst_xyz >= 0) & (dst_xyz < dims), axis=1)
        dst = tube + offsets[m]
        pos = np.clip(np.searchsorted(tube, dst), 0, len(tube) - 1)
        keep = inside & (tube[pos] == dst)
        bits &= ~(np.int64(1) << m) | np.where(keep, np.int64(1) << m, 0)
    return bits.astype(np.uint32)


@dataclass(frozen=True)
class Refined:
    """What :func:`refine_path` did: the path it returns and how it got there."""

    path: np.ndarray  # int[K, 3]: the refined path, or the input when nothing better was found
    changed: bool  # the path differs from the input
    objective_before: float  # f of the input path (Eq. 1, the problem's weights)
    objective_after: float  # f of the returned path
    tube_cells: int  # cells in the tube
    expanded: int  # states the search expanded
    seconds: float  # wall time of the refinement
    note: str  # why the input was kept, or "" when the path changed
    exhausted: bool = False  # the search spent its budget of expanded states


def refine_path(
    path,
    legal: np.ndarray,
    problem: Problem,
    radius: int,
    *,
    budget: int | None = None,
    stretch: tuple[int, int] | None = None,
) -> Refined:
    """The least-f path from ``path[0]`` to ``path[-1]`` through the tube of ``path``.

    ``legal``: the map's legal-move mask (:attr:`~tgaco_jax.world.World.legal`, its corner
    rule included); ``problem``: λ1, λ2 (per its angle unit), the turn, pitch and length
    limits; ``radius``: the tube's Chebyshev radius in cells (0 keeps the path's own cells:
    then only shortcuts among them); ``budget``: the most states the search may expand
    (``None``: no limit) — once spent, the input is kept (``exhausted``). See the module
    docstring for what is guaranteed.

    ``stretch = (i, j)``: search only ``path[i..j]``, in the tube of those cells less the
    path's other cells, entering ``path[i]`` by the path's own move and — unless ``j`` is
    the path's end — entering ``path[j]`` by its own move too, so the turns where the
    stretch meets the rest stay what they were and the whole stays one valid path (how
    :func:`refine` walks a long path window by window).
    """

    t0 = time.perf_counter()
    p = np.asarray(path, dtype=np.int64).reshape(-1, 3)
    last = len(p) - 1
    i, j = (0, last) if stretch is None else (int(stretch[0]), int(stretch[1]))
    if not 0 <= i < j <= last:
        raise InputError(
            f"refine_path: stretch must be (i, j) with 0 <= i < j <= {last}, got {stretch!r}"
        )
    before = path_metrics(p, problem=problem).objective
    tube = tube_cells(p[i : j + 1], legal.shape, radius)
    if i > 0 or j < last:  # the rest of the path stays out: the result is one simple path
        rest = np.ravel_multi_index(np.concatenate([p[:i], p[j + 1 :]]).T, legal.shape)
        tube = np.setdiff1d(tube, rest, assume_unique=True)
    allowed = allowed_masks(problem.max_turn_deg, problem.max_pitch_deg)
    moves = move_indices(p)  # moves[k - 1] enters p[k]
    status, route, expanded = state_search(
        legal,
        p[i],
        p[j],
        problem.lambda1,
        problem.lambda2_per_deg,
        allowed,
        within=(tube, tube_moves(legal, tube)),
        max_expanded=budget,
        start_dir=int(moves[i - 1]) if i > 0 else NO_MOVE,
        goal_dir=int(moves[j - 1]) if j < last else None,
    )

    def kept(note: str, exhausted: bool = False) -> Refined:
        dt = time.perf_counter() - t0
        return Refined(p, False, before, before, len(tube), expanded, dt, note, exhausted)

    if status == BUDGET:
        return kept(f"the search spent its budget of {budget} states", exhausted=True)
    if route is None:  # cannot happen for a valid input path; kept for a path that is not
        return kept("the tube search found no route (the input breaks a limit)")
    new = np.concatenate([p[:i], unflatten(route, legal.shape), p[j + 1 :]])
    if first_revisit(new) is not None:
        return kept("the tube's optimal route passes a cell twice")
    m = path_metrics(new, problem=problem)
    if math.isfinite(problem.l_max) and m.distance > problem.l_max:
        return kept(f"the tube's optimal route is longer than l_max {problem.l_max:g}")
    if not m.objective < before - 1e-9 * max(1.0, abs(before)):
        return kept("the colony's path is already the tube's optimum")
    return Refined(
        new, True, before, m.objective, len(tube), expanded, time.perf_counter() - t0, ""
    )


def _windows(n_cells: int, window: int, offset: int) -> list[int]:
    """The indices where the stretches of one round meet: 0, then every ``window`` cells
    from ``offset`` (when positive), then the last cell."""
    last = n_cells - 1
    if window <= 0 or last <= window:
        return [0, last]
    cuts = list(range(offset if offset > 0 else window, last, window))
    return [0, *cuts, last]


def _search_stretch(p, legal, problem, r: int, budget: int | None, stretch, stats: dict):
    """One stretch's tube search, tried again at half the radius while a search spends its
    budget (down to radius 0); ``stats`` adds up the searches. Returns ``(result, radius)``."""
    while True:
        res = refine_path(p, legal, problem, r, budget=budget, stretch=stretch)
        stats["searches"] += 1
        stats["seconds"] += res.seconds
        stats["expanded"] += res.expanded
        stats["tube_cells"] = max(stats["tube_cells"], res.tube_cells)
        if not res.exhausted:
            return res, r
        stats["budget_spent"] += 1
        if r == 0:
            return res, r
        r //= 2


def _refine_info(radius, r, window, budget, windowed, done, changed, f0, f1, note, stats) -> dict:
    """The record of a refinement (``extras["refine"]``), its message included."""
    spent = stats["budget_spent"]
    shrunk = f", shrunk to {r} when a search spent its budget of {budget} states" if spent else ""
    unit = f"rounds over stretches of {window} moves" if windowed else "searches"
    if not changed:
        message = f"tube refinement (radius {radius}{shrunk}) kept the path: {note}"
    else:
        message = (
            f"refined in its tube (radius {radius}{shrunk}; {changed} of {done} {unit} "
            f"changed it): f {f0:.6g} -> {f1:.6g}"
        )
    return {
        "radius": int(radius),
        "radius_used": r,
        "window": int(window),
        "rounds": done,
        "changed": changed,
        "searches": stats["searches"],
        "budget_spent": spent,
        "colony_objective": f0,
        "expanded": stats["expanded"],
        "tube_cells": stats["tube_cells"],
        "seconds": stats["seconds"],
        "message": message,
    }


def refine(
    path,
    legal: np.ndarray,
    problem: Problem,
    radius: int,
    rounds: int,
    budget: int | None = None,
    window: int = 0,
):
    """Rounds of :func:`refine_path`, each around the last one's path, stopping after a round
    that changes nothing — after two in a row when the path is refined in stretches, one for
    each placing of the cuts — or after ``rounds``.

    A path of more than ``window`` moves (``window > 0``) is searched in stretches of
    ``window`` moves, one after the other, each in its own tube (``refine_path(stretch=)``):
    the work grows with the path's length instead of as a search over the whole of a long
    tube, which spends any budget. Every second round shifts the stretches by half a window,
    so that the turns where two stretches met are searched too. A search that spends its
    ``budget`` of expanded states (a maze, where turning costs make every state of a wide
    tube worth a look) is tried again in a tube of half the radius, and later searches keep
    that radius.

    Returns ``(path, info)``; ``info`` (a colony result's ``extras["refine"]``) says the
    radius asked for and the last one used, the rounds run and how many changed the path,
    the searches and how many spent their budget, f before (``colony_objective``), the states
    expanded, the largest tube, the seconds and a one-line message."""
    p = np.asarray(path, dtype=np.int64).reshape(-1, 3)
    f0 = path_metrics(p, problem=problem).objective
    f1 = f0
    stats: dict[str, Any] = {
        "seconds": 0.0,
        "expanded": 0,
        "tube_cells": 0,
        "budget_spent": 0,
        "searches": 0,
    }
    done, changed = 0, 0
    r = int(radius)
    note = ""
    windowed = 0 < window < len(p) - 1
    idle = 0
    while done < int(rounds):
        cuts = _windows(len(p), window, window // 2 if done % 2 else 0)
        ends = [tuple(int(v) for v in p[k]) for k in cuts]  # cells: they stay on the path
        changed_here = False
        for a, b in zip(ends[:-1], ends[1:], strict=True):
            where = {tuple(int(v) for v in c): k for k, c in enumerate(p)}
            res, r = _search_stretch(p, legal, problem, r, budget, (where[a], where[b]), stats)
            if res.changed:
                p, f1, changed_here = res.path, res.objective_after, True
            else:
                note = res.note
        done += 1
        if changed_here:
            changed += 1
            idle = 0
        else:
            idle += 1
            if idle >= (2 if windowed else 1):  # both cuts tried (windowed) without a change
                break
    info = _refine_info(radius, r, window, budget, windowed, done, changed, f0, f1, note, stats)
    return p, info
