"""Pictures: paths in their map, and convergence curves. The only module that uses matplotlib.

matplotlib is imported lazily, inside the functions, and only its object-oriented API with the
Agg canvas is used (no ``pyplot``, no global state, no display needed).

* :func:`plot_paths` draws the obstacles as a light scatter of the *surface* voxels (blocked
  cells next to a free cell), subsampled to at most ``max_obstacle_points``, shaded by
  height, with the paths as thick lines on top (``ax.voxels`` takes minutes at 100³; this
  takes about a second).
* :func:`plot_convergence` draws one line per planner; a history array of shape
  ``[n_seeds, n_iters]`` becomes its mean with a ±1 std band.
* :func:`plot_tune` draws a tune's fitness per ES step and the trajectory of every tuned
  parameter.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .errors import InputError
from .params import PAPER_DEFAULTS
from .world import as_occupancy

__all__ = [
    "PICTURE_FORMATS",
    "picture_format",
    "save_figure",
    "plot_paths",
    "plot_convergence",
    "plot_tune",
    "surface_voxels",
]

# Colours of the paths (colour-blind-friendly "tab10" without green and red, which mark
# start and goal).
_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
_START_COLOR = "#2ca02c"
_GOAL_COLOR = "#d62728"


#: The picture formats a plot file may have, by its ending.
PICTURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}


def picture_format(file: str | os.PathLike) -> str:
    """The matplotlib format of a picture file, from its ending (``png``, ``pdf``, ``svg``);
    any other ending is an ``InputError`` (checked before any work is done)."""
    suffix = Path(file).suffix.lower()
    if suffix not in PICTURE_FORMATS:
        allowed = ", ".join(PICTURE_FORMATS)
        raise InputError(
            f"{file}: unknown picture format {suffix or '(none)'!r}; allowed: {allowed}"
        )
    return PICTURE_FORMATS[suffix]


def save_figure(fig, file: str | os.PathLike) -> Path:
    """Write ``fig`` to ``file`` in the format its ending names, atomically and through
    symlinks (:func:`tgaco_jax.provenance.write_bytes_atomic`)."""
    import io

    from .provenance import output_path, write_bytes_atomic

    fmt = picture_format(file)
    output_path(file)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt)
    write_bytes_atomic(file, buf.getvalue())
    return Path(file)


def _figure(figsize: tuple[float, float], dpi: int):
    """A matplotlib ``Figure`` on an Agg canvas (lazy import, no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def surface_voxels(occupancy) -> np.ndarray:
    """Blocked cells with at least one free 6-neighbour inside the map, ``int[S, 3]``.

    The interior of an obstacle is never visible, so these are all a picture needs.
    """
    occ = as_occupancy(occupancy)
    free = np.pad(~occ, 1, constant_values=False)  # the outside shows nothing
    exposed = np.zeros_like(occ)
    X, Y, Z = occ.shape
    for axis in range(3):
        for step in (-1, 1):
            sl = [slice(1, X + 1), slice(1, Y + 1), slice(1, Z + 1)]
            sl[axis] = slice(1 + step, occ.shape[axis] + 1 + step)
            exposed |= free[tuple(sl)]
    return np.argwhere(occ & exposed)


def _as_points(name: str, array) -> np.ndarray:
    a = np.asarray(array, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, 3))
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"{name}: expected an array of shape (K, 3), got shape {a.shape}")
    return a


def plot_paths(
    occupancy,
    paths: Mapping[str, np.ndarray],
    file: str | os.PathLike,
    *,
    trajectories: Mapping[str, np.ndarray] | None = None,
    start=None,
    goal=None,
    title: str = "",
    max_obstacle_points: int = 20000,
    elev: float = 24.0,
    azim: float = -58.0,
    dpi: int = 120,
) -> Path:
    """A 3D picture of a map and its paths, saved in the format of the file's ending (png, pdf, svg).

    Args:
      occupancy: ``bool[X, Y, Z]``, True = blocked.
      paths: name → ``int[K, 3]`` grid path (an empty array: the planner failed; it is
        listed in the legend as "no path").
      file: where to write the picture (``.png``, ``.pdf`` or ``.svg``).
      trajectories: name → ``float[M, 3]`` smoothed trajectory. A name that is also in
        ``paths`` gets that path's colour; the grid path is then drawn thinner and paler, and
        the legend names the pair once.
      start, goal: cells to mark (green, red); by default the ends of the first path.
      title: the figure title.
      max_obstacle_points: at most this many obstacle surface voxels are drawn (a fixed
        random subsample keeps the picture readable and fast at 100³).
      elev, azim: the camera angles in degrees.
      dpi: resolution.

    Returns:
      The path of the written file.
    """
    occ = as_occupancy(occupancy)
    trajectories = dict(trajectories or {})
    paths = {str(k): _as_points(f"path {k!r}", v) for k, v in paths.items()}
    trajectories = {str(k): _as_points(f"trajectory {k!r}", v) for k, v in trajectories.items()}
    fig = _figure((8.0, 7.0), dpi)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    _draw_obstacles(ax, occ, max_obstacle_points)
    proxies = _draw_paths(ax, paths, trajectories)
    _draw_endpoints(ax, paths, trajectories, start, goal)
    _frame_3d(ax, occ, elev, azim, proxies, title)
    fig.subplots_adjust(left=0.0, right=0.97, bottom=0.03, top=0.93)
    return save_figure(fig, file)


def _draw_obstacles(ax, occ: np.ndarray, max_points: int) -> None:
    """Obstacles: a light, height-shaded cloud of surface voxels (a fixed subsample)."""
    X, Y, Z = occ.shape
    surf = surface_voxels(occ)
    if len(surf) > max_points:
        pick = np.random.default_rng(0).choice(len(surf), max_points, replace=False)
        surf = surf[np.sort(pick)]
    if not len(surf):
        return
    size = float(np.clip(3000.0 / max(X, Y, Z) ** 1.3, 1.0, 60.0))
    alpha = float(np.clip(0.35 * (2000.0 / len(surf)) ** 0.35, 0.05, 0.35))
    ax.scatter(
        surf[:, 0],
        surf[:, 1],
        surf[:, 2],
        c=surf[:, 2],
        cmap="Greys",
        vmin=-0.6 * Z,
        vmax=1.2 * Z,
        marker="s",
        s=size,
        alpha=alpha,
        linewidths=0,
        depthshade=False,
        zorder=1,
    )


def _halo(lw: float) -> list:
    from matplotlib import patheffects

    return [patheffects.Stroke(linewidth=lw + 2.2, foreground="white"), patheffects.Normal()]


def _draw_paths(ax, paths, trajectories) -> list:
    """Paths and trajectories above the obstacles, with a white halo; the legend proxies."""
    from matplotlib.lines import Line2D

    names = list(paths) + [k for k in trajectories if k not in paths]
    color = {name: _COLORS[i % len(_COLORS)] for i, name in enumerate(names)}
    proxies: list = []
    for name, p in paths.items():
        if len(p) == 0:
            proxies.append(
                Line2D([], [], color=color[name], lw=2.5, ls=":", label=f"{name}: no path")
            )
            continue
        paired = name in trajectories
        ax.plot(
            p[:, 0],
            p[:, 1],
            p[:, 2],
            color=color[name],
            lw=1.6 if paired else 3.0,
            alpha=0.55 if paired else 0.95,
            marker="o" if len(p) <= 60 else None,
            ms=3.0,
            label="_nolegend_" if paired else name,
            zorder=3,
            path_effects=None if paired else _halo(3.0),
            solid_capstyle="round",
        )
    for name, t in trajectories.items():
        if len(t):
            ax.plot(
                t[:, 0],
                t[:, 1],
                t[:, 2],
                color=color[name],
                lw=3.2,
                alpha=1.0,
                label=name,
                zorder=4,
                path_effects=_halo(3.2),
                solid_capstyle="round",
            )
    if any(name in trajectories and len(p) for name, p in paths.items()):
        thin = "thin: grid path, thick: smoothed"
        proxies.insert(0, Line2D([], [], color="0.45", lw=1.6, alpha=0.7, label=thin))
    return proxies


def _draw_endpoints(ax, paths, trajectories, start, goal) -> None:
    """Start and goal markers; by default the ends of the first path drawn."""
    first = next((p for p in paths.values() if len(p)), None)
    if first is None:
        first = next((t for t in trajectories.values() if len(t)), None)
    if start is None and first is not None:
        start = first[0]
    if goal is None and first is not None:
        goal = first[-1]
    for cell, col, label in ((start, _START_COLOR, "start"), (goal, _GOAL_COLOR, "goal")):
        if cell is None:
            continue
        c = np.asarray(cell, dtype=np.float64).reshape(3)
        ax.scatter(
            [c[0]],
            [c[1]],
            [c[2]],
            s=120,
            color=col,
            edgecolors="black",
            linewidths=1.0,
            depthshade=False,
            label=f"{label} {tuple(int(round(v)) for v in c)}",
            zorder=5,
        )


def _frame_3d(ax, occ: np.ndarray, elev: float, azim: float, proxies: list, title: str) -> None:
    """Limits, aspect, camera, panes, the legend and the title of a 3D map picture."""
    X, Y, Z = occ.shape
    ax.set_xlim(-0.5, X - 0.5)
    ax.set_ylim(-0.5, Y - 0.5)
    ax.set_zlim(-0.5, Z - 0.5)
    ax.set_box_aspect((X, Y, Z))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.view_init(elev=elev, azim=azim)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((0.97, 0.97, 0.97, 1.0))
    handles, labels = ax.get_legend_handles_labels()
    handles += proxies
    labels += [h.get_label() for h in proxies]
    ax.legend(handles, labels, loc="upper left", fontsize=9, framealpha=0.9)
    n_blocked = int(occ.sum())
    subtitle = f"map {X}×{Y}×{Z}, {n_blocked} blocked cells ({100.0 * n_blocked / occ.size:.1f}%)"
    ax.set_title(f"{title}\n{subtitle}" if title else subtitle, fontsize=11)


def _finite(a: np.ndarray) -> np.ndarray:
    """``a`` as floats with every non-finite value (inf before a first success) as NaN."""
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.isfinite(a), a, np.nan)


def plot_convergence(
    histories: Mapping[str, Mapping[str, np.ndarray]],
    file: str | os.PathLike,
    *,
    key: str = "best_objective",
    title: str = "",
    dpi: int = 120,
) -> Path:
    """Convergence curves, one line per planner, saved in the format of the file's ending (png, pdf, svg).

    Args:
      histories: planner name → its history dict (``PlanResult.history``); ``history[key]``
        is ``float[n_iters]`` (one run) or ``float[n_seeds, n_iters]`` (drawn as the mean
        with a ±1 std band over the seeds). Non-finite values (no success yet) are left
        out: gaps in a line, and a mean over the seeds that have a value.
      file: where to write the picture (``.png``, ``.pdf`` or ``.svg``).
      key: the history entry to draw (``best_objective``, ``mean_objective``,
        ``success_rate``, ...).
      title: the figure title.
      dpi: resolution.

    Returns:
      The path of the written file.
    """
    if not histories:
        raise InputError("plot_convergence: no histories given")
    series: list[tuple[str, np.ndarray, np.ndarray | None, int]] = []
    for name, hist in histories.items():
        if hist is None or key not in hist:
            have = ", ".join(sorted(hist)) if hist else "none"
            raise InputError(f"history of {name!r} has no {key!r}; it has: {have}")
        a = _finite(hist[key])
        if a.ndim == 1:
            series.append((str(name), a, None, 1))
        elif a.ndim == 2:
            with warnings.catch_warnings():  # all-NaN columns (no seed succeeded yet)
                warnings.simplefilter("ignore", category=RuntimeWarning)
                mean = np.nanmean(a, axis=0)
                std = np.nanstd(a, axis=0)
            series.append((str(name), mean, std, a.shape[0]))
        else:
            raise InputError(
                f"history {name!r}[{key!r}] must be 1D [n_iters] or 2D [n_seeds, n_iters], "
                f"got shape {a.shape}"
            )

    fig = _figure((7.5, 4.6), dpi)
    ax = fig.add_subplot()
    for i, (name, mean, std, n_seeds) in enumerate(series):
        col = _COLORS[i % len(_COLORS)]
        x = np.arange(1, len(mean) + 1)
        label = name if std is None else f"{name} (mean ± std, {n_seeds} seeds)"
        ax.plot(x, mean, color=col, lw=2.0, label=label, marker="o" if len(x) <= 30 else None, ms=3)
        if std is not None:
            ax.fill_between(x, mean - std, mean + std, color=col, alpha=0.18, lw=0)
    ax.set_xlabel("iteration")
    ax.set_ylabel(key.replace("_", " "))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return save_figure(fig, file)


def plot_tune(result, file: str | os.PathLike, *, dpi: int = 120) -> Path:
    """Convergence of a tune, saved in the format of the file's ending (png, pdf, svg): the fitness per step (the centre's mean
    ``f / f_ref`` on the training maps, and the best and mean of the candidates), and the
    trajectory of every tuned parameter (each in its own panel).

    ``result`` is a :class:`tgaco_jax.tune.TuneResult` (its ``history``, ``report``,
    ``tuned`` and ``spec``).
    """
    h = result.history
    if not h:
        raise InputError("plot_tune: the tune has no steps yet")
    steps = np.array([r["step"] + 1 for r in h])
    last = len(h) + 1  # the tuned (final) values: after the last step's update
    names = [n for n in h[0]["params"] if n != "mu1" or "mu_balance" not in result.spec.space.names]
    n = len(names)
    cols = 3
    rows = 1 + -(-n // cols)
    fig = _figure((4.0 * cols, 3.0 * rows), dpi)
    ax = fig.add_subplot(rows, 1, 1)
    ax.plot(steps, [r["fitness"] for r in h], "o-", color="#1f77b4", lw=2, label="centre z")
    ax.plot(
        steps,
        [r["candidates_mean"] for r in h],
        "--",
        color="#7f7f7f",
        label="candidates z ± σε, mean",
    )
    ax.plot(
        steps, [r["candidates_best"] for r in h], ":", color="#ff7f0e", label="candidates, best"
    )
    for r in result.report:
        if r["maps"] == "train" and r["method"] in ("paper defaults", "tuned"):
            tuned = r["method"] == "tuned"
            ax.plot(
                [last],
                [r["score_mean"]],
                "*" if tuned else "s",
                ms=12 if tuned else 7,
                color="#2ca02c" if tuned else "#d62728",
                label=f"{r['method']}, re-evaluated (grid seeds)",
            )
    ax.set_xlabel("ES step (each on fresh training colony seeds)")
    ax.set_ylabel("mean f / f_ref, training maps")
    ax.set_title(f"tune {result.spec.name}: fitness (lower is better)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    for i, name in enumerate(names):
        a = fig.add_subplot(rows, cols, cols + i + 1)
        a.plot(steps, [r["params"][name] for r in h], "o-", ms=3, color="#9467bd")
        a.plot([last], [result.tuned[name]], "*", ms=10, color="#2ca02c")
        a.axhline(PAPER_DEFAULTS[name], color="#d62728", lw=1, ls="--", alpha=0.7)
        balance = name == "mu2" and "mu_balance" in result.spec.space.names
        what = "mu2 (μ1 = 1 − μ2)" if balance else name
        a.set_title(f"{what}; dashed: paper, star: tuned", fontsize=9)
        a.set_xlabel("ES step", fontsize=8)
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, file)
