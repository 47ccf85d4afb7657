"""Tests of tgaco_jax.viz: both plots write valid PNGs of a sensible size; matplotlib stays lazy."""

from __future__ import annotations

import struct
import subprocess
import sys

import numpy as np
import pytest

from tgaco_jax.viz import plot_convergence, plot_paths, surface_voxels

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


def test_plot_paths_writes_a_png(tmp_path):
    """Paths, a trajectory, a failed planner and start/goal markers make one readable PNG."""
    occ = small_map()
    path = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 2, 3], [3, 3, 4], [4, 4, 5], [5, 5, 6]])
    traj = np.array([[0.0, 0.0, 0.0], [1.5, 1.4, 1.6], [3.2, 2.6, 3.4], [5.0, 5.0, 6.0]])
    out = plot_paths(
        occ,
        {"A*": path, "aco": path[::-1], "failed": np.zeros((0, 3), int)},
        tmp_path / "paths.png",
        trajectories={"A*": traj},
        title="test",
    )
    w, h = png_size(out)
    assert (w, h) == (960, 840)
    assert 20_000 < out.stat().st_size < 2_000_000


def test_plot_paths_at_100_cubed_is_fast(tmp_path):
    """A 100³ map with 25% obstacles draws well under the 5 s target."""
    import time

    rng = np.random.default_rng(0)
    occ = rng.random((100, 100, 100)) < 0.25
    path = np.stack([np.arange(100)] * 3, axis=1)
    occ[tuple(path.T)] = False
    t0 = time.perf_counter()
    out = plot_paths(
        occ, {"diagonal": path}, tmp_path / "big.png", start=(0, 0, 0), goal=(99, 99, 99)
    )
    assert time.perf_counter() - t0 < 5.0
    png_size(out)
    assert out.stat().st_size > 50_000


def test_surface_voxels_skip_hidden_interior():
    """Only blocked cells with a free 6-neighbour are drawn; a solid block shows its shell."""
    occ = np.zeros((7, 7, 7), bool)
    occ[1:6, 1:6, 1:6] = True
    s = surface_voxels(occ)
    assert len(s) == 5**3 - 3**3
    assert not any((c == 3).all() for c in s)


def test_plot_convergence_lines_and_bands(tmp_path):
    """1D histories are lines, 2D [n_seeds, n_iters] become mean ± std; inf is a gap."""
    rng = np.random.default_rng(1)
    seeds = np.minimum.accumulate(100 + 20 * rng.random((4, 30)), axis=1)
    seeds[0, :3] = np.inf  # seed 0 found nothing in the first iterations
    one = np.r_[np.inf, np.minimum.accumulate(110 + 20 * rng.random(29))]
    out = plot_convergence(
        {"tgaco": {"best_objective": seeds}, "aco": {"best_objective": one}},
        tmp_path / "conv.png",
        title="convergence",
    )
    w, h = png_size(out)
    assert (w, h) == (900, 552)
    assert 10_000 < out.stat().st_size < 1_000_000


def test_plot_convergence_names_a_missing_key(tmp_path):
    with pytest.raises(ValueError, match="has no 'success_rate'"):
        plot_convergence(
            {"a": {"best_objective": np.ones(3)}}, tmp_path / "x.png", key="success_rate"
        )


def test_importing_the_package_does_not_import_matplotlib():
    """Only a plot call imports matplotlib (STYLE: lazily, in the plotting module only)."""
    code = (
        "import sys, tgaco_jax, tgaco_jax.viz, tgaco_jax.smooth; print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
