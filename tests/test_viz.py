"""Tests of tgaco_jax.viz and tgaco_jax.viz.html: every plot returns its Figure, draws into a
given Axes, writes a file only when asked; the panel layout, the speed colouring, the HTML
view (plotly, optional) and its missing-plotly message; bad input is one clear InputError;
matplotlib stays lazy."""

from __future__ import annotations

import struct
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from tgaco_jax.errors import InputError
from tgaco_jax.viz import (
    facing_voxels,
    plot_convergence,
    plot_paths,
    plot_speed,
    plot_tune,
    surface_voxels,
    write_html,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path) -> tuple[int, int]:
    """Width and height from the IHDR chunk, after checking the PNG signature."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    assert data.rstrip(b"\x00").endswith(b"IEND\xaeB`\x82")
    return w, h


def small_map() -> np.ndarray:
    occ = np.zeros((12, 10, 8), bool)
    occ[4:7, 2:8, :5] = True
    occ[9, :, 3:] = True
    return occ


PATH = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 2, 3], [3, 3, 4], [4, 4, 5], [5, 5, 6]])
TRAJ = np.array([[0.0, 0.0, 0.0], [1.5, 1.4, 1.6], [3.2, 2.6, 3.4], [5.0, 5.0, 6.0]])


def new_figure():
    from matplotlib.figure import Figure

    return Figure(figsize=(6, 5), dpi=60)


def histories():
    rng = np.random.default_rng(1)
    seeds = np.minimum.accumulate(100 + 20 * rng.random((4, 30)), axis=1)
    seeds[0, :3] = np.inf  # seed 0 found nothing in the first iterations
    one = np.r_[np.inf, np.minimum.accumulate(110 + 20 * rng.random(29))]
    return {"tgaco": {"best_objective": seeds}, "aco": {"best_objective": one}}


def fake_tune():
    """The parts of a TuneResult that plot_tune reads."""
    h = [
        {
            "step": i,
            "fitness": 1.5 - 0.1 * i,
            "candidates_mean": 1.6 - 0.1 * i,
            "candidates_best": 1.3 - 0.1 * i,
            "params": {"alpha": 1.0 + 0.1 * i, "rho": 0.3},
        }
        for i in range(4)
    ]
    spec = SimpleNamespace(name="fake", space=SimpleNamespace(names=("alpha", "rho")))
    report = [{"maps": "train", "method": "tuned", "score_mean": 1.0}]
    return SimpleNamespace(history=h, spec=spec, report=report, tuned={"alpha": 1.4, "rho": 0.3})


# ------------------------------------------------------------------ plot_paths


def test_plot_paths_writes_a_png_and_returns_the_figure(tmp_path):
    """Paths, a trajectory, a failed planner and start/goal markers make one readable PNG;
    the call form of the CLI (occupancy, paths, file, ...) keeps working."""
    from matplotlib.figure import Figure

    occ = small_map()
    f = tmp_path / "paths.png"
    fig = plot_paths(
        occ,
        {"A*": PATH, "aco": PATH[::-1], "failed": np.zeros((0, 3), int)},
        f,
        trajectories={"A*": TRAJ},
        title="test",
    )
    assert isinstance(fig, Figure)
    w, h = png_size(f)
    assert (w, h) == (960, 840)
    assert 20_000 < f.stat().st_size < 2_000_000
    labels = fig.axes[0].get_legend().get_texts()
    names = [t.get_text() for t in labels]
    # the grid path under its smoothed trajectory is in the legend, and so is the smoothed one
    assert "A*, grid path" in names and "A*, smoothed" in names
    assert "failed: no path" in names and "aco" in names


def test_plot_paths_grid_path_stays_visible_under_its_trajectory():
    """The paired grid path: thin, dashed, a marker per cell; the trajectory solid, thicker,
    on top."""
    fig = plot_paths(small_map(), {"a": PATH}, trajectories={"a": TRAJ})
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    grid, smooth = lines["a, grid path"], lines["a, smoothed"]
    assert grid.get_linestyle() == "--" and grid.get_marker() == "o"
    assert smooth.get_linestyle() == "-"
    assert smooth.get_linewidth() > 2 * grid.get_linewidth()
    assert smooth.get_zorder() > grid.get_zorder()
    assert grid.get_color() == smooth.get_color()


def test_plot_paths_file_none_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fig = plot_paths(small_map(), {"a": PATH})
    assert fig is not None and list(tmp_path.iterdir()) == []
    fig = plot_paths(small_map(), {"a": PATH}, None, layout="panels")
    assert list(tmp_path.iterdir()) == []


def test_plot_paths_draws_into_a_given_3d_axes():
    """ax=: the figure returned is the Axes' own; no other Axes is added."""
    fig = new_figure()
    ax = fig.add_subplot(projection="3d")
    out = plot_paths(small_map(), {"a": PATH}, trajectories={"a": TRAJ}, ax=ax, view=(60, 10))
    assert out is fig
    assert fig.axes == [ax]
    assert len(ax.get_lines()) >= 2 and ax.get_legend() is not None
    assert (ax.elev, ax.azim) == (60, 10)


def test_plot_paths_panels_have_three_axes(tmp_path):
    """layout="panels": the 3D view, the top view (x–y) and the side view (x–z)."""
    f = tmp_path / "panels.png"
    fig = plot_paths(small_map(), {"a": PATH}, f, trajectories={"a": TRAJ}, layout="panels")
    assert len(fig.axes) == 3
    ax3, top, side = fig.axes
    assert ax3.name == "3d" and top.name == side.name == "rectilinear"
    assert (top.get_xlabel(), top.get_ylabel()) == ("x", "y")
    assert (side.get_xlabel(), side.get_ylabel()) == ("x", "z")
    # both 2D views hold the path (x–y and x–z projections)
    xy = next(ln for ln in top.get_lines() if ln.get_label() == "a, grid path")
    assert np.array_equal(xy.get_xydata(), PATH[:, [0, 1]])
    xz = next(ln for ln in side.get_lines() if ln.get_label() == "a, grid path")
    assert np.array_equal(xz.get_xydata(), PATH[:, [0, 2]])
    png_size(f)


def test_plot_paths_draws_boxes_in_every_view():
    """boxes=(lo, hi): 12 edges a box in 3D, its rectangle in the top (x–y) and side (x–z)
    views; mismatched corners are refused."""
    lo, hi = (
        np.array([[0.0, 1.0, 2.0], [3.0, 3.0, 0.0]]),
        np.array([[2.0, 4.0, 3.0], [5.0, 6.0, 1.0]]),
    )
    bare = plot_paths(small_map(), {"a": PATH}, layout="panels")
    fig = plot_paths(small_map(), {"a": PATH}, layout="panels", boxes=(lo, hi))
    counts = [
        len(a.get_lines()) - len(b.get_lines()) for a, b in zip(fig.axes, bare.axes, strict=True)
    ]
    assert counts == [24, 2, 2]
    top = fig.axes[1].get_lines()
    rect = np.array([[0, 1], [2, 1], [2, 4], [0, 4], [0, 1]], float)
    assert any(np.array_equal(ln.get_xydata(), rect) for ln in top)
    with pytest.raises(InputError, match="one shape"):
        plot_paths(small_map(), {"a": PATH}, boxes=(lo, hi[:1]))
    with pytest.raises(InputError, match="two arrays"):
        plot_paths(small_map(), {"a": PATH}, boxes=(lo,))
    with pytest.raises(InputError, match="lo <= hi"):
        plot_paths(small_map(), {"a": PATH}, boxes=(hi, lo))


def test_plot_paths_panels_into_given_axes():
    fig = new_figure()
    axes = (fig.add_subplot(131, projection="3d"), fig.add_subplot(132), fig.add_subplot(133))
    assert plot_paths(small_map(), {"a": PATH}, layout="panels", ax=axes) is fig
    assert fig.axes == list(axes)


def test_side_view_shows_a_hole_in_a_wall():
    """A wall across x seen edge-on is black all along y except where its hole is."""
    occ = np.zeros((9, 9, 9), bool)
    occ[4] = True
    occ[4, 3:5, 6:8] = False  # a hole at y 3-4, z 6-7
    fig = plot_paths(occ, {}, layout="panels")
    side = fig.axes[2]
    solid = np.ma.getdata(side.get_images()[-1].get_array())  # [z, x]
    mask = ~np.ma.getmaskarray(side.get_images()[-1].get_array())
    assert mask[:, 4].tolist() == [True] * 6 + [False] * 2 + [True]
    assert solid[0, 4] == 1.0 and not mask[:, 3].any()


def test_plot_paths_speeds_colour_the_trajectory():
    """speeds: the trajectory becomes a collection coloured by speed, with a colour bar
    inside the Axes (no extra figure Axes)."""
    speed = np.array([0.0, 1.0, 2.0, 1.5])
    fig = plot_paths(small_map(), {"a": PATH}, trajectories={"a": TRAJ}, speeds={"a": speed})
    ax = fig.axes[0]
    assert len(fig.axes) == 1 and len(ax.child_axes) == 1
    coll = [c for c in ax.collections if c.get_array() is not None and len(c.get_array()) == 3]
    assert coll and np.allclose(coll[0].get_array(), [0.5, 1.5, 1.75])
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "a, smoothed (colour: speed)" in names


def test_plot_paths_at_100_cubed_is_fast(tmp_path):
    """A 100³ map with 25% obstacles draws well under the 5 s target."""
    import time

    rng = np.random.default_rng(0)
    occ = rng.random((100, 100, 100)) < 0.25
    path = np.stack([np.arange(100)] * 3, axis=1)
    occ[tuple(path.T)] = False
    f = tmp_path / "big.png"
    t0 = time.perf_counter()
    plot_paths(occ, {"diagonal": path}, f, start=(0, 0, 0), goal=(99, 99, 99))
    assert time.perf_counter() - t0 < 5.0
    png_size(f)
    assert f.stat().st_size > 50_000


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"paths": [PATH]}, "paths must be a mapping"),
        ({"paths": {"a": PATH[:, :2]}}, r"path 'a': expected an array of shape \(K, 3\)"),
        ({"paths": {"a": PATH + 20}}, "path 'a': point 0 .* lies outside the 12×10×8 map"),
        ({"paths": {"a": [[0, 0, np.nan]]}}, "path 'a': has a non-finite coordinate"),
        ({"layout": "grid"}, "layout must be one of 3d, panels"),
        ({"view": (30,)}, r"view must be \(elevation, azimuth\)"),
        ({"view": (120, 0)}, r"elevation must be in \[-90, 90\]"),
        ({"speeds": {"b": [1.0]}}, "speeds 'b': no trajectory of that name"),
        (
            {"trajectories": {"a": TRAJ}, "speeds": {"a": [1.0, 2.0]}},
            "2 values for a trajectory of 4",
        ),
        ({"trajectories": {"a": TRAJ}, "speeds": {"a": [1, -1, 1, 1]}}, "finite and >= 0"),
        ({"file": "paths.jpg"}, "unknown picture format '.jpg'"),
        ({"max_obstacle_points": -1}, "max_obstacle_points must be >= 0"),
    ],
)
def test_plot_paths_bad_input(kwargs, match):
    args = {"paths": {"a": PATH}, **kwargs}
    with pytest.raises(InputError, match=match):
        plot_paths(small_map(), **args)


def test_plot_paths_wrong_axes():
    fig = new_figure()
    flat = fig.add_subplot(121)
    with pytest.raises(InputError, match="ax must be a 3D Axes"):
        plot_paths(small_map(), {"a": PATH}, ax=flat)
    with pytest.raises(InputError, match="three Axes"):
        plot_paths(small_map(), {"a": PATH}, ax=flat, layout="panels")
    with pytest.raises(InputError, match="ax must be a matplotlib Axes"):
        plot_paths(small_map(), {"a": PATH}, ax="axes")


def test_surface_voxels_skip_hidden_interior():
    """Only blocked cells with a free 6-neighbour are drawn; a solid block shows its shell."""
    occ = np.zeros((7, 7, 7), bool)
    occ[1:6, 1:6, 1:6] = True
    s = surface_voxels(occ)
    assert len(s) == 5**3 - 3**3
    assert not any((c == 3).all() for c in s)


def test_facing_voxels_are_the_sides_the_camera_sees():
    """From straight above only the roof shows; from the default camera three sides do."""
    occ = np.zeros((7, 7, 7), bool)
    occ[1:6, 1:6, 1:6] = True
    roof = facing_voxels(occ, view=(90, 0))
    assert len(roof) == 25 and (roof[:, 2] == 5).all()
    three = facing_voxels(occ)  # elev 24, azim -58: the +x, -y and +z sides
    assert len(three) == 5**3 - 4**3
    assert set(map(tuple, three)) <= set(map(tuple, surface_voxels(occ)))


# ------------------------------------------------------------------ convergence


def test_plot_convergence_lines_and_bands(tmp_path):
    """1D histories are lines, 2D [n_seeds, n_iters] become mean ± std; inf is a gap."""
    f = tmp_path / "conv.png"
    fig = plot_convergence(histories(), f, title="convergence")
    w, h = png_size(f)
    assert (w, h) == (900, 552)
    assert 10_000 < f.stat().st_size < 1_000_000
    assert len(fig.axes) == 1


def test_plot_convergence_best_so_far_never_rises():
    """A mean over whichever seeds have succeeded rises when a worse seed joins; the
    best-so-far mean is over a fixed set of seeds (and the median counts ∞), so neither rises."""
    a = np.full((3, 10), np.inf)
    a[0, 0:] = 10.0
    a[1, 5:] = 20.0  # joins late, worse
    a[0, 7:] = 9.0
    for stat in ("mean", "median"):
        fig = plot_convergence({"x": {"f": a}}, key="f", best_so_far=True, stat=stat)
        line = fig.axes[0].get_lines()[0]
        y = np.asarray(line.get_ydata(), float)
        y = y[np.isfinite(y)]
        assert len(y) and (np.diff(y) <= 0).all(), stat
        if stat == "mean":
            # seeds 0 and 1 (seed 2 never succeeds), from iteration 6
            assert np.isnan(line.get_ydata()[:5]).all() and y[0] == 15.0
            assert "mean ± std of 2/3 seeds, from iteration 6" in line.get_label()


def test_plot_convergence_clip_keeps_the_band_in_bounds():
    """clip=(0, 1): the ±std band of a rate stays in [0, 1]."""
    rate = np.array([[0.0, 0.5, 1.0, 1.0], [0.0, 0.1, 0.9, 1.0], [0.1, 0.9, 1.0, 1.0]])
    fig = plot_convergence({"r": {"success_rate": rate}}, key="success_rate", clip=(0, 1))
    band = fig.axes[0].collections[0]
    verts = np.concatenate([p.vertices for p in band.get_paths()])
    assert verts[:, 1].min() >= 0.0 and verts[:, 1].max() <= 1.0


def test_plot_convergence_curves_are_distinguishable():
    """Curves on top of each other differ in line style and marker."""
    same = {"best_objective": np.ones((2, 20))}
    fig = plot_convergence({"a": same, "b": same, "c": same})
    lines = fig.axes[0].get_lines()
    assert len({ln.get_linestyle() for ln in lines}) == 3
    assert len({ln.get_marker() for ln in lines}) == 3


def test_plot_convergence_into_a_given_axes(tmp_path):
    fig = new_figure()
    ax = fig.add_subplot(121)
    assert plot_convergence(histories(), ax=ax) is fig
    assert fig.axes == [ax] and len(ax.get_lines()) == 2


def test_plot_convergence_names_a_missing_key(tmp_path):
    with pytest.raises(ValueError, match="has no 'success_rate'"):
        plot_convergence(
            {"a": {"best_objective": np.ones(3)}}, tmp_path / "x.png", key="success_rate"
        )
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"stat": "mode"}, "stat must be 'mean' or 'median'"),
        ({"clip": (1, 0)}, "clip: low must be below high"),
        ({"histories": {}}, "no histories given"),
        ({"histories": {"a": {"best_objective": np.ones((2, 2, 2))}}}, "must be 1D"),
    ],
)
def test_plot_convergence_bad_input(kwargs, match):
    args = {"histories": histories(), **kwargs}
    with pytest.raises(InputError, match=match):
        plot_convergence(**args)


# ------------------------------------------------------------------ tune, speed


def test_plot_tune_returns_the_figure_and_draws_into_a_given_axes(tmp_path):
    f = tmp_path / "tune.png"
    fig = plot_tune(fake_tune(), f)
    assert len(fig.axes) == 1 + 2 and png_size(f)
    own = new_figure()
    ax = own.add_subplot()
    assert plot_tune(fake_tune(), ax=ax) is own and own.axes == [ax]
    with pytest.raises(InputError, match="no steps yet"):
        plot_tune(SimpleNamespace(history=[]))


def test_plot_speed(tmp_path):
    t = np.linspace(0.0, 4.0, 50)
    v = 2.0 + np.sin(t)
    f = tmp_path / "speed.png"
    fig = plot_speed(t, v, f, limit=3.5, title="speed")
    png_size(f)
    ax = fig.axes[0]
    assert ax.get_ylim()[1] >= 3.5 and ax.get_xlim() == (0.0, 4.0)
    own = new_figure()
    assert plot_speed(t, v, ax=own.add_subplot()) is own and len(own.axes) == 1
    with pytest.raises(InputError, match="t has 50 values, speed 3"):
        plot_speed(t, v[:3])
    with pytest.raises(InputError, match="t must be non-decreasing"):
        plot_speed(t[::-1], v)


# ------------------------------------------------------------------ HTML


def _array(v) -> np.ndarray:
    """A plotly JSON array: a list, or a typed array ``{"dtype", "bdata"}`` (base64)."""
    import base64

    if isinstance(v, dict):
        return np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"])
    return np.asarray(v)


def test_write_html_holds_the_paths(tmp_path):
    """The HTML view is one self-contained file with the map, the path and its trajectory."""
    pytest.importorskip("plotly", reason="plotly (the optional extra 'viz') is not installed")
    import json

    f = tmp_path / "view.html"
    out = write_html(
        small_map(),
        {"A*": PATH, "failed": np.zeros((0, 3), int)},
        f,
        trajectories={"A*": TRAJ},
        speeds={"A*": [0.0, 1.0, 2.0, 1.0]},
        title="html test",
    )
    assert out == f
    html = f.read_text()
    assert "<html>" in html[:100].lower() and "html test" in html
    assert "plotly.js" in html and len(html) > 1_000_000  # plotly.js inside: opens offline
    # the traces: obstacles, the grid path (coordinates as written), the trajectory, start, goal
    start = html.rindex("Plotly.newPlot(")
    start = html.index("[", html.index(",", start))
    data, _ = json.JSONDecoder().raw_decode(html[start:])
    names = [d["name"] for d in data]
    assert "A*, grid path" in names and "A*, smoothed (colour: speed)" in names
    assert "failed: no path" in names and any(n.startswith("obstacles") for n in names)
    grid = data[names.index("A*, grid path")]
    assert [grid["x"], grid["y"], grid["z"]] == PATH.T.tolist()  # the cells, as written
    smooth = data[names.index("A*, smoothed (colour: speed)")]
    assert np.allclose(np.c_[_array(smooth["x"]), _array(smooth["y"]), _array(smooth["z"])], TRAJ)
    small = write_html(small_map(), {"A*": PATH}, tmp_path / "cdn.html", include_plotlyjs="cdn")
    assert small.stat().st_size < 200_000 and "cdn.plot.ly" in small.read_text()


def test_write_html_without_plotly_says_how_to_install(tmp_path, monkeypatch):
    """A missing plotly is one InputError naming the extra to install; nothing is written."""
    monkeypatch.setitem(sys.modules, "plotly", None)  # `import plotly...` raises ImportError
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)
    f = tmp_path / "view.html"
    with pytest.raises(InputError, match=r'pip install "tgaco-jax\[viz\]"') as e:
        write_html(small_map(), {"a": PATH}, f)
    assert "\n" not in str(e.value)
    assert not f.exists()


def test_write_html_bad_input(tmp_path):
    with pytest.raises(InputError, match="must be written to a .html file"):
        write_html(small_map(), {"a": PATH}, tmp_path / "view.png")
    with pytest.raises(InputError, match="include_plotlyjs must be True or 'cdn'"):
        write_html(small_map(), {"a": PATH}, tmp_path / "v.html", include_plotlyjs="inline")
    pytest.importorskip("plotly", reason="plotly (the optional extra 'viz') is not installed")
    with pytest.raises(InputError, match="lies outside"):
        write_html(small_map(), {"a": PATH + 50}, tmp_path / "v.html")


# ------------------------------------------------------------------ laziness


def test_importing_the_package_does_not_import_matplotlib():
    """Only a plot call imports matplotlib (STYLE: lazily, in the plotting module only);
    plotly is imported only by an HTML view."""
    code = (
        "import sys, tgaco_jax, tgaco_jax.viz, tgaco_jax.viz.html, tgaco_jax.smooth; "
        "print('matplotlib' in sys.modules, 'plotly' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False False"
