"""Verification and metrics of polylines: the safety guarantee of :func:`~tgaco_jax.smooth.smooth`.

Everything here is NumPy in float64, in the continuous world of :mod:`tgaco_jax.smooth`: a
blocked cell is the *closed* unit cube ``[c − 0.5, c + 0.5]³`` around its integer centre
``c``, and every cell outside the map is blocked.

Verification (:func:`check_trajectory`): every segment of the returned polyline is tested
*exactly* against the closed cubes of the cells it can reach (slab method), and the polyline
is also sampled densely (spacing ≤ 0.02 cell) with an exact point-in-closed-cube test; it
knows nothing of how the curve was made. :func:`hull_in_corridor` checks the construction
itself: every span's control points in its corridor box.

Metrics of a polyline (:func:`trajectory_metrics`):

* ``length``: ``Σ |p_{i+1} − p_i|``;
* ``total_turning_deg``: ``Σ θ_i`` over the interior vertices, ``θ_i`` the angle between
  the adjacent segments, computed as ``atan2(|a × b|, a · b)`` (exact 0 for parallel
  integer steps, never an ill-conditioned ``acos``);
* ``max_curvature``: ``max_i θ_i / ((|s_{i−1}| + |s_i|)/2)``, θ in radians, per cell — the
  turning angle per unit length at a vertex. A grid path turning 90° at a cell has 1.571.

The grid path itself is checked by :func:`validate_grid_path` (the one place that calls
:func:`tgaco_jax.metrics.check_path`).
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..metrics import check_path
from ..world import as_occupancy

__all__ = [
    "OFFSETS8",
    "trajectory_metrics",
    "check_trajectory",
    "validate_grid_path",
    "hull_in_corridor",
    "span_index",
]

# The 8 offsets {0, 1}³: a point is within 0.5 (per axis) of at most 2 cells per axis.
OFFSETS8: np.ndarray = np.array(list(itertools.product((0, 1), repeat=3)), np.int64)  # (8, 3)
# The 27 offsets {0, 1, 2}³: a segment piece of extent ≤ 1 reaches ≤ 3 cells per axis.
_OFFSETS27: np.ndarray = np.array(list(itertools.product((0, 1, 2), repeat=3)), np.int64)  # (27, 3)

# ----------------------------------------------------------------------------------------
# Polyline metrics (NumPy, float64)
# ----------------------------------------------------------------------------------------


def _dedupe(points: np.ndarray) -> np.ndarray:
    """Drop consecutive duplicate points (zero-length segments have no direction)."""
    if len(points) < 2:
        return points
    keep = np.ones(len(points), bool)
    keep[1:] = np.any(points[1:] != points[:-1], axis=1)
    return points[keep]


def _turn_angles_rad(points: np.ndarray) -> np.ndarray:
    """Turning angle at every interior vertex, ``atan2(|a × b|, a · b)``, ``float[M-2]``."""
    s = np.diff(points, axis=0)  # (M-1, 3)
    if len(s) < 2:
        return np.zeros(0)
    a, b = s[:-1], s[1:]
    cross = np.linalg.norm(np.cross(a, b), axis=1)
    dot = np.einsum("ij,ij->i", a, b)
    return np.arctan2(cross, dot)


def trajectory_metrics(trajectory: ArrayLike) -> dict[str, float]:
    """``length``, ``max_curvature`` (1/cell) and ``total_turning_deg`` of a polyline.

    See the module docstring for the definitions. Works for a grid path too (its cells are
    the vertices).
    """
    p = _dedupe(np.asarray(trajectory, dtype=np.float64).reshape(-1, 3))
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)  # (M-1,)
    theta = _turn_angles_rad(p)  # (M-2,)
    if len(theta):
        kappa = theta / (0.5 * (seg[:-1] + seg[1:]))
        max_kappa = float(kappa.max())
    else:
        max_kappa = 0.0
    return {
        "length": float(seg.sum()),
        "max_curvature": max_kappa,
        "total_turning_deg": float(np.degrees(theta).sum()),
    }


# ----------------------------------------------------------------------------------------
# Verification (NumPy, float64): the safety guarantee
# ----------------------------------------------------------------------------------------


def _blocked_lookup(occ: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``occ`` at integer ``cells`` (``int[..., 3]``), with every cell outside the map blocked."""
    shape = np.array(occ.shape)
    inside = np.all((cells >= 0) & (cells < shape), axis=-1)
    c = np.clip(cells, 0, shape - 1)
    return np.where(inside, occ[c[..., 0], c[..., 1], c[..., 2]], True)


def _split_long_segments(
    p: np.ndarray, max_len: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut every segment into pieces of length ≤ ``max_len``.

    Returns the piece starts and ends (``float[P, 3]``) and each piece's segment (``int[P]``).
    """
    a, b = p[:-1], p[1:]
    n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / max_len).astype(np.int64))
    seg = np.repeat(np.arange(len(a)), n)
    first = np.repeat(np.cumsum(n) - n, n)
    k = np.arange(int(n.sum())) - first
    t0 = (k / n[seg])[:, None]
    t1 = ((k + 1) / n[seg])[:, None]
    d = b[seg] - a[seg]
    starts = a[seg] + t0 * d
    ends = np.where(t1 == 1.0, b[seg], a[seg] + t1 * d)
    return starts, ends, seg


def _exact_segment_hits(occ: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Index of every segment of ``p`` that meets a closed blocked cube (slab method).

    Candidate cubes are gathered along pieces of length ≤ 1 (each reaches ≤ 3 cells per
    axis); each candidate is then intersected with the whole original segment.
    """
    starts, ends, seg_of_piece = _split_long_segments(p, 1.0)
    lo_pt = np.minimum(starts, ends)
    hi_pt = np.maximum(starts, ends)
    base = np.ceil(lo_pt - 0.5).astype(np.int64)  # (P, 3) first cell whose cube may touch
    top = np.floor(hi_pt + 0.5).astype(np.int64)  # (P, 3) last one
    cells = base[:, None, :] + _OFFSETS27[None]  # (P, 27, 3)
    cand = np.all(cells <= top[:, None, :], axis=-1) & _blocked_lookup(occ, cells)  # (P, 27)
    if not cand.any():
        return np.zeros(0, np.int64)
    pi, ci = np.nonzero(cand)
    c = cells[pi, ci].astype(np.float64)  # (H, 3) candidate cubes
    seg = seg_of_piece[pi]
    s = p[seg]  # (H, 3) test the original segment itself, not its float pieces
    d = p[seg + 1] - s
    box_lo, box_hi = c - 0.5, c + 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (box_lo - s) / d
        t2 = (box_hi - s) / d
    flat = d == 0
    inside_slab = (s >= box_lo) & (s <= box_hi)
    tmin = np.where(flat, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    tmax = np.where(flat, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    enter = np.maximum(tmin.max(axis=1), 0.0)
    leave = np.minimum(tmax.min(axis=1), 1.0)
    hit = enter <= leave  # closed cubes: touching counts
    return np.unique(seg[hit])


def _dense_sample_hits(occ: np.ndarray, p: np.ndarray, spacing: float) -> np.ndarray:
    """Index of every segment of ``p`` with a dense sample in a closed blocked cube."""
    starts, ends, seg_of_piece = _split_long_segments(p, spacing)
    pts = np.concatenate([starts, ends[-1:]])  # (S, 3)
    seg_of_pt = np.concatenate([seg_of_piece, seg_of_piece[-1:]])
    base = np.ceil(pts - 0.5).astype(np.int64)  # (S, 3) cells with |p - c| ≤ 0.5 per axis
    top = np.floor(pts + 0.5).astype(np.int64)
    cells = base[:, None, :] + OFFSETS8[None]  # (S, 8, 3)
    hit = np.all(cells <= top[:, None, :], axis=-1) & _blocked_lookup(occ, cells)  # (S, 8)
    return np.unique(seg_of_pt[hit.any(axis=1)])


def _fmt(point: np.ndarray) -> str:
    """``(x, y, z)`` with at most 3 decimals, for messages."""
    return "(" + ", ".join(f"{float(v):.3f}".rstrip("0").rstrip(".") for v in point) + ")"


def check_trajectory(
    trajectory: ArrayLike, occupancy: ArrayLike, *, spacing: float = 0.02
) -> str | None:
    """Verify that a polyline misses every closed blocked cube. ``None`` if clear, else why.

    A blocked cell ``c`` is the closed cube ``[c − 0.5, c + 0.5]³``; cells outside the map
    are blocked. Two tests, both must pass: an exact segment-vs-box (slab) test of every
    segment against the cubes it can reach, and dense sampling at ``spacing`` (≤ 0.02 cell
    by default) with an exact point-in-closed-cube test.
    """
    occ = as_occupancy(occupancy)
    p = np.asarray(trajectory, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 1:
        raise InputError(f"a trajectory must be an array of shape (M, 3), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        return "trajectory has non-finite coordinates"
    if len(p) == 1:
        p = np.concatenate([p, p])
    if not 0 < spacing <= 0.5:
        raise InputError(f"spacing must be in (0, 0.5], got {spacing}")
    exact = _exact_segment_hits(occ, p)
    if len(exact):
        i = int(exact[0])
        return (
            f"segment {i} from {_fmt(p[i])} to {_fmt(p[i + 1])} meets a blocked cube (exact test)"
        )
    dense = _dense_sample_hits(occ, p, spacing)
    if len(dense):
        i = int(dense[0])
        return (
            f"segment {i} from {_fmt(p[i])} to {_fmt(p[i + 1])} "
            f"has a sample in a blocked cube (sampling at {spacing})"
        )
    return None


# ----------------------------------------------------------------------------------------
# The grid path's check and the corridor's
# ----------------------------------------------------------------------------------------


def validate_grid_path(path: ArrayLike, occ: np.ndarray, rule: str) -> np.ndarray:
    """The grid path as ``int64[K, 3]``, or a one-line ``ValueError`` naming the problem."""
    try:
        p = np.asarray(path)
    except (ValueError, TypeError):  # ragged lists
        raise InputError("invalid path: expected an array of shape (K, 3) of cells") from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise InputError(f"invalid path: expected an array of shape (K, 3), got shape {p.shape}")
    if p.dtype == np.bool_ or not (
        np.issubdtype(p.dtype, np.integer) or np.issubdtype(p.dtype, np.floating)
    ):
        raise InputError(f"invalid path: expected integer cell coordinates, got dtype {p.dtype}")
    if np.issubdtype(p.dtype, np.floating):
        bad = ~np.isfinite(p) | (p != np.round(p))
        if bad.any():
            i = int(np.argwhere(bad)[0, 0])
            raise InputError(
                f"invalid path: expected integer cell coordinates, row {i} is {p[i].tolist()}"
            )
    if p.shape[0] < 2:
        raise InputError(f"invalid path: needs at least 2 cells (start and goal), got {p.shape[0]}")
    why = check_path(p.astype(np.int64), occ, rule=rule)
    if why is not None:
        raise InputError(f"invalid path: {why}")
    return p.astype(np.int64)


def span_index(n_spans: int) -> np.ndarray:
    """``int[S, 4]``: the control points of each span of a uniform cubic B-spline."""
    return np.arange(n_spans)[:, None] + np.arange(4)


def hull_in_corridor(ctrl: np.ndarray, n: int, spans_box: np.ndarray, lo, hi, tol=1e-5):
    """The first span whose four control points leave its box (``None``: every span's are
    in it, so by the convex-hull property the whole curve is inside the corridor)."""
    q = np.asarray(ctrl[:n])[span_index(len(spans_box))]  # (S, 4, 3)
    box = np.asarray(spans_box)
    out = np.any(q < lo[box, None] - tol, axis=(1, 2)) | np.any(
        q > hi[box, None] + tol, axis=(1, 2)
    )
    return int(np.argmax(out)) if out.any() else None
