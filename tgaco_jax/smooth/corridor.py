"""A safe flight corridor from a grid path: overlapping axis-aligned free boxes (NumPy).

The path is cut into its straight runs (the longest stretches of one move). Each run's
bounding box of cells is its box when every cell of it is free; a diagonal run whose box
holds a blocked cell is halved until each piece's box is free (a single step's box, its two
cells' 2×2×2 block, is free under the ``strict`` corner rule). Each box then grows, one
layer of cells a face at a time in turn, while the new layer is inside the map and free, up
to ``grow`` layers a face. Consecutive boxes share the cell where one piece ends and the
next begins, so they overlap.

In continuous coordinates a box of cells ``lo … hi`` is the free region
``[lo − 0.5, hi + 0.5]`` (a blocked cell is the closed cube ``[c − 0.5, c + 0.5]³``);
:func:`corridor` returns it shrunk by ``margin`` on every face, so a curve inside it keeps
``margin`` from every blocked cube.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Corridor", "corridor", "straight_runs", "distance_field", "clearance_window"]


class Corridor(NamedTuple):
    """The boxes of a grid path, in order along it."""

    lo: np.ndarray  # float64[B, 3], each box's low corner (continuous, shrunk by the margin)
    hi: np.ndarray  # float64[B, 3], each box's high corner
    cells_lo: np.ndarray  # int64[B, 3], the box's cells: cells_lo … cells_hi (inclusive)
    cells_hi: np.ndarray  # int64[B, 3]
    pieces: np.ndarray  # int64[B + 1], box b holds the path's cells pieces[b] … pieces[b + 1]


def straight_runs(path: np.ndarray) -> list[int]:
    """The indices where the path's move changes, with its first and last cell: run ``r``
    is ``path[ends[r] : ends[r + 1] + 1]``."""
    moves = np.diff(path, axis=0)
    change = np.flatnonzero(np.any(moves[1:] != moves[:-1], axis=1)) + 1
    return [0, *change.tolist(), len(path) - 1]


def _free(occ: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the cells ``lo … hi`` are inside the map and all free."""
    if np.any(lo < 0) or np.any(hi >= occ.shape):
        return False
    return not occ[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1].any()


def _pieces(path: np.ndarray, occ: np.ndarray) -> list[int] | None:
    """The runs, halved until each piece's box of cells is free; None when a single step's
    box is not (a corner cut under the ``sides`` or ``none`` rule)."""
    ends = straight_runs(path)
    out = [0]
    for a, b in zip(ends[:-1], ends[1:], strict=True):
        todo = [(a, b)]
        while todo:
            i, j = todo.pop()
            seg = path[i : j + 1]
            if _free(occ, seg.min(0), seg.max(0)):
                out.append(j)
            elif j - i == 1:
                return None
            else:
                m = (i + j) // 2
                todo += [(m, j), (i, m)]  # the first half is popped first
    return out


def _grow(occ: np.ndarray, lo: np.ndarray, hi: np.ndarray, grow: int):
    """Grow a free box one layer a face at a time, round robin, up to ``grow`` a face."""
    lo, hi = lo.copy(), hi.copy()
    left = np.full((3, 2), grow)
    while left.any():
        moved = False
        for axis in range(3):
            for side in (0, 1):
                if not left[axis, side]:
                    continue
                nlo, nhi = lo.copy(), hi.copy()
                if side == 0:
                    nlo[axis] -= 1
                    layer_lo, layer_hi = nlo.copy(), hi.copy()
                    layer_hi[axis] = nlo[axis]
                else:
                    nhi[axis] += 1
                    layer_lo, layer_hi = lo.copy(), nhi.copy()
                    layer_lo[axis] = nhi[axis]
                if _free(occ, layer_lo, layer_hi):
                    lo, hi = nlo, nhi
                    left[axis, side] -= 1
                    moved = True
                else:
                    left[axis, side] = 0
        if not moved:
            break
    return lo, hi


def corridor(
    path: np.ndarray, occ: np.ndarray, *, grow: int = 3, margin: float = 0.1
) -> Corridor | None:
    """The corridor of a grid path ``int[K, 3]`` on ``occ`` (True = blocked), or None when a
    step's own box is not free (a path planned under the ``sides`` or ``none`` rule that
    grazes a blocked cube)."""
    path = np.asarray(path, np.int64)
    cuts = _pieces(path, occ)
    if cuts is None:
        return None
    los, his = [], []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        seg = path[a : b + 1]
        lo, hi = _grow(occ, seg.min(0), seg.max(0), grow)
        los.append(lo)
        his.append(hi)
    cells_lo, cells_hi = np.array(los), np.array(his)
    return Corridor(
        lo=cells_lo - 0.5 + margin,
        hi=cells_hi + 0.5 - margin,
        cells_lo=cells_lo,
        cells_hi=cells_hi,
        pieces=np.array(cuts, np.int64),
    )


_FIELDS: dict[tuple, np.ndarray] = {}  # occupancy digest -> its distance field (a few kept)


def _field(occ: np.ndarray) -> np.ndarray:
    """The distance from each cell centre to the nearest blocked cell's centre less 0.5
    (cells; 0 in blocked cells): the distance to that cell's cube along an axis, and an
    upper bound of it on a diagonal (0.914 against 0.866 at offset (1, 1, 1)). The soft
    clearance term reads it; safety is the corridor's."""
    from scipy.ndimage import distance_transform_edt  # scipy: loaded when a path is smoothed

    return np.maximum(distance_transform_edt(~occ) - 0.5, 0.0).astype(np.float32)


def distance_field(occ: np.ndarray) -> np.ndarray:
    """:func:`_field` of the map with one blocked cell around it (outside the map is
    blocked), ``float32[X + 2, Y + 2, Z + 2]``: computed once per map (a few kept)."""
    # deferred: world_device loads JAX, which smoothing has loaded by now (its solver)
    from ..world_device import legal_digest  # the digest of an array, once per array object

    key = (legal_digest(occ), occ.shape)
    if key not in _FIELDS:
        if len(_FIELDS) >= 4:
            _FIELDS.pop(next(iter(_FIELDS)))
        _FIELDS[key] = _field(np.pad(occ, 1, constant_values=True))
    return _FIELDS[key]


#: The largest clearance window (cells): beyond it the clearance term is left out (a zero
#: field) rather than a distance transform of tens of millions of cells computed.
CLEARANCE_CELLS = 1 << 24


def window_box(corridors: list[Corridor], want: float) -> tuple[np.ndarray, np.ndarray]:
    """``(origin, size)`` of the clearance window of ``corridors`` (see
    :func:`clearance_window`)."""
    pad = int(np.ceil(want)) + 1
    lo = np.min([c.cells_lo.min(0) for c in corridors], axis=0) - pad
    hi = np.max([c.cells_hi.max(0) for c in corridors], axis=0) + pad
    return lo, -(-(hi - lo + 1) // 16) * 16


def clearance_window(occ: np.ndarray, corridors: list[Corridor], want: float):
    """The distance from the nearest blocked cube on a window holding every box of
    ``corridors`` and ``ceil(want) + 1`` cells around them (exact where the clearance term
    reads it, below ``want``), its sides rounded up to multiples of 16 (a few sizes compile):
    ``(dist float32[A, B, C], origin int64[3])``; the window's point ``i`` is the map's
    ``origin + i``. A window of at least half the map reads :func:`distance_field` (once
    per map); a smaller one has its own transform (a big map is never transformed whole).
    A window over :data:`CLEARANCE_CELLS` is a 16³ zero field: no clearance term."""
    lo, size = window_box(corridors, want)
    if int(np.prod(size)) > CLEARANCE_CELLS:
        return np.zeros((16, 16, 16), np.float32), lo
    a = np.maximum(lo, -1)
    b = np.minimum(lo + size, np.array(occ.shape) + 1)
    inner = tuple(slice(x - o, y - o) for x, y, o in zip(a, b, lo, strict=True))
    if 2 * int(np.prod(size)) >= occ.size:
        out = np.zeros(tuple(size), np.float32)  # beyond the map's blocked border: 0
        out[inner] = distance_field(occ)[
            tuple(slice(x + 1, y + 1) for x, y in zip(a, b, strict=True))
        ]
        return out, lo
    sub = np.ones(tuple(size), bool)  # outside the map: blocked
    m0, m1 = np.maximum(lo, 0), np.minimum(lo + size, occ.shape)
    sub[tuple(slice(x - o, y - o) for x, y, o in zip(m0, m1, lo, strict=True))] = occ[
        tuple(slice(x, y) for x, y in zip(m0, m1, strict=True))
    ]
    return _field(sub), lo
