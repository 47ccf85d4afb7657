"""A smooth curve inside a corridor: a uniform cubic B-spline whose spans each lie in a box.

The curve ``C(u)``, ``u ∈ [0, S]``, has control points ``P_0 … P_{S+2}``; span ``s`` is
``[t³ t² t 1] · M · [P_s … P_{s+3}]`` (``M`` the uniform cubic basis), so it lies in the
convex hull of its four control points. Each box of the corridor gets at least three spans,
so the four control points of a span touch at most two consecutive boxes, and a control
point is bounded by the intersection of the boxes of the spans it belongs to (a box
itself, never empty: consecutive boxes overlap). The curve is then inside the corridor by
construction. ``P_0 = P_1 = P_2`` is the start and ``P_{S} = P_{S+1} = P_{S+2}`` the goal:
the curve starts and ends there at rest (zero velocity and acceleration).

The control points minimise, under those bounds (a projected optimiser: FISTA, Beck &
Teboulle 2009, with restarts; every term's gradient is exact),

    J(P) = w_jerk · Σ |Δ³P|²  +  w_acc · Σ |Δ²P|²  +  w_vel · Σ |ΔP|²
         + w_clear · Σ_k max(0, c − d(P_k))²

``Δ³P`` is the jerk of a span (constant on it), ``Σ |ΔP|²`` the curve's velocity energy (a
length term that also evens the spacing), and ``d`` the distance from the nearest blocked
cube (the free space's Euclidean distance transform, ``scipy.ndimage.distance_transform_edt``,
read trilinearly): the curve keeps ``c`` from walls where the corridor leaves room. Without
the clearance term the problem is a convex QP with bound constraints, separable by axis;
a projected first-order method needs nothing but the gradient and a clip, vmaps over paths
(:func:`solve_many`) and compiles once per padded size.

Problems are padded to a bucket of control points; a padded point is fixed at the goal, so
it adds nothing to ``J``.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..cache import ProgramCache
from .corridor import Corridor
from .verify import span_index

_COMPILED = ProgramCache()

__all__ = [
    "SplineProblem",
    "spline_problem",
    "solve_many",
    "sample_spline",
    "BASIS",
    "bucket_size",
]

#: The uniform cubic B-spline basis: a span is ``[t³, t², t, 1] @ BASIS @ P[s : s + 4]``.
BASIS = np.array([[-1, 3, -3, 1], [3, -6, 3, 0], [-3, 0, 3, 0], [1, 4, 1, 0]]) / 6.0


class SplineProblem(NamedTuple):
    """One path's control-point problem, padded to a bucket (a leading axis: a batch)."""

    lo: np.ndarray  # float32[N, 3], each control point's lower bound
    hi: np.ndarray  # float32[N, 3], upper bound (lo == hi: a fixed point)
    init: np.ndarray  # float32[N, 3], the starting point (inside the bounds)
    n: int  # control points in use (the rest are the goal)
    spans_box: np.ndarray  # int64[S], the corridor box of each span


def bucket_size(n: int) -> int:
    """Padded control-point count: the next of 32, 48, 64, 96, 128, ... (≤ 1/3 padding)."""
    b = 32
    while b < n:
        b = b * 3 // 2 if (b & (b - 1)) == 0 else b * 4 // 3
    return b


def _arc(path: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


def spline_problem(path: np.ndarray, cor: Corridor, *, per_cell: float = 1.0) -> SplineProblem:
    """The control-point problem of a grid path ``int[K, 3]`` in its corridor: ``max(3,
    ceil(length · per_cell))`` spans a box, bounds from the boxes, a start on the path."""
    p = np.asarray(path, np.float64)
    arc = _arc(p)
    n_box = len(cor.lo)
    cut = arc[cor.pieces]  # the arc length where each box's piece starts and ends
    m = np.maximum(3, np.ceil((cut[1:] - cut[:-1]) * per_cell).astype(np.int64))
    spans_box = np.repeat(np.arange(n_box), m)
    s_total = len(spans_box)
    n = s_total + 3
    lo = np.full((n, 3), -np.inf)
    hi = np.full((n, 3), np.inf)
    points = span_index(s_total).ravel()  # P_s .. P_{s+3} within the box of span s
    np.maximum.at(lo, points, np.repeat(cor.lo[spans_box], 4, axis=0))
    np.minimum.at(hi, points, np.repeat(cor.hi[spans_box], 4, axis=0))
    lo[:3] = hi[:3] = p[0]
    lo[-3:] = hi[-3:] = p[-1]
    # each span's arc interval: a box's spans share its piece evenly
    edges = np.concatenate(
        [np.linspace(cut[b], cut[b + 1], m[b] + 1)[:-1] for b in range(n_box)] + [[arc[-1]]]
    )
    greville = np.clip(np.arange(n) - 1.0, 0.0, s_total)  # each point's place, in spans
    at = np.interp(greville, np.arange(s_total + 1), edges)
    init = np.stack([np.interp(at, arc, p[:, d]) for d in range(3)], axis=1)
    init = np.clip(init, lo, hi)
    return SplineProblem(lo, hi, init, n, spans_box)


def _padded(prob: SplineProblem, size: int, origin: np.ndarray):
    """``(lo, hi, init)`` float32[size, 3] less ``origin`` (the window's coordinates): the
    padded points fixed at the goal."""
    goal = prob.hi[-1]
    out = []
    for a in (prob.lo, prob.hi, prob.init):
        x = np.repeat(goal[None], size, axis=0)
        x[: prob.n] = a
        out.append((x - origin).astype(np.float32))
    return out


def _energy(P, w):
    """The quadratic part of J: jerk, acceleration and velocity energy."""
    d1 = jnp.diff(P, axis=0)
    d2 = jnp.diff(d1, axis=0)
    d3 = jnp.diff(d2, axis=0)
    return w[0] * jnp.sum(d3**2) + w[1] * jnp.sum(d2**2) + w[2] * jnp.sum(d1**2)


def _clearance(P, dist, origin, w_clear, want):
    """``w_clear · Σ max(0, want − d(P_k))²``, ``d`` read trilinearly from ``dist`` (whose
    point ``i`` is the map's ``origin + i``)."""
    q = P - origin
    d = jax.scipy.ndimage.map_coordinates(
        dist, [q[:, 0], q[:, 1], q[:, 2]], order=1, mode="nearest"
    )
    return w_clear * jnp.sum(jnp.maximum(0.0, want - d) ** 2)


def _lipschitz(w, w_clear):
    """The step's Lipschitz constant: exact for the quadratic part (‖Δᵏ‖² ≤ 4ᵏ); for the
    clearance term a heuristic (its trilinear field has gradient jumps at cell faces), which
    the curve's independent check makes harmless."""
    return 2.0 * (64.0 * w[0] + 16.0 * w[1] + 4.0 * w[2] + 2.0 * w_clear)


def _solve(lo, hi, init, dist, origin, w, w_clear, want, iters: int):
    """FISTA with gradient restarts on one padded problem; returns the control points."""

    def f(P):
        return _energy(P, w) + _clearance(P, dist, origin, w_clear, want)

    grad = jax.grad(f)
    step = 1.0 / _lipschitz(w, w_clear)

    def body(_, c):
        x, y, t = c
        x_new = jnp.clip(y - step * grad(y), lo, hi)
        t_new = 0.5 * (1.0 + jnp.sqrt(1.0 + 4.0 * t * t))
        restart = jnp.sum((y - x_new) * (x_new - x)) > 0  # O'Donoghue & Candès 2015
        t_new = jnp.where(restart, 1.0, t_new)
        y_new = x_new + jnp.where(restart, 0.0, (t - 1.0) / t_new) * (x_new - x)
        return x_new, y_new, t_new

    x0 = jnp.clip(init, lo, hi)
    return jax.lax.fori_loop(0, iters, body, (x0, x0, jnp.float32(1.0)))[0]


_per_weights = jax.vmap(_solve, (None, None, None, None, None, 0, None, None, None))
_solve_batch = jax.jit(
    jax.vmap(_per_weights, (0, 0, 0, None, None, None, None, None, None)), static_argnums=8
)


def solve_many(probs, window, weights, w_clear: float, want: float, iters: int):
    """The control points of every problem for every weight set, in one compiled call:
    ``(float64[P, W, N, 3], compile_s)`` (``P`` problems padded to one bucket ``N``, ``W``
    weight sets ``(w_jerk, w_acc, w_vel)``; ``window = (dist, origin)`` from
    :func:`~.corridor.clearance_window`). One compilation per (P, N, W, window shape,
    iterations)."""
    size = bucket_size(max(p.n for p in probs))
    dist, origin = window
    # float32 in the window's own coordinates (small numbers, fine steps), float64 outside
    o64 = np.asarray(origin, np.float64)
    lo, hi, init = (np.stack(a) for a in zip(*(_padded(p, size, o64) for p in probs), strict=True))
    args = (
        jnp.asarray(lo),
        jnp.asarray(hi),
        jnp.asarray(init),
        jnp.asarray(dist, jnp.float32),
        jnp.zeros((3,), jnp.float32),
        jnp.asarray(weights, jnp.float32),
        jnp.float32(w_clear),
        jnp.float32(want),
    )
    key = (tuple(a.shape for a in args), int(iters))
    exe, compile_s = _COMPILED.get(key), 0.0
    if exe is None:
        t0 = time.perf_counter()
        exe = _solve_batch.lower(*args, int(iters)).compile()
        compile_s = time.perf_counter() - t0
        _COMPILED.put(key, exe)
    out = np.asarray(exe(*args), np.float64) + o64
    # the bounds in float64 (the solver's float32 rounding must not leave a box)
    for k, p in enumerate(probs):
        out[k, :, : p.n] = np.clip(out[k, :, : p.n], p.lo, p.hi)
    return out, compile_s


def sample_spline(ctrl: np.ndarray, n: int, per_span: int = 8) -> np.ndarray:
    """Points along the curve of control points ``ctrl[:n]``: ``per_span`` a span plus the
    end, ``float64[S·per_span + 1, 3]``; the ends are the start and the goal exactly (the
    tripled end control points)."""
    P = np.asarray(ctrl[:n], np.float64)
    t = np.arange(per_span) / per_span
    T = np.stack([t**3, t**2, t, np.ones_like(t)], axis=1) @ BASIS  # (per_span, 4)
    pts = np.einsum("tk,skd->std", T, P[span_index(n - 3)]).reshape(-1, 3)
    # C(0) = (P0 + 4 P1 + P2) / 6 is P0 when the three are the start; taken exactly
    pts[0] = P[0]
    return np.concatenate([pts, P[-1:]], axis=0)
