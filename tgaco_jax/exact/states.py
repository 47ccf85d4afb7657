"""A* over the states of a voxel grid, compiled with numba: the one search of A* and ``optimal``.

Its two data structures are here too (one module: numba's cache of a kernel is checked
against its own file only, so a kernel and what it inlines live in one file):

* a 4-ary **heap** of entries ``(f, h, state)``, one ``float64[3]`` row an entry, ordered
  lexicographically: the least ``f``, then the least ``h``, then the least state index, so
  its pops come in exactly the order of :mod:`heapq` over the same tuples and a search is
  deterministic;
* a **paged store** of every state's record ``(g, parent)`` (float64 both; a closed
  state's g is negative, ``-1 - g``, so one read tells closed, open and its cost; a state
  index below 2**53 is exact as a float64): a page table of ``int32`` (one entry a page of
  :data:`PAGE` states) and pages taken from a pool when a state of theirs is first reached,
  so memory grows with the region a search touches, not with the map, while a state is
  found with two array reads, as in a dense array. Both grow by doubling under a memory cap.

A state is a cell (A*: ``n_dirs = 1``) or a cell and the move that entered it (``optimal``
and the tube refinement: ``n_dirs = 27``, 26 moves and the start's "none",
:data:`~tgaco_jax.grid.NO_MOVE`). From state ``(c, d)`` the moves ``m`` of the word
``bits[c] & allowed[d]`` lead to ``(c + m, m)`` (to ``c + m`` with one direction) at cost
``costs[d, m]``. The heuristic is ``λ1·octile(c, goal)``, plus with directions
``λ2·min(∠(d, goal − c), 90°)`` (:mod:`~tgaco_jax.planners.optimal` says why it is
consistent, hence the search exact).

It is the algorithm of the pure-Python searches it replaces, step for step: the same
heuristic to the last bit (``math.atan2``, ``math.sqrt`` and the octile sum in the same
order), the same costs, a lazy heap ordered by ``(f, h, state)`` whose pops come in the
order :mod:`heapq` gives, a state closed when it is popped, so the same path, ``f`` and
number of expanded states (``tests/test_exact_kernels.py`` checks all three against a
pure-Python copy). Memory is the paged store and the heap, under a cap in bytes.

``tube``: when not empty, the sorted flat cells the search is held to; ``bits`` then holds
one word a tube cell (moves that stay in the tube) and states are numbered by a cell's rank
in the tube (the same order as its flat index, so ties break as on the whole map).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..grid import MOVES, flat_offsets
from .status import BUDGET, ENTRY_BYTES, FOUND, MEMORY, NO_ROUTE, PAGE, PAGE_BITS, STATE_BYTES

__all__ = ["search", "run_search", "octile"]


@nb.njit(cache=True, error_model="numpy")
def new_heap(capacity):
    """An empty heap of room ``capacity``: ``float64[capacity, 3]``, an entry a row
    ``(f, h, state)`` (a state index below 2**53 is exact as a float64)."""
    return np.empty((capacity, 3), np.float64)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _lt(f1, h1, s1, f2, h2, s2):
    """``(f1, h1, s1) < (f2, h2, s2)``, as Python compares the tuples."""
    if f1 != f2:
        return f1 < f2
    if h1 != h2:
        return h1 < h2
    return s1 < s2


@nb.njit(cache=True, error_model="numpy")
def grow_heap(heap):
    """The heap with twice the room, the entries kept."""
    out = new_heap(2 * heap.shape[0])
    out[: heap.shape[0]] = heap
    return out


@nb.njit(cache=True, inline="always", error_model="numpy")
def _sift_up(heap, i, f, h, s):
    """Put ``(f, h, s)`` in the hole at ``i`` of a heap with four children a node, moving
    the parents it comes before down."""
    while i > 0:
        p = (i - 1) >> 2
        if not _lt(f, h, s, heap[p, 0], heap[p, 1], heap[p, 2]):
            break
        heap[i, 0], heap[i, 1], heap[i, 2] = heap[p, 0], heap[p, 1], heap[p, 2]
        i = p
    heap[i, 0], heap[i, 1], heap[i, 2] = f, h, s


@nb.njit(cache=True, inline="always", error_model="numpy")
def _least_child(heap, c, m):
    """The least of the (up to four) children ``c .. c + 3`` among the first ``m`` entries."""
    best = c
    for j in range(c + 1, min(c + 4, m)):
        if _lt(heap[j, 0], heap[j, 1], heap[j, 2], heap[best, 0], heap[best, 1], heap[best, 2]):
            best = j
    return best


@nb.njit(cache=True, error_model="numpy")
def heap_push(heap, n, f, h, s):
    """Put ``(f, h, s)`` in a heap of ``n`` entries with room for one more."""
    _sift_up(heap, n, f, h, s)


@nb.njit(cache=True, error_model="numpy")
def heap_pop(heap, n):
    """Take the least entry of a heap of ``n > 0`` entries and return its state.

    The hole at the root moves down along the least children to a leaf, where the last
    entry is sifted up (as :func:`heapq.heappop` does, with four children a node)."""
    top = np.int64(heap[0, 2])
    m = n - 1
    if m == 0:
        return top
    f, h, s = heap[m, 0], heap[m, 1], heap[m, 2]
    i, c = 0, 1
    while c < m:
        c = _least_child(heap, c, m)
        heap[i, 0], heap[i, 1], heap[i, 2] = heap[c, 0], heap[c, 1], heap[c, 2]
        i = c
        c = 4 * i + 1
    _sift_up(heap, i, f, h, s)
    return top


@nb.njit(cache=True, error_model="numpy")
def new_store(n_states, pages):
    """An empty store for states ``0 .. n_states - 1`` with room for ``pages`` pages:
    ``(table, records)``, a record ``(g, parent)`` a state (one cache line holds both)."""
    table = np.full((n_states + PAGE - 1) >> PAGE_BITS, -1, np.int32)
    return table, np.empty((pages << PAGE_BITS, 2), np.float64)


@nb.njit(cache=True, error_model="numpy")
def grow_store(rec):
    """The store's records with twice the pages, the pages kept."""
    out = np.empty((2 * rec.shape[0], 2), np.float64)
    out[: rec.shape[0]] = rec
    return out


@nb.njit(cache=True, inline="always", error_model="numpy")
def slot_of(table, s):
    """The record index of state ``s``, or -1 when its page was never touched."""
    p = table[s >> PAGE_BITS]
    if p < 0:
        return -1
    return (np.int64(p) << PAGE_BITS) | (s & (PAGE - 1))


@nb.njit(cache=True, error_model="numpy")
def open_page(table, rec, used, s):
    """Give state ``s``'s page the pool's page ``used`` (room for it is the caller's):
    every state of it unreached (g = inf, no parent: -1)."""
    table[s >> PAGE_BITS] = used
    lo = np.int64(used) << PAGE_BITS
    rec[lo : lo + PAGE, 0] = np.inf
    rec[lo : lo + PAGE, 1] = -1.0


@nb.njit(cache=True, error_model="numpy")
def room(n_table, pool_pages, heap_room, cap_bytes):
    """Whether a store of ``pool_pages`` pages and a heap of ``heap_room`` entries stay
    within ``cap_bytes`` (negative: no cap)."""
    if cap_bytes < 0:
        return True
    need = 4 * n_table + pool_pages * PAGE * STATE_BYTES + heap_room * ENTRY_BYTES
    return need <= cap_bytes


_SQRT2 = 2.0**0.5
_SQRT3 = 3.0**0.5
_RAD_TO_DEG = 180.0 / math.pi  # what math.degrees multiplies by
_SHRINK = 1.0 - 1e-12  # a hair below the angle bound keeps rounding from breaking consistency
_NO_DIR = 26


@nb.njit(cache=True, inline="always", error_model="numpy")
def octile(dx, dy, dz):
    """The 3D octile distance of an integer offset, as :func:`tgaco_jax.grid.octile_xyz`
    sums it (``√3·lo + √2·(mid − lo) + (hi − mid)``, in float64)."""
    ax, ay, az = float(abs(dx)), float(abs(dy)), float(abs(dz))
    hi = max(ax, max(ay, az))
    lo = min(ax, min(ay, az))
    mid = ax + ay + az - hi - lo
    return _SQRT3 * lo + _SQRT2 * (mid - lo) + (hi - mid)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _heuristic(vx, vy, vz, d, moves, lam1, lam2, by_move):
    """``λ1·octile(v)`` (+ ``λ2·min(∠(d, v), 90°)`` with directions) of the way ``v`` from
    a cell to the goal."""
    hn = lam1 * octile(vx, vy, vz)
    if by_move and d != _NO_DIR:
        dx, dy, dz = moves[d, 0], moves[d, 1], moves[d, 2]
        cx, cy, cz = dy * vz - dz * vy, dz * vx - dx * vz, dx * vy - dy * vx
        dot = dx * vx + dy * vy + dz * vz
        if cx != 0 or cy != 0 or cz != 0 or dot < 0:  # a turn is needed
            ang = math.atan2(math.sqrt(float(cx * cx + cy * cy + cz * cz)), float(dot))
            ang = ang * _RAD_TO_DEG
            hn += lam2 * (ang if ang < 90.0 else 90.0) * _SHRINK
    return hn


@nb.njit(cache=True, inline="always", error_model="numpy")
def _to_goal(cell, dims, goal):
    """The offset from flat ``cell`` to the goal cell ``(x, y, z)``."""
    yz = dims[1] * dims[2]
    x = cell // yz
    r = cell - x * yz
    y = r // dims[2]
    return goal[0] - x, goal[1] - y, goal[2] - (r - y * dims[2])


@nb.njit(cache=True, inline="always", error_model="numpy")
def _rank(cell, tube):
    """A cell's number in the search: its rank in the tube, or itself on the whole map."""
    if tube.size == 0:
        return cell
    return np.searchsorted(tube, cell)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _record(table, rec, used, s, heap_room, cap):
    """``(rec, used, k)``: the record index ``k`` of state ``s``, its page opened (the pool
    grown when full) if it was never touched; ``k = -1`` when that would pass ``cap``."""
    k = slot_of(table, s)
    if k >= 0:
        return rec, used, k
    if used << PAGE_BITS == rec.shape[0]:
        if not room(table.size, 2 * used, heap_room, cap):
            return rec, used, -1
        rec = grow_store(rec)
    open_page(table, rec, used, s)
    return rec, used + 1, slot_of(table, s)


@nb.njit(cache=True, error_model="numpy")
def _walk_back(table, rec, found, n_dirs, tube):
    """The flat cells from the start to state ``found``, through the parent links."""
    k, s = 1, found
    while rec[slot_of(table, s), 1] >= 0:
        s = np.int64(rec[slot_of(table, s), 1])
        k += 1
    out = np.empty(k, np.int64)
    s = found
    for i in range(k - 1, -1, -1):
        c = s // n_dirs
        out[i] = tube[c] if tube.size else c
        s = np.int64(rec[slot_of(table, s), 1])
    return out


@nb.njit(cache=True, error_model="numpy")
def search(bits, tube, dims, goal, allowed, costs, moves, offsets, lam1, lam2, ends, limits):
    """A* from ``ends = (start cell, start direction, goal cell, goal direction)`` (flat
    cells; the goal direction ``-1``: any) under ``limits = (most states expanded or -1,
    memory cap in bytes or -1)``; ``goal`` is the goal cell's ``(x, y, z)``.

    Returns ``(status, expanded, path)``: :data:`FOUND` with the flat cells of the path,
    else :data:`NO_ROUTE` (the goal state cannot be reached), :data:`BUDGET` (the most
    states were expanded) or :data:`MEMORY` (the store and heap would pass the cap), with an
    empty path."""
    n_dirs = allowed.size
    by_move = n_dirs > 1
    n_cells = tube.size if tube.size else dims[0] * dims[1] * dims[2]
    table, rec = new_store(n_cells * n_dirs, 4)
    heap = new_heap(1024)
    none = np.empty(0, np.int64)
    s0 = _rank(ends[0], tube) * n_dirs + ends[1]
    goal_r = _rank(ends[2], tube)
    goal_s = -1 if ends[3] < 0 else goal_r * n_dirs + ends[3]
    open_page(table, rec, 0, s0)
    used, expanded = 1, 0
    rec[slot_of(table, s0), 0] = 0.0
    vx, vy, vz = _to_goal(ends[0], dims, goal)
    h0 = _heuristic(vx, vy, vz, ends[1], moves, lam1, lam2, by_move)
    heap_push(heap, 0, h0, h0, s0)
    n = 1
    while n > 0:
        cur = heap_pop(heap, n)
        n -= 1
        kc = slot_of(table, cur)
        gc = rec[kc, 0]
        if gc < 0.0:  # closed
            continue
        rc = cur // n_dirs
        d = cur - rc * n_dirs
        if rc == goal_r:
            if goal_s < 0 or cur == goal_s:
                return FOUND, expanded, _walk_back(table, rec, cur, n_dirs, tube)
            rec[kc, 0] = (
                -1.0 - gc
            )  # the goal cell entered by another move: not an end, not a way on
            continue
        if expanded == limits[0]:
            return BUDGET, expanded, none
        rec[kc, 0] = -1.0 - gc  # closed
        expanded += 1
        cell = tube[rc] if tube.size else rc
        vx, vy, vz = _to_goal(cell, dims, goal)
        word = bits[rc] & allowed[d]
        for m in range(26):
            if not (word >> m) & 1:
                continue
            nc = cell + offsets[m]
            dn = m if by_move else 0
            sn = _rank(nc, tube) * n_dirs + dn
            rec, used, kn = _record(table, rec, used, sn, heap.shape[0], limits[1])
            if kn < 0:
                return MEMORY, expanded, none
            ng = gc + costs[d, m]
            if ng < rec[kn, 0]:  # never for a closed state (its g is negative)
                hn = _heuristic(
                    vx - moves[m, 0],
                    vy - moves[m, 1],
                    vz - moves[m, 2],
                    dn,
                    moves,
                    lam1,
                    lam2,
                    by_move,
                )
                rec[kn, 0] = ng
                rec[kn, 1] = cur
                if n == heap.shape[0]:
                    if not room(table.size, used, 2 * n, limits[1]):
                        return MEMORY, expanded, none
                    heap = grow_heap(heap)
                heap_push(heap, n, ng + hn, hn, sn)
                n += 1
    return NO_ROUTE, expanded, none


_MOVES64 = np.ascontiguousarray(MOVES, np.int64)


def run_search(
    words: np.ndarray,
    shape,
    start: int,
    goal: int,
    allowed,
    costs: np.ndarray,
    *,
    lambda1: float = 1.0,
    lambda2: float = 0.0,
    tube: np.ndarray | None = None,
    start_dir: int = 0,
    goal_dir: int = -1,
    max_expanded: int | None = None,
    max_bytes: int | None = None,
):
    """:func:`search` with its arrays made: ``(status, expanded, flat cells of the path)``.

    ``words``: the flat legal-move mask (``uint32[X·Y·Z]``), or one word a ``tube`` cell;
    ``start``, ``goal``: flat cells; ``allowed``: one move mask a direction (one entry: a
    search over cells); ``costs``: ``float64[len(allowed), 26]``."""
    dims = np.asarray(shape, np.int64)
    y, z = int(shape[1]), int(shape[2])
    gx, r = divmod(int(goal), y * z)
    return search(
        np.ascontiguousarray(words, np.uint32),
        np.empty(0, np.int64) if tube is None else np.ascontiguousarray(tube, np.int64),
        dims,
        np.array([gx, r // z, r % z], np.int64),
        np.asarray(allowed, np.uint32).reshape(-1),
        np.ascontiguousarray(costs, np.float64),
        _MOVES64,
        flat_offsets(shape).astype(np.int64),
        float(lambda1),
        float(lambda2),
        np.array([start, start_dir, goal, goal_dir], np.int64),
        np.array(
            [-1 if max_expanded is None else max_expanded, -1 if max_bytes is None else max_bytes],
            np.int64,
        ),
    )
