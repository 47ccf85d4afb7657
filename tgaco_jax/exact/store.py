"""The two data structures of the compiled exact searches (numba, no Python objects).

* a binary **heap** of entries ``(f, h, state)`` in three parallel arrays, ordered
  lexicographically: the least ``f``, then the least ``h``, then the least state index, so
  its pops come in exactly the order of :mod:`heapq` over the same tuples and a search is
  deterministic;
* a **paged store** of every state's record ``(g, parent)`` (float64 both; a closed
  state's g is negative, ``-1 - g``, so one read tells closed, open and its cost; a state
  index below 2**53 is exact as a float64):
  a page table of ``int32`` (one entry a page of :data:`PAGE` states) and pages taken from
  a pool when a state of theirs is first reached, so memory grows with the region a search
  touches (:data:`STATE_BYTES` a state of a touched page), not with the map, while a state
  is found with two array reads, as in a dense array.

Both grow by doubling; a search passes its memory cap in bytes and stops when a growth
would pass it (:func:`room`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .status import ENTRY_BYTES, STATE_BYTES

__all__ = ["PAGE", "PAGE_BITS", "TABLE_BYTES"]

#: log2 of the states in one page of the store
PAGE_BITS = 9
#: states in one page of the store (19 cells of 27 states; 512 cells of one)
PAGE = 1 << PAGE_BITS
#: bytes of the page table a state (one int32 a page)
TABLE_BYTES = 4 / PAGE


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
