"""Size classes: one compiled colony program serves every map of a class.

A program's array shapes come from two numbers, not from the map's dimensions:

* the **cells** of its device world, the map's cell count rounded up to the next value of
  the geometric series ``ceil32(RATIO**k)`` (cells past the map are blocked and never
  entered, so a map of ``n`` cells is padded by less than ``RATIO``);
* the **steps** of its stacks, the default walk budget ``4·(X + Y + Z)`` rounded up to the
  next value of a series anchored at the class's cube, ``12·∛cells · RATIO**j`` (a near-cube
  map of the class takes the first, ``j = 0``; an elongated one a later step).

The map's dimensions and its walk budget are data (``ColonyWorld.dims``), and every flat
index is the map's own (``(x·Y + y)·Z + z`` of the map, not of the padding), so a map
planned in its class returns the same bits as in a program of its own size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

__all__ = ["RATIO", "SizeClass", "cell_class", "step_class", "size_of"]

#: The ratio of consecutive classes (cells and steps).
RATIO = 1.25


class SizeClass(NamedTuple):
    """The static sizes of a colony program."""

    cells: int  # cells of the device world (the map's cell count, rounded up)
    steps: int  # stack capacity of a walk (the default budget 4·(X+Y+Z), rounded up)


def _series_at_least(n: float, base: float) -> int:
    """The least ``ceil(base·RATIO**k)``, ``k ≥ 0``, that is at least ``n``."""
    k = max(0, math.ceil(math.log(max(n, 1.0) / base, RATIO) - 1e-9))
    while math.ceil(base * RATIO**k) < n:
        k += 1
    while k > 0 and math.ceil(base * RATIO ** (k - 1)) >= n:
        k -= 1
    return math.ceil(base * RATIO**k)


def cell_class(n_cells: int) -> int:
    """The cells of the class of a map of ``n_cells``: a multiple of 32 (the bitset word)."""
    return 32 * math.ceil(_series_at_least(n_cells, 1.0) / 32)


def step_class(budget: int, cells: int) -> int:
    """The stack capacity of a walk budget ``budget`` in a class of ``cells``."""
    return _series_at_least(budget, 12.0 * cells ** (1.0 / 3.0))


def size_of(shape: Sequence[int]) -> SizeClass:
    """The class of a map of ``shape`` (X, Y, Z)."""
    dims = [int(v) for v in shape]
    cells = cell_class(math.prod(dims))
    return SizeClass(cells, step_class(4 * sum(dims), cells))
