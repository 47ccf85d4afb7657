"""The entry points :func:`smooth` and :func:`smooth_many`: validate, build each path's
corridor (:mod:`.corridor`), solve every path's curve for a few weightings in one compiled
call (:mod:`.spline`), verify and pick.

A straight collision-free grid path is returned as it is; otherwise the first curve
(smoothest first) that is verified collision-free, inside its corridor and turning no more
than the grid path is returned, else the grid path itself (``smoothed=False``). Given
``v_max`` and ``a_max``, the returned trajectory is then timed (:mod:`.timing`) and the
timed samples are checked against the limits, its geometry and the map.
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, InputTypeError
from ..world import as_occupancy, check_rule
from .corridor import CLEARANCE_CELLS, clearance_window, corridor, window_box
from .result import SmoothResult
from .rounding import round_corners
from .settings import CANDIDATE_SCALES, SplineSettings, check_settings
from .timing import check_timing_options, time_parametrise
from .timing_check import check_timed_trajectory
from .verify import check_trajectory, hull_in_corridor, trajectory_metrics, validate_grid_path

__all__ = ["smooth", "smooth_many", "OPTIONS"]


def smooth(
    path: ArrayLike,
    occupancy: ArrayLike,
    *,
    rule: str = "strict",
    iterations: int = 1500,
    w_length: float = 1.0,
    w_curvature: float = 1.0,
    w_clearance: float = 1.0,
    margin: float = 0.1,
    clearance: float = 1.0,
    grow: int = 3,
    spans_per_cell: float = 1.0,
    check_spacing: float = 0.02,
    v_max: float | None = None,
    a_max: float | None = None,
    corner_deg: float = 30.0,
    combined_accel: bool = False,
    timing_spacing: float = 0.1,
) -> SmoothResult:
    """Smooth a grid path into a verified collision-free curve inside its safe corridor.

    The path's corridor (:mod:`.corridor`: free boxes around its straight runs) holds a
    cubic B-spline whose spans each lie in one box (:mod:`.spline`), so the curve is
    collision-free by construction; it starts and ends at rest, and is chosen among a few
    weightings (smoothest first) as the first that an independent check passes: no blocked
    cube met under dense sampling and exact segment tests, every span's control points in
    its box, and a total turning no larger than the grid path's. A straight path is
    returned as it is.

    Args:
      path: ``int[K, 3]`` the grid path (K ≥ 2, each step one of the 26 moves, every cell
        inside the map and free, no corner cut under ``rule``).
      occupancy: ``bool[X, Y, Z]``, True = blocked.
      rule: the corner rule the path was planned under (``strict``, ``sides``, ``none``;
        under the last two a step that grazes a blocked cube has no corridor, and the grid
        path is returned).
      iterations: the projected optimiser's iterations (static: a new value compiles).
      w_length, w_curvature, w_clearance: the weights of the velocity energy ``Σ |ΔP|²``
        (length), of the jerk and acceleration energies ``Σ |Δ³P|² + Σ |Δ²P|²`` and of the
        clearance penalty ``Σ max(0, clearance − d(P))²`` (``d`` the distance from the
        nearest blocked cube).
      margin: the corridor's distance from every blocked cube, cells, in ``[0, 0.5)``.
      clearance: the distance the clearance term asks for where the corridor leaves room.
      grow: layers of cells each corridor box may grow by on each face (0: the runs' own
        boxes).
      spans_per_cell: spline spans per cell of path length (at least three a box).
      check_spacing: the spacing of the verification's dense sampling (cells, ≤ 0.5).
      v_max, a_max: both given, time the returned trajectory under the speed limit (cells/s)
        and the acceleration limit (cells/s², on the tangential ``|dv/dt|`` and the lateral
        ``v² κ`` acceleration separately); finite, > 0. Both ``None`` (the default): no timing.
      corner_deg, combined_accel, timing_spacing: timing: vertices turning more than
        ``corner_deg`` (in ``[0, 90]``) are stop-and-turn corners (every turn of a grid path
        at the default 30; a smoothed curve has none); bound the norm ``√(a_t² + a_n²) ≤
        a_max`` instead; the largest arc length between samples (cells, in ``(0, 1]``).

    Returns:
      A :class:`SmoothResult`: its trajectory is the curve sampled densely (8 points a span)
      or the grid path. With ``v_max`` and ``a_max``, ``timed`` holds its
      :class:`~tgaco_jax.smooth.timing.TimedTrajectory` (from rest to rest, on exactly that
      polyline), ``timed_check`` the check of it (limits, geometry, map),
      ``after["duration_s"]`` its duration and ``message`` says both.

    Raises:
      ValueError: a bad path (one line naming the problem) or a bad argument.
    """
    options = {k: v for k, v in locals().items() if k not in ("path", "occupancy")}
    return _smooth_batch([path], occupancy, options)[0]


#: :func:`smooth`'s options and their defaults (what :func:`smooth_many` takes too).
OPTIONS: dict[str, Any] = {
    name: p.default
    for name, p in inspect.signature(smooth).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY
}


def smooth_many(
    paths: Sequence[ArrayLike], occupancy: ArrayLike, **options: Any
) -> list[SmoothResult]:
    """:func:`smooth` of every path of ``paths`` on one map, their curves optimised in one
    compiled call (a ``vmap`` over the paths, padded to one size); one result each, in
    order. ``options``: :func:`smooth`'s keyword arguments (:data:`OPTIONS`). ``runtime_s``
    and ``compile_s`` of each result are the batch's shares."""
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise InputTypeError(
            f"smooth_many: unknown option {unknown[0]!r}; allowed: {', '.join(OPTIONS)}"
        )
    if isinstance(paths, np.ndarray) and paths.ndim == 2:
        raise InputError("paths must be a list of paths (int[K, 3] each); for one path use smooth")
    return _smooth_batch(paths, occupancy, {**OPTIONS, **options})


def _smooth_batch(paths, occupancy, o: dict[str, Any]) -> list[SmoothResult]:
    """:func:`smooth_many` with every option of :data:`OPTIONS` in ``o``."""
    t_start = time.perf_counter()
    occ = as_occupancy(occupancy)
    check_rule(o["rule"])
    grids = []
    for i, p in enumerate(paths):
        try:
            grids.append(validate_grid_path(p, occ, o["rule"]))
        except InputError as e:  # which path of a batch, in the same one line
            if len(paths) == 1:
                raise
            raise type(e)(f"paths[{i}]: {e}") from None
    weights = (o["w_length"], o["w_curvature"], o["w_clearance"])
    settings = SplineSettings(
        o["iterations"], weights, o["margin"], o["clearance"], o["grow"], o["spans_per_cell"]
    )
    check_settings(settings)
    timing = _timing_options(
        o["v_max"], o["a_max"], o["corner_deg"], o["combined_accel"], o["timing_spacing"]
    )
    if not grids:
        return []
    results = _smooth_grid_paths(grids, occ, settings, o["check_spacing"])
    total = time.perf_counter() - t_start
    compile_s = sum(r.compile_s for r in results)
    share = max(0.0, total - compile_s) / len(results)
    results = [dataclasses.replace(r, runtime_s=share) for r in results]
    if timing is None:
        return results
    out = []
    for r in results:
        t0 = time.perf_counter()
        r = _with_timing(r, occ, timing)
        out.append(dataclasses.replace(r, runtime_s=r.runtime_s + time.perf_counter() - t0))
    return out


def _timing_options(
    v_max: float | None,
    a_max: float | None,
    corner_deg: float,
    combined_accel: bool,
    timing_spacing: float,
) -> dict[str, Any] | None:
    """The keyword arguments of :func:`time_parametrise`; ``None``: no timing. Or an InputError."""
    if v_max is None and a_max is None:
        return None
    if v_max is None or a_max is None:
        given, missing = ("v_max", "a_max") if a_max is None else ("a_max", "v_max")
        raise InputError(
            f"{given} needs {missing} too: give both to time the trajectory, or neither"
        )
    return check_timing_options(
        v_max,
        a_max,
        timing_spacing,
        corner_deg,
        combined_accel,
        names=("timing_spacing", "corner_deg", "combined_accel"),
    )


def _with_timing(
    result: SmoothResult,
    occ: np.ndarray,  # bool[X, Y, Z]
    timing: dict[str, Any],  # from _timing_options
) -> SmoothResult:
    """``result`` with its trajectory timed, the timing checked, and both said."""
    timed = time_parametrise(result.trajectory, **timing)
    check = check_timed_trajectory(
        timed,
        timing["v_max"],
        timing["a_max"],
        polyline=result.trajectory,
        occupancy=occ,
        combined=timing["combined"],
    )
    limits = f"v_max {timing['v_max']:g} cells/s, a_max {timing['a_max']:g} cells/s²"
    if check.ok:
        note = f"; timed: {timed.duration:.4g} s within {limits}, verified"
    else:
        note = f"; timed: {timed.duration:.4g} s, FAILED its check ({limits}): {check.problems[0]}"
    return dataclasses.replace(
        result,
        message=result.message + note,
        after={**result.after, "duration_s": timed.duration},
        timed=timed,
        timed_check=check,
    )


def _as_is(grid: np.ndarray, message: str, free: bool, extras=None) -> SmoothResult:
    """The grid path returned as it is (a straight path, no corridor, or no curve passed)."""
    grid_f = grid.astype(np.float64)
    before = trajectory_metrics(grid_f)
    return SmoothResult(
        trajectory=grid_f,
        grid_path=grid,
        smoothed=False,
        collision_free=free,
        message=message,
        before=before,
        after=dict(before),
        extras=dict(extras or {}),
    )


def _smooth_grid_paths(
    grids: list[np.ndarray],  # int64[K, 3] validated grid paths
    occ: np.ndarray,  # bool[X, Y, Z]
    settings: SplineSettings,  # checked
    check_spacing: float,
) -> list[SmoothResult]:
    """:func:`smooth_many` after the checks: corridors, one batched solve, the checks."""
    out: dict[int, SmoothResult] = {}
    todo = []
    for i, grid in enumerate(grids):
        grid_why = check_trajectory(grid.astype(np.float64), occ, spacing=check_spacing)
        moves = np.diff(grid, axis=0)
        if grid_why is None and np.all(moves == moves[0]):
            # a straight grid path is the segment from start to goal: nothing is shorter or
            # straighter; returned as it is (exact metrics, no compilation)
            msg = "the grid path is straight and collision-free; returned as it is"
            out[i] = _as_is(grid, msg, True)
            continue
        cor = corridor(grid, occ, grow=settings.grow, margin=settings.margin)
        if cor is None:
            msg = f"a step of the grid path meets a blocked cube ({grid_why}): no corridor; returned the grid path"
            out[i] = _as_is(grid, msg, grid_why is None)
            continue
        todo.append((i, grid, cor))
    if todo:
        # deferred: the solver loads JAX (only when a path is smoothed)
        from .spline import solve_many, spline_problem

        probs = [spline_problem(g, c, per_cell=settings.spans_per_cell) for _, g, c in todo]
        w_length, w_curv, w_clear = settings.weights
        weights = [(w_curv * f, w_curv * f, w_length) for f in CANDIDATE_SCALES]
        cors = [c for _, _, c in todo]
        window = clearance_window(occ, cors, settings.clearance)
        cells = int(np.prod(window_box(cors, settings.clearance)[1]))
        clear_note = "on"
        if cells > CLEARANCE_CELLS:  # too big a window for a distance transform
            w_clear, clear_note = 0.0, f"off: a window of {cells:,} cells (> {CLEARANCE_CELLS:,})"
        ctrl, compile_s = solve_many(
            probs, window, weights, w_clear, settings.clearance, settings.iterations
        )
        for k, ((i, grid, cor), prob) in enumerate(zip(todo, probs, strict=True)):
            res = pick_curve(ctrl[k], prob, cor, grid, occ, check_spacing)
            iters = settings.iterations if res.extras.get("curve") == "spline" else 0
            res.extras["clearance"] = clear_note
            out[i] = dataclasses.replace(res, compile_s=compile_s / len(todo), iterations=iters)
    return [out[i] for i in range(len(grids))]


def _first_passing(candidates, occ, check_spacing, max_turning):
    """``(index, points, metrics, reasons)`` of the first candidate ``(points or None, why)``
    (an iterable, made as it is read) that meets no blocked cube and turns at most
    ``max_turning``, with why the ones before it failed; ``(None, None, None, reasons)``."""
    reasons = []
    for w, (pts, why) in enumerate(candidates):
        if pts is not None and why is None:
            why = check_trajectory(pts, occ, spacing=check_spacing)
        if why is None:
            after = trajectory_metrics(pts)
            if after["total_turning_deg"] <= max_turning + 1e-9:  # float rounding of the sum
                return w, pts, after, reasons
            why = f"total turning {after['total_turning_deg']:.3f} deg > grid path's {max_turning:.3f} deg"
        reasons.append(f"curve {w}: {why}")
    return None, None, None, reasons


def pick_curve(ctrl, prob, cor, grid: np.ndarray, occ: np.ndarray, check_spacing: float):
    """The first curve that passes the checks: the weightings' splines (``ctrl float[W, N,
    3]``, smoothest first; each finite with every span in its box), then the grid path with
    its corners rounded (:func:`~.rounding.round_corners`, turning exactly as much); each
    must meet no blocked cube (:func:`check_trajectory`, exact segments and dense samples)
    and turn at most as much as the grid path. Else the grid path, with why each failed."""
    # deferred: the spline's sampling lives beside its solver (JAX)
    from .spline import sample_spline

    grid_f = grid.astype(np.float64)
    before = trajectory_metrics(grid_f)

    def candidates():
        for c in ctrl:
            if not np.all(np.isfinite(c[: prob.n])):
                yield None, "non-finite control points"
                continue
            bad = hull_in_corridor(c, prob.n, prob.spans_box, cor.lo, cor.hi)
            yield sample_spline(c, prob.n), None if bad is None else f"span {bad} leaves its box"
        yield round_corners(grid, occ, check_spacing=check_spacing)[0], None

    w, pts, after, reasons = _first_passing(
        candidates(), occ, check_spacing, before["total_turning_deg"]
    )
    extras = {
        "boxes": len(cor.lo),
        "spans": prob.n - 3,
        "corridor": [cor.lo.tolist(), cor.hi.tolist()],
    }
    if w is None:
        free = check_trajectory(grid_f, occ, spacing=check_spacing) is None
        msg = f"every curve failed its check (first: {reasons[0]}); returned the grid path"
        return _as_is(grid, msg, free, {**extras, "rejected": reasons})
    kind = (
        f"a B-spline in a corridor of {len(cor.lo)} boxes (weighting {w + 1} of {len(ctrl)})"
        if w < len(ctrl)
        else f"its corners rounded (every spline failed; {reasons[0]})"
    )
    return SmoothResult(
        trajectory=pts,
        grid_path=grid,
        smoothed=True,
        collision_free=True,
        message=f"smoothed: {kind}; verified collision-free, turning no more than the grid path",
        before=before,
        after=after,
        extras={**extras, "curve": "spline" if w < len(ctrl) else "rounded", "weighting": w},
    )
