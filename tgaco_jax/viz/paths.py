"""The picture of a map and its paths (:func:`plot_paths`): the 3D view and its layouts."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..world import as_occupancy

if TYPE_CHECKING:
    from matplotlib.figure import Figure
from .base import (
    DEFAULT_VIEW,
    LAYOUTS,
    SPEED_CMAP,
    camera_sides,
    check_dpi,
    check_file,
    check_paths,
    check_view,
    endpoints,
    exposed,
    figure,
    finish,
    grid_style,
    halo,
    height_shades,
    make_speed_norm,
    map_heading,
    path_colors,
    root_figure,
    speed_segments,
    subsample,
)
from .panels import (
    draw_side,
    draw_top,
    integer_ticks,
)


def plot_paths(
    occupancy,
    paths: Mapping[str, Any],
    file: str | os.PathLike | None = None,
    *,
    trajectories: Mapping[str, Any] | None = None,
    speeds: Mapping[str, Any] | None = None,
    start=None,
    goal=None,
    title: str = "",
    layout: str = "3d",
    view: tuple[float, float] = DEFAULT_VIEW,
    max_obstacle_points: int = 60000,
    ax=None,
    dpi: int = 120,
    boxes=None,
) -> Figure:
    """A picture of a map and its paths: 3D, or 3D + top view + side view.

    Args:
      occupancy: ``bool[X, Y, Z]``, True = blocked.
      paths: name → ``int[K, 3]`` grid path (an empty array: the planner failed; it is
        listed in the legend as "no path").
      file: where to write the picture (``.png``, ``.pdf`` or ``.svg``); None: write nothing.
      trajectories: name → ``float[M, 3]`` smoothed trajectory. A name that is also in
        ``paths`` gets that path's colour; the grid path is then drawn under it as a thin
        dashed line with a marker per cell, and the legend lists both ("NAME, grid path",
        "NAME, smoothed").
      speeds: name (of a trajectory) → ``float[M]``, the speed at each trajectory point; that
        trajectory is coloured by speed (colour bar "speed"). For the speed over time, see
        :func:`~tgaco_jax.viz.curves.plot_speed`.
      start, goal: cells to mark (green, red); by default the ends of the first path.
      title: the title (first line; the second line gives the map's size and fill).
      layout: ``"3d"`` (one 3D view) or ``"panels"``: the 3D view, a top view (x–y: each
        column's obstacles shaded by the height of their top, a max projection) and a side
        view (x–z: shaded by the share of blocked cells along y). In both, black marks a
        line of sight blocked all through (a column blocked floor to ceiling; a row
        blocked all along y): a wall seen edge-on is black, and its holes show as grey gaps.
      view: the 3D camera, ``(elevation, azimuth)`` in degrees.
      max_obstacle_points: at most this many obstacle voxels are drawn in 3D (a fixed random
        subsample beyond; paper-100 has about 40 000 camera-facing ones).
      ax: draw into this 3D Axes (``fig.add_subplot(projection="3d")``) for ``layout="3d"``,
        or into these three Axes (3D, 2D, 2D) for ``"panels"``; nothing else is drawn, and
        the legend (and a speed colour bar) go inside the (3D) Axes. Default: a new figure.
      dpi: resolution of a new figure.
      boxes: ``(lo, hi)``, ``float[B, 3]`` each: boxes drawn as thin grey outlines in every
        view (a smoothed trajectory's safe corridor, ``SmoothResult.extras["corridor"]``).

    Returns:
      The Figure (``ax``'s figure when ``ax`` is given).
    """
    occ = as_occupancy(occupancy)
    elev, azim, dpi = _checked_options(layout, view, dpi, max_obstacle_points)
    boxes = None if boxes is None else _checked_boxes(boxes)
    P, T, S = check_paths(occ, paths, trajectories, speeds)
    check_file(file)

    own = ax is None
    fig, axes = _paths_axes(ax, layout, occ.shape, dpi)
    ax3 = axes[0]
    colors = path_colors(P, T)
    speed_norm = make_speed_norm(S)

    _draw_obstacles(ax3, occ, max_obstacle_points, elev, azim)
    if boxes is not None:
        _draw_boxes(axes, boxes)
    proxies = _draw_paths_3d(ax3, P, T, S, colors, speed_norm)
    ends = endpoints(P, T, start, goal)
    _draw_endpoints_3d(ax3, ends)
    _frame_3d(ax3, occ, elev, azim, zoom=1.06 if own and layout == "panels" else 1.0)
    if layout == "panels":
        draw_top(axes[1], occ, P, T, S, colors, speed_norm, ends)
        draw_side(axes[2], occ, P, T, S, colors, speed_norm, ends)
    if speed_norm is not None:
        _speed_colorbar(fig, ax3, speed_norm)
    _legend_and_title(fig, ax3, proxies, map_heading(occ, title), own and layout == "panels")
    if own and layout == "3d":
        fig.subplots_adjust(left=0.0, right=0.97, bottom=0.03, top=0.93)
    return finish(fig, file)


def _checked_options(layout: str, view, dpi, max_obstacle_points) -> tuple[float, float, int]:
    """``(elevation, azimuth, dpi)`` of :func:`plot_paths`'s options, or an InputError."""
    if layout not in LAYOUTS:
        raise InputError(f"plot_paths: layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    elev, azim = check_view(view)
    if isinstance(max_obstacle_points, bool) or not isinstance(max_obstacle_points, int):
        raise InputError(f"max_obstacle_points must be an integer, got {max_obstacle_points!r}")
    if max_obstacle_points < 0:
        raise InputError(f"max_obstacle_points must be >= 0, got {max_obstacle_points}")
    return elev, azim, check_dpi(dpi)


def _paths_axes(ax, layout: str, shape, dpi: int):
    """``(figure, axes)`` of :func:`plot_paths`: a new figure of the layout, or the caller's
    axes (its 3D axes first)."""
    if ax is None:
        if layout == "3d":
            fig = figure((8.0, 7.0), dpi)
            return fig, [fig.add_subplot(projection="3d", computed_zorder=False)]
        return _panel_figure(shape, dpi)
    axes = _given_axes(ax, layout)
    if hasattr(axes[0], "computed_zorder"):
        axes[0].computed_zorder = False
    return root_figure(axes[0], "plot_paths"), axes


def _legend_and_title(fig, ax3, proxies, heading: str, figure_wide: bool) -> None:
    """The legend (the drawn lines and the trajectories' proxies) and the heading: under and
    over the whole figure for an own panels layout, else in and over the 3D axes."""
    handles, labels = ax3.get_legend_handles_labels()
    handles += proxies
    labels += [h.get_label() for h in proxies]
    if figure_wide:
        fig.suptitle(heading, fontsize=12)
        fig.legend(
            handles,
            labels,
            loc="lower center",
            ncol=min(4, max(1, len(labels))),
            fontsize=9,
            framealpha=0.95,
        )
    else:
        ax3.legend(handles, labels, loc="upper left", fontsize=9, framealpha=0.9)
        ax3.set_title(heading, fontsize=11)


def _given_axes(ax, layout: str) -> list:
    """The Axes ``ax`` given to :func:`plot_paths`, checked against the layout."""
    many = isinstance(ax, Sequence) and not isinstance(ax, str)
    if layout == "3d":
        if many:
            raise InputError(
                'plot_paths: layout="3d" draws into one 3D Axes; give ax=<Axes3D>, '
                'or layout="panels" with three Axes'
            )
        axes = [ax]
    else:
        if not many or len(ax) != 3:
            raise InputError(
                'plot_paths: layout="panels" draws into three Axes (3D, top, side); '
                f"give ax=(ax3d, ax_top, ax_side), got {type(ax).__name__}"
            )
        axes = list(ax)
    for i, a in enumerate(axes):
        root_figure(a, "plot_paths")
        want_3d = i == 0
        if (getattr(a, "name", "") == "3d") != want_3d:
            which = "the first Axes" if layout == "panels" else "ax"
            raise InputError(
                f"plot_paths: {which} must be a 3D Axes (fig.add_subplot(projection='3d')), "
                f"got a {a.name!r} Axes"
                if want_3d
                else f"plot_paths: Axes {i} (a 2D view) must be a 2D Axes, got a 3D one"
            )
    return axes


def _panel_figure(shape: tuple[int, int, int], dpi: int):
    """A new figure with the 3D view and the top and side views side by side."""
    X, Y, Z = shape
    # 2D panels as wide as their aspect wants, within bounds
    w_top = float(np.clip(X / Y, 0.6, 1.6))
    w_side = float(np.clip(X / Z, 0.6, 1.8))
    fig = figure((6.6 + 4.6 * (w_top + w_side), 6.6), dpi)
    gs = fig.add_gridspec(
        1,
        3,
        width_ratios=(1.35, w_top, w_side),
        left=0.0,
        right=0.955,
        bottom=0.12,
        top=0.87,
        wspace=0.34,
    )
    axes = [
        fig.add_subplot(gs[0], projection="3d", computed_zorder=False),
        fig.add_subplot(gs[1]),
        fig.add_subplot(gs[2]),
    ]
    return fig, axes


def _draw_obstacles(ax, occ: np.ndarray, max_points: int, elev: float, azim: float) -> None:
    """Obstacles: the camera-facing surface voxels, shaded by height (light = low), roofs
    lighter and one wall side darker than the other (a three-tone relief)."""
    X, Y, Z = occ.shape
    sides = camera_sides(elev, azim)
    cells = subsample(np.argwhere(occ & exposed(occ, sides)), max_points)
    if not len(cells):
        return
    rgba = height_shades(cells[:, 2], Z)
    # the tone of the face a cell shows: roof (z) > x side > y side (the first one exposed)
    tone = np.zeros(len(cells))  # > 0: towards white, < 0: towards black
    done = np.zeros(len(cells), bool)
    for axis, value in ((2, 0.22), (0, 0.0), (1, -0.22)):
        for a, step in sides:
            if a == axis:
                faces = exposed(occ, [(a, step)])[tuple(cells.T)] & ~done
                tone[faces] = value
                done |= faces
    rgb = rgba[:, :3]
    rgb = np.where(tone[:, None] > 0, rgb + (1.0 - rgb) * tone[:, None], rgb * (1 + tone[:, None]))
    rgba[:, :3] = rgb
    n = max(X, Y, Z)
    # a marker about one cell wide in a ~6.5-inch 3D view; a denser cloud is more transparent
    size = float(np.clip(15000.0 / n**1.65, 2.0, 110.0))
    alpha = float(np.clip(0.9 * (3000.0 / len(cells)) ** 0.3, 0.22, 0.75))
    ax.scatter(
        cells[:, 0],
        cells[:, 1],
        cells[:, 2],
        c=rgba,
        marker="s",
        s=size,
        alpha=alpha,
        linewidths=0,
        depthshade=False,
        zorder=1,
    )


def _speed_colorbar(fig, ax, norm) -> None:
    """A colour bar of the speed, inside ``ax`` (a child Axes: the figure gets no new Axes)."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable

    cax = ax.inset_axes((0.955, 0.12, 0.018, 0.42))
    sm = ScalarMappable(norm=norm, cmap=colormaps[SPEED_CMAP])
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label("speed", fontsize=9)
    cb.ax.tick_params(labelsize=8)


def _draw_paths_3d(ax, paths, trajectories, speeds, color, speed_norm) -> list:
    """Paths and trajectories above the obstacles, with a white halo; the legend proxies."""
    from matplotlib.lines import Line2D

    proxies: list = []
    for name, p in paths.items():
        if len(p) == 0:
            proxies.append(
                Line2D([], [], color=color[name], lw=2.5, ls=":", label=f"{name}: no path")
            )
            continue
        paired = name in trajectories and len(trajectories[name]) > 0
        ax.plot(
            p[:, 0],
            p[:, 1],
            p[:, 2],
            **grid_style(name, color[name], len(p), paired),
            zorder=3,
        )
    for name, t in trajectories.items():
        if not len(t):
            continue
        paired = name in paths and len(paths[name]) > 0
        label = f"{name}, smoothed" if paired else name
        if name in speeds:
            from mpl_toolkits.mplot3d.art3d import Line3DCollection

            ax.plot(t[:, 0], t[:, 1], t[:, 2], color="white", lw=5.4, zorder=4)
            seg, s = speed_segments(t, speeds[name])
            lc = Line3DCollection(
                seg, cmap=SPEED_CMAP, norm=speed_norm, linewidths=3.2, zorder=4, capstyle="round"
            )
            lc.set_array(s)
            ax.add_collection3d(lc)
            proxies.append(
                Line2D([], [], color="#cc4778", lw=3.2, label=f"{label} (colour: speed)")
            )
            continue
        ax.plot(
            t[:, 0],
            t[:, 1],
            t[:, 2],
            color=color[name],
            lw=3.0,
            alpha=1.0,
            label=label,
            zorder=4,
            path_effects=halo(3.0),
            solid_capstyle="round",
        )
    return proxies


def _draw_endpoints_3d(ax, ends) -> None:
    for c, col, label in ends:
        ax.scatter(
            [c[0]],
            [c[1]],
            [c[2]],
            s=120,
            color=col,
            edgecolors="black",
            linewidths=1.0,
            depthshade=False,
            label=label,
            zorder=5,
        )


def _frame_3d(ax, occ: np.ndarray, elev: float, azim: float, zoom: float = 1.0) -> None:
    """Limits, aspect, camera and panes of a 3D map picture."""
    X, Y, Z = occ.shape
    ax.set_xlim(-0.5, X - 0.5)
    ax.set_ylim(-0.5, Y - 0.5)
    ax.set_zlim(-0.5, Z - 0.5)
    ax.set_box_aspect((X, Y, Z), zoom=zoom)
    integer_ticks(ax.xaxis, ax.yaxis, ax.zaxis)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.view_init(elev=elev, azim=azim)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((0.97, 0.97, 0.97, 1.0))


#: The 12 edges of a box as pairs of corners, corners numbered by their (x, y, z) bits.
_EDGES = [(a, a | 1 << k) for a in range(8) for k in range(3) if not a >> k & 1]


def _checked_boxes(boxes) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` float64[B, 3] of :func:`plot_paths`' ``boxes``, or one InputError line."""
    try:
        lo, hi = (np.asarray(b, np.float64) for b in boxes)
    except (TypeError, ValueError):
        raise InputError(
            "boxes must be (lo, hi): two arrays of box corners, float[B, 3] each"
        ) from None
    if lo.ndim != 2 or lo.shape[1:] != (3,) or lo.shape != hi.shape:
        raise InputError(
            f"boxes: lo and hi must have one shape (B, 3), got {lo.shape} and {hi.shape}"
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
        raise InputError("boxes: every corner must be finite, with lo <= hi")
    return lo, hi


def _draw_boxes(axes, boxes) -> None:
    """Outline each box of ``boxes = (lo, hi)`` (checked) in the 3D view and, with panels,
    as rectangles in the top (x–y) and side (x–z) views."""
    lo, hi = boxes
    style = {"color": "0.35", "linewidth": 0.6, "alpha": 0.7}
    for a, b in zip(lo, hi, strict=True):
        corners = np.array([[(b if i >> k & 1 else a)[k] for k in range(3)] for i in range(8)])
        for i, j in _EDGES:
            axes[0].plot(*corners[[i, j]].T, **style, zorder=2)
        for ax, (u, v) in zip(axes[1:], [(0, 1), (0, 2)], strict=False):
            ax.plot(
                [a[u], b[u], b[u], a[u], a[u]], [a[v], a[v], b[v], b[v], a[v]], **style, zorder=3
            )
