"""The world model of paper §2.1: occupancy, the 26 moves, corner rules and legal-move masks.

Conventions (DESIGN §1):

* a map is ``bool[X, Y, Z]`` with **True = blocked**; outside the box is blocked;
* cells are integer ``(x, y, z)``; a cell is a point in space;
* a move goes to one of the 26 neighbours, in the fixed order of :data:`MOVES`;
* the corner rule decides which cells besides the target must be free:

  - ``"strict"`` (default, the MovingAI voxel benchmarks): every cell of the 2×2×2 (or
    2×2) box spanned by the two cells;
  - ``"sides"``: the axis neighbours of the move, i.e. the cells reached by each single
    non-zero component of the move (for a 3D diagonal the three face neighbours);
  - ``"none"``: only the target cell.

The legality of the 26 moves of every cell depends only on the map and the rule, so it is
computed once per map as a 26-bit mask per cell (:func:`legal_move_mask`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .errors import InputError, InputTypeError, show
from .grid import (
    CORNER_RULES,
    MOVE_LENGTHS,
    MOVE_LOOKUP,
    MOVE_PITCH_DEG,
    MOVES,
    N_MOVES,
    TURN_DEG,
    check_rule,
    corner_offsets,
    flat_index,
    octile,
)
from .memory import available_bytes, check_memory
from .schema import INT_PATTERN
from .sizes import zeros_in_class

__all__ = [
    # the grid geometry, re-exported from tgaco_jax.grid where it lives
    "MOVES",
    "MOVE_LOOKUP",
    "octile",
    "MOVE_LENGTHS",
    "MOVE_PITCH_DEG",
    "TURN_DEG",
    "N_MOVES",
    "CORNER_RULES",
    "check_rule",
    "corner_offsets",
    "flat_index",
    # the world model
    "World",
    "as_occupancy",
    "inflate",
    "parse_cell",
    "check_cell",
    "legal_move_mask",
    "make_world",
]


class World(NamedTuple):
    """A map ready for planning. Arrays may be NumPy or JAX arrays.

    The legal-move mask already contains the map bounds, obstacles and the corner rule.
    """

    occupancy: np.ndarray  # bool[X, Y, Z], True = blocked
    legal: np.ndarray  # uint32[X, Y, Z], bit m set when move MOVES[m] is legal from the cell
    start: np.ndarray  # int32[3]
    goal: np.ndarray  # int32[3]
    rule: str = "strict"  # the corner rule the legal mask was computed under


def as_occupancy(
    array, *, name: str = "map", free_is_one: bool = False, threshold: float | None = None
) -> np.ndarray:
    """Validate a 3D occupancy array and return it as ``bool[X, Y, Z]`` (True = blocked).

    Args:
      array: a boolean array, or a numeric array holding only 0 and 1 (any numbers with
        ``threshold``).
      name: how the array is named in error messages (a file name, for example).
      free_is_one: the paper's convention (§2.1): 0 = obstacle, 1 = free. Off by default,
        where 1/True = blocked.
      threshold: for numeric maps of other values (occupancy probabilities, 0–255 scans): a
        cell's value ``>= threshold`` counts as 1 (blocked; free with ``free_is_one``). A
        finite number; NaN cells are refused either way.
    """
    if not isinstance(free_is_one, bool | np.bool_):
        raise InputTypeError(f"free_is_one must be True or False, got {show(free_is_one)}")
    occ_field = getattr(array, "occupancy", None)  # a MapData or a World: its occupancy
    if occ_field is not None and isinstance(array, tuple):
        array = occ_field
    try:
        a = np.asarray(array)
    except (ValueError, TypeError):  # ragged nested lists
        raise InputError(f"{name}: occupancy must be a 3D array, got {show(array)}") from None
    if a.ndim != 3:
        raise InputError(f"{name}: occupancy must be a 3D array, got shape {a.shape}")
    if min(a.shape) < 1:
        raise InputError(f"{name}: occupancy must have at least one cell per axis, got {a.shape}")
    numeric = np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
    if threshold is not None:
        if isinstance(threshold, bool) or not isinstance(
            threshold, int | float | np.integer | np.floating
        ):
            raise InputTypeError(f"threshold must be a number, got {threshold!r}")
        if not math.isfinite(float(threshold)):
            raise InputError(f"threshold must be a finite number, got {threshold!r}")
        if not numeric:
            raise InputTypeError(f"{name}: threshold applies to numeric maps, got dtype {a.dtype}")
    if a.dtype == np.bool_:
        occ = a
    elif numeric:
        if np.issubdtype(a.dtype, np.floating) and np.isnan(a).any():
            idx = tuple(int(i) for i in np.argwhere(np.isnan(a))[0])
            raise InputError(f"{name}: occupancy holds NaN at {idx}")
        if threshold is not None:
            occ = a >= threshold
        else:
            bad = ~((a == 0) | (a == 1))
            if bad.any():
                idx = tuple(int(i) for i in np.argwhere(bad)[0])
                raise InputError(
                    f"{name}: occupancy must be boolean-like (only 0 and 1), found "
                    f"{show(a[idx])} at {idx}; for other values give a threshold "
                    "(threshold=T / --threshold T: values >= T are blocked)"
                )
            occ = a.astype(bool)
    else:
        raise InputTypeError(
            f"{name}: occupancy must be a boolean or 0/1 numeric array, got dtype {a.dtype}"
        )
    if free_is_one:
        occ = ~occ
    return np.ascontiguousarray(occ)


def inflate(occupancy, radius: float, *, edges: bool = False) -> np.ndarray:
    """Obstacles grown by a vehicle's radius: ``bool[X, Y, Z]``, True = blocked.

    A cell is blocked in the result when its centre lies within ``radius`` cells (Euclidean,
    inclusive, up to a relative 1e-9 so that ``np.sqrt(3)`` reaches distance √3) of the
    centre of a blocked cell: the dilation by the ball
    ``{d ∈ Z³ : |d| ≤ radius}``, exact. Plan on the result to keep a vehicle of that radius
    (in cells, measured centre to centre) clear of every obstacle; ``radius = 0`` returns the
    map as it is.

    Args:
      occupancy: ``bool[X, Y, Z]`` (True = blocked), or anything :func:`as_occupancy` takes.
      radius: the ball's radius in cells, a finite number ``>= 0``.
      edges: also grow the map's boundary (everything outside the map counts as blocked),
        so that the vehicle keeps ``radius`` from the edges too.
    """
    occ = as_occupancy(occupancy)
    if isinstance(radius, bool) or not isinstance(radius, int | float | np.integer | np.floating):
        raise InputTypeError(f"inflate radius must be a number of cells, got {show(radius)}")
    if not isinstance(edges, bool | np.bool_):
        raise InputTypeError(f"inflate edges must be True or False, got {show(edges)}")
    try:
        r = float(radius)
    except OverflowError:  # an int beyond float64
        raise InputError(
            f"inflate radius must be a finite number >= 0 cells, got {show(radius)}"
        ) from None
    if not (math.isfinite(r) and r >= 0.0):
        raise InputError(f"inflate radius must be a finite number >= 0 cells, got {show(radius)}")
    r2 = r * r * (1.0 + 1e-9)  # inclusive: radius sqrt(k) reaches distance sqrt(k) (float r²)
    k = int(math.floor(math.sqrt(r2)))
    if k == 0:
        return occ.copy()
    X, Y, Z = occ.shape
    # bounded by the map: every cell lies within the diagonal of every other one, and within
    # floor((min(X, Y, Z) + 1) / 2) of the outside; a larger ball blocks everything at once
    blocked = bool(occ.any())
    if (blocked and r2 >= (X - 1) ** 2 + (Y - 1) ** 2 + (Z - 1) ** 2) or (
        edges and r2 >= ((min(X, Y, Z) + 1) // 2) ** 2
    ):
        return np.ones_like(occ)
    if not (blocked or edges):
        return occ.copy()
    if k <= _INFLATE_LOOP_MAX:
        return _inflate_windows(occ, r2, k, edges)
    return _inflate_edt(occ, r2, edges)


#: Up to this radius (cells) the dilation ORs shifted windows (about 4/3·π·k³ passes over the
#: map); beyond it the exact Euclidean distance transform is faster. Measured on random maps
#: of 1 % obstacles: 200³ at radius 1 takes 0.01 s by windows and 1.6 s by the transform, at
#: radius 6 1.1 s and 1.4 s.
_INFLATE_LOOP_MAX = 6


def _inflate_windows(occ: np.ndarray, r2: float, k: int, edges: bool) -> np.ndarray:
    """The dilation by the ball ``|d|² <= r2`` (``k = floor(sqrt(r2))``) as an OR of windows."""

    X, Y, Z = occ.shape
    padded = (X + 2 * k) * (Y + 2 * k) * (Z + 2 * k)
    check_memory(
        f"inflating a {X}x{Y}x{Z} map by {math.sqrt(r2 / (1 + 1e-9)):g} cells",
        padded + 2 * occ.size,
        available_bytes(),
        explicit=False,
    )
    pad = np.pad(occ, k, constant_values=bool(edges))
    out = np.zeros_like(occ)
    rng = range(-k, k + 1)
    for dx in rng:
        for dy in rng:
            if dx * dx + dy * dy > r2:
                continue
            # the z-extent of the ball in this (dx, dy) column, as one OR over a window
            h = int(math.floor(math.sqrt(r2 - dx * dx - dy * dy)))
            col = pad[k + dx : k + dx + X, k + dy : k + dy + Y]
            for dz in range(-h, h + 1):
                out |= col[:, :, k + dz : k + dz + Z]
    return out


def _inflate_edt(occ: np.ndarray, r2: float, edges: bool) -> np.ndarray:
    """The same dilation through scipy's exact Euclidean distance transform: a cell is
    blocked when its squared distance to the nearest blocked cell (an integer, recovered
    exactly by rounding) is at most ``r2``."""
    from scipy import ndimage

    X, Y, Z = occ.shape
    src = np.pad(occ, 1, constant_values=True) if edges else occ
    # the transform's int32 feature map (3 a cell), its float64 distances and our temporaries
    check_memory(
        f"inflating a {X}x{Y}x{Z} map by {math.sqrt(r2 / (1 + 1e-9)):g} cells",
        30 * src.size,
        available_bytes(),
        explicit=False,
    )
    if not src.any():
        return np.zeros_like(occ)
    d = ndimage.distance_transform_edt(~src)
    out = np.rint(np.square(d, out=d), out=d) <= r2
    return out[1:-1, 1:-1, 1:-1] if edges else out


def parse_cell(value, *, what: str = "cell") -> np.ndarray:
    """Turn ``"x,y,z"`` or a 3-sequence of integers into ``int32[3]``."""
    if isinstance(value, str):
        import re

        parts = [p.strip(" \t") for p in value.split(",")]
        if not all(re.fullmatch(INT_PATTERN, p) for p in parts):
            raise InputError(f"{what}: expected three integers 'x,y,z', got {show(value)}")
        vals = [int(p) for p in parts]
    else:
        try:
            obj = np.ravel(np.asarray(value, dtype=object))
            arr = np.asarray(value)
        except (ValueError, TypeError):  # ragged or not array-like
            raise InputError(
                f"{what}: expected three integers (x, y, z), got {show(value)}"
            ) from None
        if any(isinstance(v, bool | np.bool_) for v in obj):
            raise InputError(
                f"{what}: coordinates must be integers, not booleans, got {show(value)}"
            )
        if arr.shape != (3,) or arr.dtype.kind not in "iuf":
            raise InputError(f"{what}: expected three integers (x, y, z), got {show(value)}")
        if not np.issubdtype(arr.dtype, np.integer):
            f = np.asarray(arr, dtype=float)
            if not (np.all(np.isfinite(f)) and np.all(f == np.round(f))):
                raise InputError(f"{what}: coordinates must be integers, got {show(value)}")
        vals = [int(v) for v in arr]
    if len(vals) != 3:
        raise InputError(f"{what}: expected three integers 'x,y,z', got {value!r}")
    if any(abs(v) > 2**31 - 1 for v in vals):
        raise InputError(f"{what}: coordinates {tuple(vals)} are too large for any map")
    return np.array(vals, dtype=np.int32)


def check_cell(occupancy: np.ndarray, cell, *, what: str = "cell") -> np.ndarray:
    """Validate that ``cell`` lies inside the map and is free; return it as ``int32[3]``."""
    c = parse_cell(cell, what=what)
    shape = occupancy.shape
    if np.any(c < 0) or np.any(c >= np.array(shape)):
        raise InputError(
            f"{what} {tuple(int(v) for v in c)} is outside the map of shape {tuple(shape)}; "
            f"allowed: 0 <= x < {shape[0]}, 0 <= y < {shape[1]}, 0 <= z < {shape[2]}"
        )
    if occupancy[tuple(c)]:
        raise InputError(f"{what} {tuple(int(v) for v in c)} is on a blocked cell")
    return c


def legal_move_mask(occupancy: np.ndarray, rule: str = "strict") -> np.ndarray:
    """The 26-bit legal-move mask of every cell, ``uint32[X, Y, Z]`` (once per map).

    Bit ``m`` is set when ``MOVES[m]`` from this (free) cell stays inside the map, lands on
    a free cell and passes the corner rule. Blocked cells have mask 0.

    Vectorised bit operations, slab by slab along x (temporaries of a few MB, whatever the
    map): for ``strict`` the free 2×2(×2) boxes are built once per slab from pairwise ANDs of
    shifted views (a move is legal where the box it spans is free, read at the box's low
    corner); the mask is assembled byte by byte (eight moves per ``uint8`` plane) and viewed
    as ``uint32``. About 1 s for 62 M cells on one core.
    """
    occ = as_occupancy(occupancy)
    check_rule(rule)
    X, Y, Z = occ.shape
    free = np.pad(~occ, 1, constant_values=False)  # outside the box is blocked
    # the mask's four bytes, little-endian, in a zero buffer of the map's size class (the
    # device world moves it as it is: no padded copy of the mask)
    out = zeros_in_class((X, Y, Z), np.uint8, (4,))
    slab = max(1, min(X, (1 << 22) // max(1, Y * Z)))  # ~4 M cells a slab
    for x0 in range(0, X, slab):
        x1 = min(X, x0 + slab)
        out[x0:x1] = _mask_bytes(free[x0 : x1 + 2], rule)
    return out.view("<u4").reshape(X, Y, Z).astype(np.uint32, copy=False)


def _mask_bytes(free: np.ndarray, rule: str) -> np.ndarray:
    """The four mask bytes of the cells ``free[1:-1, 1:-1, 1:-1]`` (``free`` padded by one)."""
    X, Y, Z = (n - 2 for n in free.shape)

    def at(e, arr=free) -> np.ndarray:  # arr[c + e] for the inner cells c (e in -1..1)
        return arr[1 + e[0] : 1 + e[0] + X, 1 + e[1] : 1 + e[1] + Y, 1 + e[2] : 1 + e[2] + Z]

    if rule == "strict":
        boxes = _free_boxes(free)

        def legal(d) -> np.ndarray:
            axes = tuple(a for a in range(3) if d[a])
            low = tuple(min(int(v), 0) for v in d)
            return at(low, boxes[axes])
    else:

        def legal(d) -> np.ndarray:
            ok = at((0, 0, 0)) & at(d)
            if rule == "sides":
                for a in range(3):
                    if d[a]:
                        ok = ok & at(tuple(int(d[a]) if b == a else 0 for b in range(3)))
            return ok

    out = np.zeros((X, Y, Z, 4), np.uint8)
    for m, d in enumerate(MOVES):
        plane = out[..., m >> 3]
        plane |= legal(tuple(int(v) for v in d)).view(np.uint8) << np.uint8(m & 7)
    return out


def _free_boxes(free: np.ndarray) -> dict[tuple[int, ...], np.ndarray]:
    """For every non-empty set of axes, ``box[c]`` = every cell of the 2-wide box from ``c``
    along those axes is free (padded like ``free``; the last plane of each axis is False)."""

    def shifted(arr: np.ndarray, axis: int) -> np.ndarray:  # arr[c + e_axis], False past the end
        out = np.zeros_like(arr)
        src = [slice(None)] * 3
        dst = [slice(None)] * 3
        src[axis], dst[axis] = slice(1, None), slice(None, -1)
        out[tuple(dst)] = arr[tuple(src)]
        return out

    b: dict[tuple[int, ...], np.ndarray] = {}
    for a in range(3):
        b[(a,)] = free & shifted(free, a)
    b[(0, 1)] = b[(0,)] & shifted(b[(0,)], 1)
    b[(0, 2)] = b[(0,)] & shifted(b[(0,)], 2)
    b[(1, 2)] = b[(1,)] & shifted(b[(1,)], 2)
    b[(0, 1, 2)] = b[(0, 1)] & shifted(b[(0, 1)], 2)
    return b


def make_world(occupancy, start, goal, rule: str = "strict") -> World:
    """Validate a map, a start and a goal, and precompute the legal-move mask (NumPy)."""
    occ = as_occupancy(occupancy)
    s = check_cell(occ, start, what="start")
    g = check_cell(occ, goal, what="goal")
    if np.array_equal(s, g):
        raise InputError(f"start and goal are the same cell {tuple(int(v) for v in s)}")
    return World(occupancy=occ, legal=legal_move_mask(occ, rule), start=s, goal=g, rule=rule)
