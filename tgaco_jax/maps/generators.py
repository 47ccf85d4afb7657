"""Seeded map generators and a vectorised reachability test (NumPy).

Every generator returns ``bool[X, Y, Z]`` (True = blocked, z is the height axis) and
guarantees that the goal is reachable from the start under the given corner rule:

* the start and goal cells, and the cells within ``margin`` (Chebyshev distance) of them,
  are always free;
* obstacles are placed until about ``fill`` of all cells are blocked (the last placement
  may overshoot a little);
* if the goal is not reachable, the generator tries again with a seed derived
  deterministically from ``seed`` (attempt ``k > 0`` uses ``np.random.default_rng((seed, k))``,
  attempt 0 uses ``np.random.default_rng(seed)``), and raises ``ValueError`` after
  ``max_tries`` attempts.

Only integer draws decide the built-in maps (:mod:`tgaco_jax.maps.builtin`), so that they do
not depend on the platform's floating point; :func:`terrain` is the one generator that uses
floating point (its height field).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..errors import InputError, InputTypeError
from ..world import check_rule
from .reach import cell_in, reachable, step_distances

__all__ = [
    "GENERATORS",
    "random_boxes",
    "city",
    "walls",
    "terrain",
    "shells",
    "reachable",
    "step_distances",
]

_MAX_FILL = 0.9


# --------------------------------------------------------------------------- reachability


# --------------------------------------------------------------------------- shared machinery


def _shape3(shape, fn: str) -> tuple[int, int, int]:
    try:
        s = tuple(int(v) for v in shape)
        ok = len(s) == 3 and all(v >= 1 and v == w for v, w in zip(s, shape, strict=True))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(f"{fn}: shape must be three positive integers (X, Y, Z), got {shape!r}")
    return s  # type: ignore[return-value]


class _Setup:
    """Validated arguments shared by all generators."""

    def __init__(self, fn, shape, fill, seed, start, goal, rule, margin, max_tries):
        self.fn = fn
        self.shape = _shape3(shape, fn)
        if isinstance(fill, bool) or not isinstance(fill, int | float | np.number):
            raise InputTypeError(f"{fn}: fill must be a number in [0, {_MAX_FILL}], got {fill!r}")
        if not 0.0 <= float(fill) <= _MAX_FILL:
            raise InputError(f"{fn}: fill must be in [0, {_MAX_FILL}], got {fill!r}")
        self.fill = float(fill)
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InputError(f"{fn}: seed must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        check_rule(rule)
        self.rule = rule
        if isinstance(margin, bool) or not isinstance(margin, int | np.integer) or margin < 0:
            raise InputError(f"{fn}: margin must be a non-negative integer, got {margin!r}")
        if isinstance(max_tries, bool) or not isinstance(max_tries, int) or max_tries < 1:
            raise InputError(f"{fn}: max_tries must be a positive integer, got {max_tries!r}")
        self.max_tries = max_tries
        hi = np.array(self.shape, dtype=np.int32) - 1
        self.start = cell_in(
            self.shape, np.zeros(3, np.int32) if start is None else start, f"{fn}: start"
        )
        self.goal = cell_in(self.shape, hi if goal is None else goal, f"{fn}: goal")
        if np.array_equal(self.start, self.goal):
            raise InputError(
                f"{fn}: start and goal are the same cell {tuple(int(v) for v in self.start)}"
            )
        self.protect = np.zeros(self.shape, dtype=bool)  # bool[X, Y, Z], cells kept free
        for c in (self.start, self.goal):
            lo = np.maximum(c - margin, 0)
            up = np.minimum(c + margin + 1, self.shape)
            self.protect[lo[0] : up[0], lo[1] : up[1], lo[2] : up[2]] = True
        size = self.protect.size
        self.target = min(int(round(self.fill * size)), size - int(self.protect.sum()))

    def run(self, build: Callable[[np.random.Generator, _Canvas], None]) -> np.ndarray:
        """Build maps attempt after attempt until the goal is reachable."""
        for attempt in range(self.max_tries):
            rng = np.random.default_rng(self.seed if attempt == 0 else (self.seed, attempt))
            canvas = _Canvas(self.protect, self.target)
            build(rng, canvas)
            if reachable(canvas.occ, self.start, self.goal, self.rule):
                return canvas.occ
        raise InputError(
            f"{self.fn}: goal {tuple(int(v) for v in self.goal)} not reachable from start "
            f"{tuple(int(v) for v in self.start)} under rule {self.rule!r} after {self.max_tries} "
            f"tries (seed {self.seed}, fill {self.fill:g}); lower fill, change the seed or raise max_tries"
        )


class _Canvas:
    """An occupancy being built: boxes go in, protected cells stay free, blocked cells counted."""

    def __init__(self, protect: np.ndarray, target: int):
        self.protect = protect  # bool[X, Y, Z]
        self.occ = np.zeros(protect.shape, dtype=bool)  # bool[X, Y, Z]
        self.shape = protect.shape
        self.count = 0
        self.target = target
        # bounds the placements so that no parameter choice can loop forever
        self.budget = 1000 + 200 * max(target, 1)

    @property
    def full(self) -> bool:
        return self.count >= self.target

    def box(self, lo: Sequence[int], hi: Sequence[int]) -> None:
        """Block the box ``lo <= cell < hi`` (clipped to the map), except protected cells."""
        lo = np.clip(np.asarray(lo), 0, self.shape)
        hi = np.clip(np.asarray(hi), 0, self.shape)
        sl = tuple(slice(int(a), int(b)) for a, b in zip(lo, hi, strict=True))
        new = ~self.occ[sl] & ~self.protect[sl]
        self.count += int(np.count_nonzero(new))
        self.occ[sl] |= new
        self.budget -= 1

    def cells(self, mask: np.ndarray) -> None:
        """Block the cells of ``mask`` (``bool[X, Y, Z]``), except protected cells."""
        new = mask & ~self.occ & ~self.protect
        self.count += int(np.count_nonzero(new))
        self.occ |= new

    def fill_with(self, place: Callable[[], None], fn: str) -> None:
        """Call ``place`` until the target count is reached."""
        while not self.full:
            if self.budget <= 0:
                raise InputError(f"{fn}: could not reach the requested fill; lower fill")
            place()


def _random_box(rng: np.random.Generator, shape, side_lo, side_hi, z_lo=0, z_hi=None):
    """A random box ``(lo, hi)`` with per-axis side in ``[side_lo, side_hi]`` (clipped to the map).

    Its bottom lies in ``[z_lo, z_hi]`` (``z_hi`` defaults to the highest that fits).
    """
    side = [
        int(rng.integers(min(a, n), min(b, n) + 1))
        for a, b, n in zip(side_lo, side_hi, shape, strict=True)
    ]
    lo = [int(rng.integers(0, n - s + 1)) for n, s in zip(shape[:2], side[:2], strict=True)]
    top = shape[2] - side[2] if z_hi is None else min(z_hi, shape[2] - side[2])
    lo.append(int(rng.integers(min(z_lo, top), top + 1)))
    return lo, [a + s for a, s in zip(lo, side, strict=True)]


def _default_side(shape) -> tuple[int, ...]:
    return tuple(max(2, n // 4) for n in shape)


# --------------------------------------------------------------------------- generators


def random_boxes(
    shape: Sequence[int],
    fill: float = 0.25,
    seed: int = 0,
    start=None,
    goal=None,
    *,
    max_side: Sequence[int] | int | None = None,
    rule: str = "strict",
    margin: int = 1,
    max_tries: int = 20,
) -> np.ndarray:
    """Random axis-aligned boxes until about ``fill`` of the cells are blocked.

    Args:
      shape: ``(X, Y, Z)``.
      fill: the target fraction of blocked cells, in ``[0, 0.9]``.
      seed: the seed of ``np.random.default_rng``.
      start, goal: kept free and connected; default the corner ``(0, 0, 0)`` and the
        opposite corner.
      max_side: the largest box side, per axis or one for all; default a quarter of each
        axis (at least 2). Sides are drawn uniformly from ``[1, max_side]``.
      rule: the corner rule under which the goal must be reachable.
      margin: cells within this Chebyshev distance of start and goal stay free.
      max_tries: attempts (with derived seeds) before giving up.

    Returns:
      ``bool[X, Y, Z]``, True = blocked.
    """
    st = _Setup("random_boxes", shape, fill, seed, start, goal, rule, margin, max_tries)
    if max_side is None:
        side = _default_side(st.shape)
    else:
        ms = np.broadcast_to(np.asarray(max_side), (3,))
        if not np.issubdtype(ms.dtype, np.integer) or np.any(ms < 1):
            raise InputError(f"random_boxes: max_side must be positive integers, got {max_side!r}")
        side = tuple(int(v) for v in ms)

    def build(rng: np.random.Generator, canvas: _Canvas) -> None:
        canvas.fill_with(lambda: canvas.box(*_random_box(rng, st.shape, (1, 1, 1), side)), st.fn)

    return st.run(build)


def city(
    shape: Sequence[int],
    fill: float = 0.25,
    seed: int = 0,
    start=None,
    goal=None,
    *,
    pillar_share: float = 0.2,
    floating_share: float = 0.3,
    rule: str = "strict",
    margin: int = 1,
    max_tries: int = 20,
) -> np.ndarray:
    """A city: ground buildings, thin pillars and floating boxes until about ``fill``.

    Each placement is a pillar with probability ``pillar_share``, a floating box with
    probability ``floating_share``, else a building:

    * building: a box standing on ``z = 0``, footprint sides in ``[2, max(2, X/5)]``
      (resp. Y), height in ``[max(1, Z/4), Z]``;
    * pillar: a ``1×1`` or ``1×2`` column from ``z = 0``, height in ``[Z/2, Z]``;
    * floating box: sides in ``[2, max(2, n/5)]``, bottom at ``z >= 1``.

    Other arguments as in :func:`random_boxes`. Returns ``bool[X, Y, Z]``, True = blocked.
    """
    st = _Setup("city", shape, fill, seed, start, goal, rule, margin, max_tries)
    if not (
        0 <= pillar_share <= 1 and 0 <= floating_share <= 1 and pillar_share + floating_share <= 1
    ):
        raise InputError(
            f"city: pillar_share and floating_share must be in [0, 1] with sum <= 1, "
            f"got {pillar_share!r} and {floating_share!r}"
        )
    X, Y, Z = st.shape
    foot = (max(2, X // 5), max(2, Y // 5))

    def place(rng: np.random.Generator, canvas: _Canvas) -> None:
        r = rng.integers(0, 1000) / 1000.0  # integer draw: platform-exact
        if r < pillar_share:
            w = (1, int(rng.integers(1, 3)))
            if rng.integers(0, 2):
                w = w[::-1]
            h = int(rng.integers(max(1, Z // 2), Z + 1))
            lo, hi = _random_box(rng, st.shape, (*w, h), (*w, h), 0, 0)
        elif r < pillar_share + floating_share:
            lo, hi = _random_box(rng, st.shape, (2, 2, 2), (*foot, max(2, Z // 5)), 1)
        else:
            h_lo, h_hi = max(1, Z // 4), Z
            lo, hi = _random_box(rng, st.shape, (2, 2, h_lo), (*foot, h_hi), 0, 0)
        canvas.box(lo, hi)

    def build(rng: np.random.Generator, canvas: _Canvas) -> None:
        canvas.fill_with(lambda: place(rng, canvas), st.fn)

    return st.run(build)


def walls(
    shape: Sequence[int],
    fill: float = 0.25,
    seed: int = 0,
    start=None,
    goal=None,
    *,
    n_walls: int | None = None,
    holes: int = 3,
    hole_size: tuple[int, int] = (2, 3),
    axis: int | None = None,
    rule: str = "strict",
    margin: int = 1,
    max_tries: int = 20,
) -> np.ndarray:
    """A maze: parallel walls across the start→goal direction, each with a few holes.

    The walls are planes (one cell thick) perpendicular to ``axis`` (default: the axis along
    which start and goal are farthest apart, the first one on ties), evenly spaced strictly
    between the start and goal margins. Each wall gets ``holes`` square holes of side in
    ``hole_size``; a hole is placed away from the holes of the previous wall when possible,
    so paths must weave. If the walls block less than ``fill``, random floating boxes are
    added until about ``fill``; the walls alone may exceed it.

    Args:
      n_walls: the number of walls; default one per 4 cells of free span (at least 1).
      holes: the number of holes in each wall (>= 1).
      hole_size: the smallest and largest hole side.
      axis: 0, 1 or 2.

    Other arguments as in :func:`random_boxes`. Returns ``bool[X, Y, Z]``, True = blocked.
    """
    st = _Setup("walls", shape, fill, seed, start, goal, rule, margin, max_tries)
    ax = int(np.argmax(np.abs(st.goal - st.start))) if axis is None else axis
    if ax not in (0, 1, 2):
        raise InputError(f"walls: axis must be 0, 1 or 2, got {axis!r}")
    a0, a1 = sorted((int(st.start[ax]), int(st.goal[ax])))
    lo_pos, hi_pos = a0 + margin + 1, a1 - margin - 1  # walls go in [lo_pos, hi_pos]
    span = hi_pos - lo_pos + 1
    if span < 1:
        raise InputError(
            f"walls: start and goal are too close along axis {ax} for a wall between their margins"
        )
    nw = max(1, span // 4) if n_walls is None else n_walls
    if not isinstance(nw, int) or not 1 <= nw <= span:
        raise InputError(f"walls: n_walls must be an integer in [1, {span}], got {n_walls!r}")
    if not isinstance(holes, int) or holes < 1:
        raise InputError(f"walls: holes must be a positive integer, got {holes!r}")
    h_lo, h_hi = (int(v) for v in hole_size)
    plane = [n for i, n in enumerate(st.shape) if i != ax]  # the two in-plane sizes
    if not 1 <= h_lo <= h_hi:
        raise InputError(f"walls: hole_size must be (lo, hi) with 1 <= lo <= hi, got {hole_size!r}")
    positions = [lo_pos + (2 * k + 1) * span // (2 * nw) for k in range(nw)]
    side = _default_side(st.shape)
    spread = max(2, min(plane) // 3)  # wanted in-plane distance to the previous wall's holes

    def build(rng: np.random.Generator, canvas: _Canvas) -> None:
        wall_mask = np.zeros(st.shape, dtype=bool)
        previous: list[np.ndarray] = []
        for pos in positions:
            sheet = np.ones(plane, dtype=bool)  # bool[P, Q], True = wall
            placed: list[np.ndarray] = []
            for _ in range(holes):
                for _try in range(30):
                    s = int(rng.integers(h_lo, h_hi + 1))
                    c = np.array([int(rng.integers(0, max(1, n - s + 1))) for n in plane])
                    if all(np.abs(c - q).max() >= spread for q in previous):
                        break
                sheet[c[0] : c[0] + s, c[1] : c[1] + s] = False
                placed.append(c)
            previous = placed
            idx: list[slice | int] = [slice(None)] * 3
            idx[ax] = pos
            wall_mask[tuple(idx)] = sheet
        canvas.cells(wall_mask)
        canvas.fill_with(lambda: canvas.box(*_random_box(rng, st.shape, (1, 1, 1), side)), st.fn)

    return st.run(build)


def terrain(
    shape: Sequence[int],
    fill: float = 0.25,
    seed: int = 0,
    start=None,
    goal=None,
    *,
    bumps: int = 6,
    floating_share: float = 0.3,
    rule: str = "strict",
    margin: int = 1,
    max_tries: int = 20,
) -> np.ndarray:
    """A smooth terrain blocking everything below it, plus floating boxes, about ``fill``.

    The height field is a sum of ``bumps`` Gaussian hills (random centre, width in
    ``[X/10, X/4]``, amplitude in ``[0.3, 1]``), flattened into valleys around the start and
    goal columns, and scaled so that the ground holds about ``(1 - floating_share)·fill`` of
    the cells. Random floating boxes then bring the total to about ``fill``.

    Other arguments as in :func:`random_boxes`. Returns ``bool[X, Y, Z]``, True = blocked.
    """
    st = _Setup("terrain", shape, fill, seed, start, goal, rule, margin, max_tries)
    if not isinstance(bumps, int) or bumps < 1:
        raise InputError(f"terrain: bumps must be a positive integer, got {bumps!r}")
    if not 0 <= floating_share <= 1:
        raise InputError(f"terrain: floating_share must be in [0, 1], got {floating_share!r}")
    X, Y, Z = st.shape
    gx, gy = np.meshgrid(np.arange(X), np.arange(Y), indexing="ij")  # (X, Y) each
    r = max(1.0, min(X, Y) / 8)
    valley = np.ones((X, Y))
    for c in (st.start, st.goal):
        valley *= 1.0 - np.exp(-((gx - c[0]) ** 2 + (gy - c[1]) ** 2) / (2 * r * r))
    ground_target = int(round((1 - floating_share) * st.target))
    side = _default_side(st.shape)

    def ground_cells(height: np.ndarray, a: float) -> int:
        return int(np.clip(np.floor(a * height), 0, Z).sum())

    def build(rng: np.random.Generator, canvas: _Canvas) -> None:
        h = np.zeros((X, Y))  # float[X, Y]
        for _ in range(bumps):
            cx, cy = rng.random() * X, rng.random() * Y
            w = (0.1 + 0.15 * rng.random()) * X
            amp = 0.3 + 0.7 * rng.random()
            h += amp * np.exp(-((gx - cx) ** 2 + (gy - cy) ** 2) / (2 * w * w))
        h *= valley
        if ground_target > 0 and h.max() > 0:
            lo, hi = 0.0, Z / h.max()
            while ground_cells(h, hi) < ground_target and hi < 1e9:
                hi *= 2
            for _ in range(60):  # bisection on the scale of the height field
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if ground_cells(h, mid) < ground_target else (lo, mid)
            height = np.clip(np.floor(hi * h), 0, Z).astype(np.int64)  # int[X, Y]
            canvas.cells(np.arange(Z)[None, None, :] < height[:, :, None])
        canvas.fill_with(lambda: canvas.box(*_random_box(rng, st.shape, (1, 1, 1), side, 1)), st.fn)

    return st.run(build)


def shells(
    shape: Sequence[int],
    fill: float = 0.01,
    seed: int = 0,
    start=None,
    goal=None,
    *,
    max_side: Sequence[int] | int | None = None,
    open_faces: int = 2,
    doors: int = 1,
    rule: str = "strict",
    margin: int = 1,
    max_tries: int = 20,
) -> np.ndarray:
    """Thin-walled hollow boxes in open space, like the voxelised levels of the MovingAI
    voxel benchmark: its Warframe ``Simple`` level is one square tube, 5×32×5 cells with
    walls one cell thick and both ends open, in a 105×132×105 space that is otherwise free
    (0.035 % blocked). Walls one cell thick, open ends and doors are what makes such a level
    hard for a colony: a path along a wall, into a tube, or round its rim.

    Each shell is the surface of a box (sides drawn from ``[3, max_side]``), with
    ``open_faces`` of its six faces removed (their rims stay) and a square door (side 1-3)
    cut into each of ``doors`` of the other faces; shells are added until about ``fill`` of
    the cells are blocked.

    Args:
      fill: the target fraction of blocked cells, in ``[0, 0.9]``.
      max_side: the largest box side, per axis or one for all; default a third of each
        axis (at least 3).
      open_faces: faces of each shell left open, in ``[0, 6]``.
      doors: faces of each shell (of those not open) with a door, ``>= 0``.

    Other arguments as in :func:`random_boxes`. Returns ``bool[X, Y, Z]``, True = blocked.
    """
    st = _Setup("shells", shape, fill, seed, start, goal, rule, margin, max_tries)
    for name, v, hi in (("open_faces", open_faces, 6), ("doors", doors, 6)):
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= hi:
            raise InputError(f"shells: {name} must be an integer in [0, {hi}], got {v!r}")
    if max_side is None:
        side = np.maximum(3, np.array(st.shape) // 3)
    else:
        side = np.broadcast_to(np.asarray(max_side), (3,))
        if not np.issubdtype(side.dtype, np.integer) or np.any(side < 3):
            raise InputError(f"shells: max_side must be integers >= 3, got {max_side!r}")
    dims = np.array(st.shape)

    def shell(rng: np.random.Generator, canvas: _Canvas) -> None:
        size = np.array([int(rng.integers(3, s + 1)) for s in side])
        size = np.minimum(size, dims)
        lo = np.array([int(rng.integers(0, d - s + 1)) for d, s in zip(dims, size, strict=True)])
        box = np.zeros(tuple(size), dtype=bool)
        inner = tuple(slice(1, s - 1) for s in size)
        box[...] = True
        box[inner] = False  # the surface of the box
        faces = rng.permutation(6)
        for f in faces[:open_faces]:  # an open face: its inside goes, its rim stays
            ax, end = divmod(int(f), 2)
            sl = [slice(1, s - 1) for s in size]
            sl[ax] = slice(0, 1) if end == 0 else slice(size[ax] - 1, size[ax])
            box[tuple(sl)] = False
        for f in faces[open_faces : open_faces + doors]:
            ax, end = divmod(int(f), 2)
            sl = []
            for k, s in enumerate(size):
                if k == ax:
                    sl.append(slice(0, 1) if end == 0 else slice(s - 1, s))
                else:
                    d = int(rng.integers(1, 4))
                    a = int(rng.integers(0, max(1, s - d + 1)))
                    sl.append(slice(a, a + d))
            box[tuple(sl)] = False
        mask = np.zeros(st.shape, dtype=bool)
        mask[lo[0] : lo[0] + size[0], lo[1] : lo[1] + size[1], lo[2] : lo[2] + size[2]] = box
        canvas.cells(mask)
        canvas.budget -= 1

    def build(rng: np.random.Generator, canvas: _Canvas) -> None:
        canvas.fill_with(lambda: shell(rng, canvas), st.fn)

    return st.run(build)


#: The generators by name (the names stored in the built-in map files).
GENERATORS: dict[str, Callable[..., np.ndarray]] = {
    "random_boxes": random_boxes,
    "city": city,
    "walls": walls,
    "terrain": terrain,
    "shells": shells,
}
