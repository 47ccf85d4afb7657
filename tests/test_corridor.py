"""The corridor, the spline inside it and the rounded corners: hand-made corridors (a single
corner, a U-turn in a tube), hypothesis paths on random maps, the convex-hull property and
the turning bound of the rounded corners."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_smooth import SHAPE, N, assert_safe, bfs_path, dense_collides, random_map

from tgaco_jax.smooth import corridor, smooth
from tgaco_jax.smooth.corridor import clearance_window, straight_runs
from tgaco_jax.smooth.rounding import round_corners
from tgaco_jax.smooth.spline import sample_spline, solve_many, spline_problem
from tgaco_jax.smooth.verify import hull_in_corridor, trajectory_metrics


def _box_free(occ, lo, hi) -> bool:
    if np.any(lo < 0) or np.any(hi >= occ.shape):
        return False
    return not occ[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1].any()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), density=st.sampled_from([0.1, 0.2, 0.3]))
def test_boxes_are_free_hold_their_pieces_and_overlap(seed, density):
    occ = random_map(seed, density)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    assume(path is not None)
    cor = corridor(path, occ, margin=0.1)
    assert cor is not None  # a strict path always has one
    assert cor.pieces[0] == 0 and cor.pieces[-1] == len(path) - 1
    for b in range(len(cor.lo)):
        lo, hi = cor.cells_lo[b], cor.cells_hi[b]
        assert _box_free(occ, lo, hi)
        piece = path[cor.pieces[b] : cor.pieces[b + 1] + 1]
        assert np.all(piece >= lo) and np.all(piece <= hi)
        np.testing.assert_allclose(cor.lo[b], lo - 0.4)
        np.testing.assert_allclose(cor.hi[b], hi + 0.4)
    for b in range(len(cor.lo) - 1):  # consecutive boxes share the cell where they meet
        shared = path[cor.pieces[b + 1]]
        for k in (b, b + 1):
            assert np.all(shared >= cor.cells_lo[k]) and np.all(shared <= cor.cells_hi[k])


def test_straight_runs_by_hand():
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0], [4, 2, 0], [4, 3, 0]])
    assert straight_runs(p) == [0, 2, 4, 5]


def _solved(path, occ):
    cor = corridor(path, occ)
    prob = spline_problem(path, cor)
    window = clearance_window(occ, [cor], 1.0)
    weights = [(1.0, 1.0, 1.0), (1 / 64, 1 / 64, 1.0)]
    ctrl, _ = solve_many([prob], window, weights, 1.0, 1.0, 1500)
    return cor, prob, ctrl[0]


def test_a_single_corner_in_free_space():
    """An L in free space: two boxes, a curve inside both (every span's control points in its
    box), at rest at both ends, rounding the corner: turning no more than 90°, shorter."""
    occ = np.zeros(SHAPE, bool)
    path = np.array([(1, y, 4) for y in range(1, 8)] + [(x, 7, 4) for x in range(2, 9)])
    cor, prob, ctrl = _solved(path, occ)
    assert len(cor.lo) == 2
    for c in ctrl:
        assert hull_in_corridor(c, prob.n, prob.spans_box, cor.lo, cor.hi) is None
        np.testing.assert_array_equal(c[:3], np.repeat(path[:1], 3, 0))  # at rest: P0=P1=P2
        np.testing.assert_array_equal(c[prob.n - 3 : prob.n], np.repeat(path[-1:], 3, 0))
        pts = sample_spline(c, prob.n)
        np.testing.assert_array_equal(pts[0], path[0])
        np.testing.assert_array_equal(pts[-1], path[-1])
        assert np.all(np.abs(pts[:, 2] - 4) < 1e-5)  # it stays in the corner's plane
    r = smooth(path, occ)
    assert r.smoothed and r.extras["curve"] == "spline"
    assert_safe(r, occ)
    assert r.after["total_turning_deg"] <= 90.0 + 1e-6
    assert r.after["length"] < r.before["length"]


def test_a_u_turn_in_a_tube():
    """A U in a one-cell tube (walls everywhere else): the curve stays in the tube."""
    occ = np.ones(SHAPE, bool)
    cells = [(x, 2, 4) for x in range(1, 8)] + [(7, 3, 4)] + [(x, 4, 4) for x in range(7, 0, -1)]
    for c in cells:
        occ[c] = False
    path = np.array(cells)
    r = smooth(path, occ)
    assert r.smoothed and r.collision_free
    assert not dense_collides(occ, r.trajectory)
    assert_safe(r, occ)
    assert r.after["total_turning_deg"] <= 180.0 + 1e-6


@pytest.mark.parametrize("seed", [0, 4, 9])
def test_rounded_corners_turn_exactly_as_much_and_join_smoothly(seed):
    occ = random_map(seed, 0.2)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    pts, ts = round_corners(path, occ)
    assert len(ts) == len(straight_runs(path)) - 2 and min(ts) >= 0.49
    assert not dense_collides(occ, pts)
    turning = trajectory_metrics(pts)["total_turning_deg"]
    grid = trajectory_metrics(path.astype(float))["total_turning_deg"]
    # each arc turns by its corner's angle; where two arcs meet with no straight piece
    # between (in 3D, in two planes) the chords cut the join a little: never more in total
    assert 0.98 * grid <= turning <= grid + 1e-9
    # no kink: successive chords turn by a few degrees at most
    s = np.diff(pts, axis=0)
    s = s[np.linalg.norm(s, axis=1) > 1e-12]
    cos = np.einsum("ij,ij->i", s[:-1], s[1:]) / (
        np.linalg.norm(s[:-1], axis=1) * np.linalg.norm(s[1:], axis=1)
    )
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 12.0


def test_far_from_the_origin_the_spline_still_fits_its_boxes():
    """The solver works in float32 in its window's own coordinates and the bounds are applied
    again in float64: at x = 1000 a curve on a box face is still in its box (in the map's
    float32 coordinates it would round out of it by 2e-5)."""
    x0 = 1000
    occ = np.zeros((x0 + 20, 8, 3), bool)
    path = np.array(
        [(x, 1, 1) for x in range(x0, x0 + 11)] + [(x0 + 10, y, 1) for y in range(2, 7)]
    )
    r = smooth(path, occ)
    assert r.smoothed and r.extras["curve"] == "spline"
    assert_safe(r, occ)
