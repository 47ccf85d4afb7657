"""What a compiled search returns as its status (no numba here: the planners read these
before the kernels are loaded)."""

from __future__ import annotations

__all__ = [
    "FOUND",
    "NO_ROUTE",
    "BUDGET",
    "MEMORY",
    "STATE_BYTES",
    "ENTRY_BYTES",
    "PAGE_BITS",
    "PAGE",
]

#: the goal state was taken from the heap: a path
FOUND = 0
#: the heap ran empty: the goal state cannot be reached
NO_ROUTE = -1
#: the most states the caller allowed were expanded
BUDGET = -2
#: the store and heap would pass the memory cap
MEMORY = -3
#: bytes a state of a touched page holds in the store: g (negative once closed) and parent
STATE_BYTES = 16
#: bytes of one heap entry: f and h (float64), the state (as a float64)
ENTRY_BYTES = 24
#: log2 of the states in one page of the store (a page table entry of 4 B each)
PAGE_BITS = 9
#: states in one page of the store (19 cells of 27 states; 512 cells of one)
PAGE = 1 << PAGE_BITS
