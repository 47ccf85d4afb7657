"""Flyable trajectories: smooth a grid path into a continuous polyline, then verify it.

A grid path (``int[K, 3]``, DESIGN §2) turns in 35–90° steps at cells. :func:`smooth`
optimises a continuous polyline initialised from it with optax (L-BFGS by default, Adam as
an option) and returns it only if it is **verified collision-free** and turns no more than
the grid path; otherwise it returns the grid path itself.

The continuous world (the continuous form of the ``strict`` corner rule): a blocked cell is
the *closed* unit cube ``[c − 0.5, c + 0.5]³`` around its integer centre ``c``; every cell
outside the map is blocked. A trajectory collides when any of its points lies in such a
cube. Under the ``strict`` rule every grid path is clear (each step stays in the free
2×2×2 box of its two cells, at least 0.5 from every other cube); under ``sides`` and
``none`` a diagonal step may graze a blocked cube.

The optimisation (one jitted ``lax.scan``, compiled once per method, path-length bucket,
map shape and iteration count). The grid path is resampled to ``N = (K − 1)·n + 1`` points
``p_0 … p_{N−1}`` (``n = samples_per_step`` points per step, mean spacing ``h``); ``p_0``
and ``p_{N−1}`` are fixed at start and goal, the others minimise, with the segments
``s_i = p_{i+1} − p_i`` and ``θ_i`` the turning angle between ``s_{i−1}`` and ``s_i``,

    L(p) = w_length    · Σ_i |s_i|                                            (length)
         + w_curvature · Σ_i 2(1 − cos θ_i) / ((|s_{i−1}| + |s_i|)/2)          (bending)
         + w_spacing   · Σ_i (|s_i| − |s_{i−1}|)² / h                        (even spacing)
         + w_clearance · Σ_s Σ_{b blocked, near s} max(0, margin − sd_b(s))²   (clearance)

The bending term is the discrete ``∫ κ² ds`` (``2(1 − cos θ) ≈ θ²``, smooth at θ = 0);
dividing by the actual segment lengths makes a cusp (points bunched at a sharp turn)
expensive, unlike ``|Δ²p|²``. ``s`` runs over the points and the segment midpoints, ``b``
over the blocked cells ``floor(s) + {0, 1}³`` (the only ones that can be nearer than
``margin ≤ 0.5``) and ``sd_b`` is the exact signed distance from ``s`` to the cube of ``b``
(negative inside, so the gradient pushes out of a cube too). The points are padded to a
bucket of 64, 96, 128, 192, 256, 384, ... points (masked), so paths of similar length share
one compilation; every weight, the margin and Adam's step size are data, so changing them
never recompiles.

Verification (:func:`check_trajectory`): every segment of the returned polyline is tested
*exactly* against the closed cubes of the cells it can reach (slab method), and the polyline
is also sampled densely (spacing ≤ 0.02 cell) with an exact point-in-closed-cube test. The
optimiser keeps 4 checkpoints; the latest one that is collision-free and does not increase
the total turning is returned (after a Ramer–Douglas–Peucker pass with a tiny tolerance that
removes float32 noise from straight stretches), else the grid path (``smoothed=False``).

Metrics of a polyline (:func:`trajectory_metrics`):

* ``length``: ``Σ |p_{i+1} − p_i|``;
* ``total_turning_deg``: ``Σ θ_i`` over the interior vertices, ``θ_i`` the angle between
  the adjacent segments, computed as ``atan2(|a × b|, a · b)`` (exact 0 for parallel
  integer steps, never an ill-conditioned ``acos``);
* ``max_curvature``: ``max_i θ_i / ((|s_{i−1}| + |s_i|)/2)``, θ in radians, per cell — the
  turning angle per unit length at a vertex. A grid path turning 90° at a cell has 1.571.
"""

from __future__ import annotations

import itertools
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax

from .metrics import check_path
from .world import as_occupancy, check_rule

__all__ = [
    "SmoothResult",
    "smooth",
    "check_trajectory",
    "trajectory_metrics",
    "write_trajectory_csv",
]

# The 8 offsets {0, 1}³: a point is within 0.5 (per axis) of at most 2 cells per axis.
_OFFSETS8: np.ndarray = np.array(list(itertools.product((0, 1), repeat=3)), np.int64)  # (8, 3)
# The 27 offsets {0, 1, 2}³: a segment piece of extent ≤ 1 reaches ≤ 3 cells per axis.
_OFFSETS27: np.ndarray = np.array(list(itertools.product((0, 1, 2), repeat=3)), np.int64)  # (27, 3)

_N_CHECKPOINTS = 4
_MIN_BUCKET = 64


@dataclass
class SmoothResult:
    """What :func:`smooth` returns.

    Attributes:
      trajectory: ``float[M, 3]`` the polyline to fly, from start to goal (the grid path as
        floats when smoothing was not used).
      grid_path: ``int[K, 3]`` the input grid path.
      smoothed: whether ``trajectory`` is the optimised polyline (``False``: the grid path).
      collision_free: whether ``trajectory`` passed :func:`check_trajectory`.
      message: what happened, in one line (why smoothing fell back, whether the grid path
        itself collides under the continuous model).
      before: metrics of the grid path (``length``, ``max_curvature``, ``total_turning_deg``).
      after: the same metrics of ``trajectory``.
      runtime_s: wall time of the call without compilation, seconds.
      compile_s: tracing + XLA compilation time, seconds (0 when the program was cached).
      iterations: the optimiser iterations behind ``trajectory`` (0 for the grid path).
      extras: ``n_points`` (optimised points), ``bucket`` (padded size), ``final_loss``,
        ``rejected_checkpoints`` (why later checkpoints were not used).
    """

    trajectory: np.ndarray  # float64[M, 3]
    grid_path: np.ndarray  # int64[K, 3]
    smoothed: bool
    collision_free: bool
    message: str
    before: dict[str, float]
    after: dict[str, float]
    runtime_s: float = 0.0
    compile_s: float = 0.0
    iterations: int = 0
    extras: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (trajectory as a list of ``[x, y, z]`` floats)."""
        return {
            "trajectory": [[float(v) for v in row] for row in np.asarray(self.trajectory)],
            "grid_path": [[int(v) for v in row] for row in np.asarray(self.grid_path)],
            "smoothed": bool(self.smoothed),
            "collision_free": bool(self.collision_free),
            "message": self.message,
            "before": {k: float(v) for k, v in self.before.items()},
            "after": {k: float(v) for k, v in self.after.items()},
            "runtime_s": float(self.runtime_s),
            "compile_s": float(self.compile_s),
            "iterations": int(self.iterations),
            "extras": {
                k: (v if isinstance(v, str | int | list) else float(v))
                for k, v in self.extras.items()
            },
        }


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


def trajectory_metrics(trajectory) -> dict[str, float]:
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
    cells = base[:, None, :] + _OFFSETS8[None]  # (S, 8, 3)
    hit = np.all(cells <= top[:, None, :], axis=-1) & _blocked_lookup(occ, cells)  # (S, 8)
    return np.unique(seg_of_pt[hit.any(axis=1)])


def _fmt(point: np.ndarray) -> str:
    """``(x, y, z)`` with at most 3 decimals, for messages."""
    return "(" + ", ".join(f"{float(v):.3f}".rstrip("0").rstrip(".") for v in point) + ")"


def check_trajectory(trajectory, occupancy, *, spacing: float = 0.02) -> str | None:
    """Verify that a polyline misses every closed blocked cube. ``None`` if clear, else why.

    A blocked cell ``c`` is the closed cube ``[c − 0.5, c + 0.5]³``; cells outside the map
    are blocked. Two tests, both must pass: an exact segment-vs-box (slab) test of every
    segment against the cubes it can reach, and dense sampling at ``spacing`` (≤ 0.02 cell
    by default) with an exact point-in-closed-cube test.
    """
    occ = as_occupancy(occupancy)
    p = np.asarray(trajectory, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 1:
        raise ValueError(f"a trajectory must be an array of shape (M, 3), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        return "trajectory has non-finite coordinates"
    if len(p) == 1:
        p = np.concatenate([p, p])
    if not 0 < spacing <= 0.5:
        raise ValueError(f"spacing must be in (0, 0.5], got {spacing}")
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
# Post-processing
# ----------------------------------------------------------------------------------------


def _simplify(points: np.ndarray, tol: float) -> np.ndarray:
    """Ramer–Douglas–Peucker: drop vertices within ``tol`` of the chord (removes float noise).

    Dropping vertices of a polyline never increases its total turning (the new segment's
    direction lies on the arc between the old ones), and the result is verified afterwards.
    """
    p = _dedupe(points)
    n = len(p)
    if n <= 2 or tol <= 0:
        return p
    keep = np.zeros(n, bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        ab = b - a
        q = p[i + 1 : j] - a
        denom = float(ab @ ab)
        t = np.clip(q @ ab / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(q))
        dist = np.linalg.norm(q - t[:, None] * ab, axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return p[keep]


# ----------------------------------------------------------------------------------------
# The optimiser (JAX)
# ----------------------------------------------------------------------------------------


def _bucket(n: int) -> int:
    """Padded point count: the next of 64, 96, 128, 192, 256, 384, ... (≤ 1/3 padding)."""
    b = _MIN_BUCKET
    while b < n:
        b = b * 3 // 2 if b & (b - 1) == 0 else b * 4 // 3
    return b


def _safe_norm(v: jax.Array) -> jax.Array:
    """``|v|`` over the last axis with a zero (not NaN) gradient at ``v = 0``."""
    n2 = jnp.sum(v * v, axis=-1)
    pos = n2 > 0
    return jnp.where(pos, jnp.sqrt(jnp.where(pos, n2, 1.0)), 0.0)


def _clearance_penalty(
    s: jax.Array,  # f32[3, S] sample points, axis-major
    occ_pad: jax.Array,  # bool[X+2, Y+2, Z+2] occupancy with a blocked border
    margin: jax.Array,  # f32[] in [0, 0.5]
) -> jax.Array:
    """``Σ_b max(0, margin − sd_b(s))²`` over the blocked cells ``b`` near each sample, ``f32[S]``.

    ``sd_b`` is the exact signed distance to the closed cube ``[b − 0.5, b + 0.5]³``
    (negative inside). With ``margin ≤ 0.5`` only the 8 cells ``floor(s) + {0, 1}³`` can be
    closer than ``margin``. Inside a cube the gradient follows the axis of the nearest face
    (a one-hot, held constant), which is the exact gradient of the signed distance there and
    half the cost of differentiating a ``max``.
    """
    r = jnp.floor(jax.lax.stop_gradient(s)).astype(jnp.int32)  # (3, S)
    cells = r[:, :, None] + jnp.asarray(_OFFSETS8.T, jnp.int32)[:, None, :]  # (3, S, 8)
    hi = jnp.array(occ_pad.shape, jnp.int32)[:, None, None] - 1
    idx = jnp.clip(cells + 1, 0, hi)  # outside the padded box: clipped onto the blocked border
    blocked = occ_pad[idx[0], idx[1], idx[2]]  # (S, 8)
    q = jnp.abs(s[:, :, None] - cells.astype(s.dtype)) - 0.5  # (3, S, 8)
    qp = jnp.maximum(q, 0.0)
    n2 = jnp.sum(qp * qp, axis=0)  # (S, 8)
    pos = n2 > 0
    outside = jnp.where(pos, jnp.sqrt(jnp.where(pos, n2, 1.0)), 0.0)
    qs = jax.lax.stop_gradient(q)
    face = (qs == jnp.max(qs, axis=0, keepdims=True)).astype(s.dtype)  # (3, S, 8) one-hot
    inside = jnp.minimum(jnp.sum(face * q, axis=0) / jnp.sum(face, axis=0), 0.0)
    sd = outside + inside  # (S, 8)
    pen = jnp.where(blocked, jnp.square(jnp.maximum(margin - sd, 0.0)), 0.0)
    return jnp.sum(pen, axis=-1)


def _loss(
    p: jax.Array,  # f32[B, 3] points (padded)
    seg_mask: jax.Array,  # f32[B-1] 1 for the real segments
    vert_mask: jax.Array,  # f32[B] 1 for the real points
    inner_mask: jax.Array,  # f32[B] 1 for the real interior points
    occ_pad: jax.Array,  # bool[X+2, Y+2, Z+2]
    w: jax.Array,  # f32[6] (w_length, w_curvature, w_spacing, w_clearance, margin, h)
) -> jax.Array:
    """The objective ``L(p)`` of the module docstring."""
    w_len, w_curv, w_space, w_clear, margin, h = w[0], w[1], w[2], w[3], w[4], w[5]
    seg = p[1:] - p[:-1]  # (B-1, 3)
    ln = _safe_norm(seg)  # (B-1,)
    length = jnp.sum(ln * seg_mask)
    inner = inner_mask[1:-1]  # (B-2,) vertices 1..B-2 that have two real segments
    la, lb = ln[:-1], ln[1:]  # (B-2,) the segments before and after each vertex
    cos = jnp.sum(seg[:-1] * seg[1:], axis=-1) / (la * lb + 1e-12)
    bend = jnp.sum(inner * 2.0 * (1.0 - cos) / (0.5 * (la + lb) + 1e-6))
    spacing = jnp.sum(inner * jnp.square(lb - la)) / h
    mids = 0.5 * (p[1:] + p[:-1])  # (B-1, 3)
    samples = jnp.concatenate([p, mids]).T  # (3, 2B-1)
    clear = jnp.sum(
        _clearance_penalty(samples, occ_pad, margin) * jnp.concatenate([vert_mask, seg_mask])
    )
    return w_len * length + w_curv * bend + w_space * spacing + w_clear * clear


METHODS: tuple[str, ...] = ("lbfgs", "adam")


def _optimise(
    method: str,  # static: "lbfgs" or "adam"
    p0: jax.Array,  # f32[B, 3] initial points (padded)
    seg_mask: jax.Array,  # f32[B-1]
    vert_mask: jax.Array,  # f32[B]
    inner_mask: jax.Array,  # f32[B]
    occ_pad: jax.Array,  # bool[X+2, Y+2, Z+2]
    w: jax.Array,  # f32[6]
    lr: jax.Array,  # f32[] Adam's peak step size (cells); unused by L-BFGS
    eps: jax.Array,  # f32[] Adam's ε (a noise floor); unused by L-BFGS
    slots: jax.Array,  # int32[iterations] checkpoint slot of each iteration, -1 for none
) -> tuple[jax.Array, jax.Array]:
    """Minimise ``L`` over the interior points as one ``lax.scan``; returns checkpoints and losses.

    The optimised variable is an offset ``q`` (``f32[B, 3]``) with ``p = p0 + q·inner_mask``,
    so start, goal and padding are exactly fixed. ``method="lbfgs"``: ``optax.lbfgs`` with
    its zoom line search (never takes a step that raises ``L``). ``method="adam"``:
    ``optax.adam`` with a cosine-decayed step size.
    """
    iterations = slots.shape[0]
    move = inner_mask[:, None]  # (B, 1) start, goal and padding stay fixed

    def loss_of(q):
        return _loss(p0 + q * move, seg_mask, vert_mask, inner_mask, occ_pad, w)

    if method == "lbfgs":
        opt = optax.lbfgs()
        value_and_grad = optax.value_and_grad_from_state(loss_of)
    else:
        schedule = optax.cosine_decay_schedule(init_value=lr, decay_steps=iterations, alpha=0.01)
        opt = optax.adam(learning_rate=schedule, eps=eps)
        plain = jax.value_and_grad(loss_of)

        def value_and_grad(q, state):
            del state
            return plain(q)

    def step(carry, slot):
        q, state, snaps = carry
        value, g = value_and_grad(q, state=state)
        if method == "lbfgs":
            updates, state = opt.update(g, state, q, value=value, grad=g, value_fn=loss_of)
        else:
            updates, state = opt.update(g, state, q)
        q = optax.apply_updates(q, updates)
        snaps = jnp.where(slot >= 0, snaps.at[slot].set(p0 + q * move), snaps)
        return (q, state, snaps), value

    q0 = jnp.zeros_like(p0)
    snaps0 = jnp.broadcast_to(p0, (_N_CHECKPOINTS,) + p0.shape)
    (_, _, snaps), losses = jax.lax.scan(step, (q0, opt.init(q0), snaps0), slots)
    return snaps, losses  # f32[C, B, 3], f32[iterations]


_COMPILED: dict[tuple, Any] = {}


def _compiled_optimiser(method: str, args: tuple) -> tuple[Any, float]:
    """The compiled program for ``method`` and these argument shapes, and its compile seconds."""
    key = (method,) + tuple((a.shape, str(a.dtype)) for a in args)
    if key in _COMPILED:
        return _COMPILED[key], 0.0
    t0 = time.perf_counter()
    compiled = jax.jit(_optimise, static_argnums=0).lower(method, *args).compile()
    dt = time.perf_counter() - t0
    _COMPILED[key] = compiled
    return compiled, dt


def _checkpoint_slots(iterations: int) -> tuple[np.ndarray, list[int]]:
    """Slot of every iteration (``int32[iterations]``, -1 for none) and the iteration of each slot."""
    ends = [max(1, round(iterations * (c + 1) / _N_CHECKPOINTS)) for c in range(_N_CHECKPOINTS)]
    slots = -np.ones(iterations, np.int32)
    for c, e in enumerate(ends):
        slots[e - 1] = c  # a later slot overwrites an earlier one on a tie (tiny iterations)
    return slots, ends


def _resample(path: np.ndarray, n: int) -> np.ndarray:
    """``n`` equal pieces per grid step: ``float64[(K-1)·n + 1, 3]``."""
    t = (np.arange(n) / n)[None, :, None]  # (1, n, 1)
    a = path[:-1, None, :].astype(np.float64)
    d = np.diff(path, axis=0)[:, None, :].astype(np.float64)
    pts = (a + t * d).reshape(-1, 3)
    return np.concatenate([pts, path[-1:].astype(np.float64)])


# ----------------------------------------------------------------------------------------
# Public entry point
# ----------------------------------------------------------------------------------------


def _validate_path(path, occ: np.ndarray, rule: str) -> np.ndarray:
    """The grid path as ``int64[K, 3]``, or a one-line ``ValueError`` naming the problem."""
    p = np.asarray(path)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"invalid path: expected an array of shape (K, 3), got shape {p.shape}")
    if p.dtype == np.bool_ or not (
        np.issubdtype(p.dtype, np.integer) or np.issubdtype(p.dtype, np.floating)
    ):
        raise ValueError(f"invalid path: expected integer cell coordinates, got dtype {p.dtype}")
    if np.issubdtype(p.dtype, np.floating):
        bad = ~np.isfinite(p) | (p != np.round(p))
        if bad.any():
            i = int(np.argwhere(bad)[0, 0])
            raise ValueError(
                f"invalid path: expected integer cell coordinates, row {i} is {p[i].tolist()}"
            )
    if p.shape[0] < 2:
        raise ValueError(f"invalid path: needs at least 2 cells (start and goal), got {p.shape[0]}")
    why = check_path(p.astype(np.int64), occ, rule=rule)
    if why is not None:
        raise ValueError(f"invalid path: {why}")
    return p.astype(np.int64)


def smooth(
    path,
    occupancy,
    *,
    rule: str = "strict",
    method: str = "lbfgs",
    iterations: int = 200,
    samples_per_step: int = 2,
    learning_rate: float = 0.05,
    w_length: float = 1.0,
    w_curvature: float = 1.0,
    w_spacing: float = 1.0,
    w_clearance: float = 20.0,
    margin: float = 0.45,
    adam_eps: float = 1e-3,
    simplify_tol: float = 1e-4,
    check_spacing: float = 0.02,
) -> SmoothResult:
    """Smooth a grid path into a verified collision-free polyline.

    Args:
      path: ``int[K, 3]`` the grid path (K ≥ 2, each step one of the 26 moves, every cell
        inside the map and free, no corner cut under ``rule``).
      occupancy: ``bool[X, Y, Z]``, True = blocked.
      rule: the corner rule the path was planned under (``strict``, ``sides``, ``none``).
      method: ``"lbfgs"`` (``optax.lbfgs`` with its zoom line search; default, converges in
        far fewer iterations) or ``"adam"`` (``optax.adam``, cosine-decayed step size).
      iterations: optimiser iterations (static: a new value compiles once more).
      samples_per_step: points per grid step in the initial polyline (static).
      learning_rate: Adam's peak step size in cells, decayed to 1% of it (L-BFGS: unused).
      w_length: weight of the length term ``Σ |p_{i+1} − p_i|``.
      w_curvature: weight of the bending term ``Σ 2(1 − cos θ_i) / mean(|s_{i−1}|, |s_i|)``
        (≈ ``∫ κ² ds``; units cell²).
      w_spacing: weight of the even-spacing term ``Σ (|s_i| − |s_{i−1}|)² / h``.
      w_clearance: weight of the clearance penalty ``Σ max(0, margin − sd)²``.
      margin: the wanted distance (cells) from every blocked cube, in ``[0, 0.5]``. A
        ``strict`` grid path keeps at least 0.5 everywhere, so straight stretches feel no
        push; for more clearance, plan on an inflated map.
      adam_eps: Adam's ε, a noise floor that keeps float32 round-off from jittering
        straight stretches (L-BFGS: unused).
      simplify_tol: Ramer–Douglas–Peucker tolerance (cells) applied to the result.
      check_spacing: dense-sampling spacing of the verification (cells, ≤ 0.5).

    Returns:
      A :class:`SmoothResult`. Its trajectory is always the optimised polyline or the grid
      path; the optimised one is returned only if it is collision-free and its total
      turning is not larger than the grid path's.

    Raises:
      ValueError: a bad path (one line naming the problem) or a bad argument.
    """
    t_start = time.perf_counter()
    occ = as_occupancy(occupancy)
    check_rule(rule)
    grid = _validate_path(path, occ, rule)
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; allowed: {', '.join(METHODS)}")
    if int(iterations) < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    if int(samples_per_step) < 1:
        raise ValueError(f"samples_per_step must be >= 1, got {samples_per_step}")
    if not 0.0 <= margin <= 0.5:
        raise ValueError(f"margin must be in [0, 0.5], got {margin}")
    for name, v in (
        ("w_length", w_length),
        ("w_spacing", w_spacing),
        ("w_curvature", w_curvature),
        ("w_clearance", w_clearance),
    ):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v}")
    if not (math.isfinite(learning_rate) and learning_rate > 0):
        raise ValueError(f"learning_rate must be > 0, got {learning_rate}")

    grid_f = grid.astype(np.float64)
    before = trajectory_metrics(grid_f)
    grid_why = check_trajectory(grid_f, occ, spacing=check_spacing)
    grid_note = "" if grid_why is None else f"; the grid path itself collides: {grid_why}"
    moves = np.diff(grid, axis=0)  # (K-1, 3)
    if grid_why is None and np.all(moves == moves[0]):
        # A straight grid path is the segment from start to goal: nothing can be shorter or
        # straighter. Return it as it is (exact metrics, no compilation).
        return SmoothResult(
            trajectory=grid_f,
            grid_path=grid,
            smoothed=False,
            collision_free=True,
            message="the grid path is straight and collision-free; returned as it is",
            before=before,
            after=dict(before),
            runtime_s=time.perf_counter() - t_start,
        )

    # --- optimise (padded to a bucket so that similar lengths share one compilation) ---
    init = _resample(grid, int(samples_per_step))  # (N, 3)
    n = len(init)
    b = _bucket(n)
    p0 = np.concatenate([init, np.repeat(init[-1:], b - n, axis=0)]).astype(np.float32)
    vert_mask = (np.arange(b) < n).astype(np.float32)  # (B,)
    inner_mask = ((np.arange(b) > 0) & (np.arange(b) < n - 1)).astype(np.float32)  # (B,)
    seg_mask = (np.arange(b - 1) < n - 1).astype(np.float32)  # (B-1,)
    h = before["length"] / (n - 1)
    occ_pad = np.pad(occ, 1, constant_values=True)
    w = np.array([w_length, w_curvature, w_spacing, w_clearance, margin, h], np.float32)
    slots, ck_iters = _checkpoint_slots(int(iterations))
    args = (
        jnp.asarray(p0),
        jnp.asarray(seg_mask),
        jnp.asarray(vert_mask),
        jnp.asarray(inner_mask),
        jnp.asarray(occ_pad),
        jnp.asarray(w),
        jnp.asarray(learning_rate, jnp.float32),
        jnp.asarray(adam_eps, jnp.float32),
        jnp.asarray(slots),
    )
    compiled, compile_s = _compiled_optimiser(method, args)
    snaps, losses = compiled(*args)
    snaps = np.asarray(snaps, dtype=np.float64)[:, :n]  # (C, N, 3)
    losses = np.asarray(losses)

    # --- pick the latest checkpoint that is verified and does not turn more ---
    reasons: list[str] = []
    chosen: tuple[np.ndarray, int] | None = None
    seen: set[int] = set()
    for c in reversed(range(_N_CHECKPOINTS)):
        it = ck_iters[c]
        if it in seen:
            continue
        seen.add(it)
        traj = snaps[c].copy()
        traj[0], traj[-1] = grid_f[0], grid_f[-1]  # exact endpoints
        if not np.all(np.isfinite(traj)):
            reasons.append(f"iteration {it}: non-finite points")
            continue
        traj = _simplify(traj, simplify_tol)
        why = check_trajectory(traj, occ, spacing=check_spacing)
        if why is not None:
            reasons.append(f"iteration {it}: {why}")
            continue
        turning = trajectory_metrics(traj)["total_turning_deg"]
        if turning > before["total_turning_deg"]:
            reasons.append(
                f"iteration {it}: total turning {turning:.3f} deg > grid path's "
                f"{before['total_turning_deg']:.3f} deg"
            )
            continue
        chosen = (traj, it)
        break

    if chosen is not None:
        traj, it = chosen
        smoothed, free = True, True
        if it == ck_iters[-1]:
            message = f"smoothed in {it} iterations, verified collision-free{grid_note}"
        else:
            message = (
                f"smoothed, verified collision-free; used the checkpoint at iteration {it} "
                f"(later: {reasons[0]}){grid_note}"
            )
    else:
        traj, it = grid_f, 0
        smoothed, free = False, grid_why is None
        message = (
            f"smoothing rejected at all {len(reasons)} checkpoints (latest, {reasons[0]}); "
            "returned the grid path"
        ) + (", which is collision-free" if free else grid_note)

    total = time.perf_counter() - t_start
    return SmoothResult(
        trajectory=traj,
        grid_path=grid,
        smoothed=smoothed,
        collision_free=free,
        message=message,
        before=before,
        after=trajectory_metrics(traj),
        runtime_s=max(0.0, total - compile_s),
        compile_s=compile_s,
        iterations=it,
        extras={
            "n_points": n,
            "bucket": b,
            "final_loss": float(losses[-1]),
            "rejected_checkpoints": reasons,
        },
    )


def write_trajectory_csv(path: str | os.PathLike, trajectory) -> None:
    """Write ``trajectory`` (``float[M, 3]``) as CSV: a header ``x,y,z``, then one point a line.

    Coordinates are written with ``repr`` precision, so reading them back gives the very
    floats that were verified.
    """
    t = np.asarray(trajectory, dtype=np.float64)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"a trajectory must be an array of shape (M, 3), got shape {t.shape}")
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write("x,y,z\n")
        for x, y, z in t.tolist():
            f.write(f"{x!r},{y!r},{z!r}\n")
