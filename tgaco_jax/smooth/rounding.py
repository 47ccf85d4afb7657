"""Corner rounding: the grid path's straight runs joined by planar quintic Bézier arcs (NumPy).

At a corner ``V`` between the unit directions ``a`` (in) and ``b`` (out), the arc runs from
``A = V − t·a`` to ``B = V + t·b`` with control points ``A, V − ⅔t·a, V − ⅓t·a, V + ⅓t·b,
V + ⅔t·b, B``: three on each line, so the arc leaves and joins the straight runs with the
same tangent and zero curvature (G2), lies in the plane of ``a`` and ``b`` inside the
triangle ``A V B`` (convex hull), and, its control polygon being convex, turns monotonically
by exactly the corner's angle: the curve turns as much as the grid path in total, never
more. ``t`` starts at half of each neighbouring run (all of the first and the last) and is
halved until the arc's chords pass :func:`~.verify.check_trajectory`; below ``t = 0.5`` the
triangle lies in the open cube of the corner's own free cell, so the halving always ends.
"""

from __future__ import annotations

from math import comb

import numpy as np

from .corridor import straight_runs
from .verify import check_trajectory

__all__ = ["round_corners"]

#: Points of an arc (its ends included).
ARC_POINTS = 25
_u = np.linspace(0.0, 1.0, ARC_POINTS)
#: The quintic Bernstein basis at the arc's points: ``(ARC_POINTS, 6)``.
_BERNSTEIN = np.stack([comb(5, i) * _u**i * (1 - _u) ** (5 - i) for i in range(6)], axis=1)


def _arc(v: np.ndarray, a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    ctrl = np.stack(
        [v - t * a, v - 2 * t / 3 * a, v - t / 3 * a, v + t / 3 * b, v + 2 * t / 3 * b, v + t * b]
    )
    return _BERNSTEIN @ ctrl


def round_corners(
    grid: np.ndarray, occ: np.ndarray, *, check_spacing: float = 0.02
) -> tuple[np.ndarray, list[float]]:
    """The grid path ``int[K, 3]`` with every corner rounded: ``(float64[M, 3], t of each
    corner)``."""
    v = grid[straight_runs(grid)].astype(np.float64)
    seg = np.diff(v, axis=0)
    length = np.linalg.norm(seg, axis=1)
    u = seg / length[:, None]
    share = np.full(len(length), 0.5)
    share[0] = share[-1] = 0.999  # an end run belongs to its one corner
    if len(length) == 2:
        share[:] = 0.999
    out, ts = [v[:1]], []
    for j in range(1, len(v) - 1):
        t = min(share[j - 1] * length[j - 1], share[j] * length[j])
        arc = _arc(v[j], u[j - 1], u[j], t)
        while t > 0.5 and check_trajectory(arc, occ, spacing=check_spacing) is not None:
            t = max(0.5 * t, 0.49)
            arc = _arc(v[j], u[j - 1], u[j], t)
        ts.append(t)
        out.append(arc)
    out.append(v[-1:])
    return np.concatenate(out, axis=0), ts
