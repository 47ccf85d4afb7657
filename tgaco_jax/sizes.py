"""Size classes: one compiled colony program serves every map of a class.

A program's array shapes come from two numbers, not from the map's dimensions:

* the **cells** of its device world, the map's cell count rounded up to the next value of
  the geometric series ``ceil32(RATIO**k)`` (cells past the map are blocked and never
  entered, so a map of ``n`` cells is padded by less than ``RATIO``, and to at least 32
  cells, the bitset's word), and beyond
  :data:`BIG_CELLS` (4 M cells) of the finer ``BIG_ANCHOR·BIG_RATIO**k`` (3 % apart);
* the **steps** of its stacks, the default walk budget ``4·(X + Y + Z)`` rounded up to the
  next value of a series anchored at the class's cube, ``12·∛cells · RATIO**j`` (a near-cube
  map of the class takes the first, ``j = 0``; an elongated one a later step).

The map's dimensions and its walk budget are data (``ColonyWorld.dims``), and every flat
index is the map's own (``(x·Y + y)·Z + z`` of the map, not of the padding), so a map
planned in its class returns the same bits as in a program of its own size.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

__all__ = [
    "RATIO",
    "BIG_CELLS",
    "BIG_RATIO",
    "BIG_ANCHOR",
    "SizeClass",
    "cell_class",
    "step_class",
    "size_of",
    "zeros_in_class",
    "class_buffer",
]

#: The ratio of consecutive classes (cells and steps).
RATIO = 1.25
#: Above this many cells the cell classes follow the finer ratio :data:`BIG_RATIO`: a big
#: map's padding costs memory in every ant's bitset, and its compile is a small part of
#: its preparation.
BIG_CELLS = 1 << 22
BIG_RATIO = 1.03125


class SizeClass(NamedTuple):
    """The static sizes of a colony program."""

    cells: int  # cells of the device world (the map's cell count, rounded up)
    steps: int  # stack capacity of a walk (the default budget 4·(X+Y+Z), rounded up)


def _series_at_least(n: float, base: float, ratio: float = RATIO) -> int:
    """The least ``ceil(base·ratio**k)``, ``k ≥ 0``, that is at least ``n``."""
    k = max(0, math.ceil(math.log(max(n, 1.0) / base, ratio) - 1e-9))
    while math.ceil(base * ratio**k) < n:
        k += 1
    while k > 0 and math.ceil(base * ratio ** (k - 1)) >= n:
        k -= 1
    return math.ceil(base * ratio**k)


def _ceil32(n: float) -> int:
    return 32 * math.ceil(n / 32)


#: Where the finer cell classes begin: the first class at or above :data:`BIG_CELLS`.
BIG_ANCHOR = _ceil32(_series_at_least(BIG_CELLS, 1.0))


def cell_class(n_cells: int) -> int:
    """The cells of the class of a map of ``n_cells``: a multiple of 32 (the bitset word);
    ``RATIO`` apart up to :data:`BIG_CELLS`, ``BIG_RATIO`` apart from :data:`BIG_ANCHOR` on."""
    if n_cells > BIG_CELLS:
        return _ceil32(_series_at_least(n_cells, BIG_ANCHOR, BIG_RATIO))
    return _ceil32(_series_at_least(n_cells, 1.0))


def step_class(budget: int, cells: int) -> int:
    """The stack capacity of a walk budget ``budget`` in a class of ``cells`` (the finer
    ratio in the big classes)."""
    ratio = BIG_RATIO if cells > BIG_ANCHOR else RATIO
    return _series_at_least(budget, 12.0 * cells ** (1.0 / 3.0), ratio)


def size_of(shape: Sequence[int]) -> SizeClass:
    """The class of a map of ``shape`` (X, Y, Z)."""
    dims = [int(v) for v in shape]
    cells = cell_class(math.prod(dims))
    return SizeClass(cells, step_class(4 * sum(dims), cells))


#: The buffers of :func:`zeros_in_class`: ``id(buffer) -> (weakref to it, the map's cells)``.
_BUFFERS: dict[int, tuple[weakref.ref, int]] = {}


def zeros_in_class(shape: Sequence[int], dtype, extra: tuple[int, ...] = ()) -> np.ndarray:
    """``np.zeros(shape + extra, dtype)`` as the first cells of a zero buffer of the map's
    class (``cell_class(X·Y·Z)`` cells): a device world then moves that buffer as it is
    (:func:`class_buffer`), with no padded copy of a big map's array."""
    n = math.prod(int(v) for v in shape)
    buf = np.zeros((cell_class(n), *extra), dtype)
    if len(_BUFFERS) > 64:
        for k in [k for k, (ref, _) in _BUFFERS.items() if ref() is None]:
            del _BUFFERS[k]
    _BUFFERS[id(buf)] = (weakref.ref(buf), n)
    return buf[:n].reshape(*(int(v) for v in shape), *extra)


def class_buffer(x: np.ndarray, cells: int) -> np.ndarray | None:
    """The ``cells`` flat values of the buffer behind ``x`` when ``x`` is a whole map array
    made by :func:`zeros_in_class` (so the values past the map are that buffer's zeros,
    never another map's cells), viewed as ``x``'s dtype; else None."""
    if not isinstance(x.base, np.ndarray):
        return None
    base: np.ndarray = x.base
    hit = _BUFFERS.get(id(base))
    if hit is None or hit[0]() is not base or hit[1] != x.size or not x.flags.c_contiguous:
        return None
    start = base.__array_interface__["data"][0]
    if x.__array_interface__["data"][0] != start or base.nbytes < cells * x.itemsize:
        return None
    return base.reshape(-1).view(x.dtype)[:cells]
