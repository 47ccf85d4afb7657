"""Tests of tgaco_jax.smooth: smoothed trajectories are verified, never turn more, and fail loudly.

Every map here is 10×10×10 and most paths fit one spline bucket and clearance window, so the
solver compiles a few times for the whole file. Grid paths come from a small BFS over ``world.legal_move_mask``
(independent of the project's planners).
"""

from __future__ import annotations

import collections
import itertools
import json

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tgaco_jax.metrics import check_path
from tgaco_jax.smooth import (
    check_trajectory,
    corridor,
    smooth,
    smooth_many,
    trajectory_metrics,
    write_trajectory_csv,
)
from tgaco_jax.world import MOVES, corner_offsets, legal_move_mask

N = 10  # every map of this file is N×N×N
SHAPE = (N, N, N)


# ---------------------------------------------------------------------------------------
# Independent helpers (no project code beyond the legal-move mask)
# ---------------------------------------------------------------------------------------


def bfs_path(occ: np.ndarray, start, goal, rule: str = "strict") -> np.ndarray | None:
    """A fewest-steps grid path (26 moves, legal under ``rule``), or None."""
    legal = legal_move_mask(occ, rule)
    start, goal = tuple(start), tuple(goal)
    prev = {start: None}
    queue = collections.deque([start])
    while queue:
        c = queue.popleft()
        if c == goal:
            break
        bits = int(legal[c])
        for m, d in enumerate(MOVES):
            if bits >> m & 1:
                n = (c[0] + int(d[0]), c[1] + int(d[1]), c[2] + int(d[2]))
                if n not in prev:
                    prev[n] = c
                    queue.append(n)
    if goal not in prev:
        return None
    out = [goal]
    while prev[out[-1]] is not None:
        out.append(prev[out[-1]])
    return np.array(out[::-1], dtype=np.int64)


_NEIGHBOURS = np.array(list(itertools.product((-1, 0, 1), repeat=3)))  # (27, 3)


def dense_collides(occ: np.ndarray, traj: np.ndarray, spacing: float = 0.01) -> bool:
    """Independent check: does any sample lie in a closed blocked unit cube or off the map?"""
    pts = [traj[:1]]
    for a, b in zip(traj[:-1], traj[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        pts.append(a + t * (b - a))
    p = np.concatenate(pts)  # (S, 3)
    if np.any(p <= -0.5) or np.any(p >= np.array(occ.shape) - 0.5):
        return True
    cells = np.round(p).astype(int)[:, None, :] + _NEIGHBOURS[None]  # (S, 27, 3)
    inside = np.all((cells >= 0) & (cells < np.array(occ.shape)), axis=-1)
    c = np.clip(cells, 0, np.array(occ.shape) - 1)
    blocked = np.where(inside, occ[c[..., 0], c[..., 1], c[..., 2]], True)
    touch = np.all(np.abs(p[:, None, :] - cells) <= 0.5, axis=-1)
    return bool(np.any(blocked & touch))


def total_turning_deg(traj: np.ndarray) -> float:
    s = np.diff(traj, axis=0)
    s = s[np.linalg.norm(s, axis=1) > 0]
    a, b = s[:-1], s[1:]
    cos = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).sum())


def random_map(seed: int, density: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    occ = rng.random(SHAPE) < density
    occ[:2, :2, :2] = False
    occ[-2:, -2:, -2:] = False
    return occ


def assert_safe(result, occ: np.ndarray) -> None:
    """The invariants every result must keep."""
    t = result.trajectory
    assert t.ndim == 2 and t.shape[1] == 3
    np.testing.assert_array_equal(t[0], result.grid_path[0])
    np.testing.assert_array_equal(t[-1], result.grid_path[-1])
    if result.collision_free:
        assert not dense_collides(occ, t)
    # never more turning than the grid path (1e-9 degrees: float rounding of the sum)
    assert result.after["total_turning_deg"] <= result.before["total_turning_deg"] + 1e-9
    assert total_turning_deg(t) <= total_turning_deg(result.grid_path.astype(float)) + 1e-6
    if not result.smoothed:
        np.testing.assert_array_equal(t, result.grid_path.astype(float))


# ---------------------------------------------------------------------------------------
# The safety guarantee and the invariants, on random maps
# ---------------------------------------------------------------------------------------


@settings(max_examples=20)
@given(seed=st.integers(0, 2**31 - 1), density=st.sampled_from([0.15, 0.25, 0.35]))
def test_smoothed_trajectory_never_collides_and_never_turns_more(seed, density):
    """On random maps, a returned trajectory is clear (independent dense check) and turns less."""
    occ = random_map(seed, density)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    assume(path is not None)
    r = smooth(path, occ)
    assert r.collision_free  # strict grid paths are always clear, so some answer is
    assert_safe(r, occ)


def test_random_maps_are_usually_smoothed():
    """Smoothing is not a no-op: on most random maps the optimised polyline is used."""
    used = tried = 0
    for seed in range(12):
        occ = random_map(seed, 0.25)
        path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
        if path is None:
            continue
        r = smooth(path, occ)
        assert_safe(r, occ)
        tried += 1
        used += r.smoothed
        if r.smoothed and r.extras["curve"] == "spline":  # a rounded one turns as much
            assert r.after["total_turning_deg"] < r.before["total_turning_deg"]
    assert tried >= 6 and used >= tried - 1


# ---------------------------------------------------------------------------------------
# Hand-made cases
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("step", [(1, 0, 0), (0, 1, 1), (1, 1, 1), (1, -1, 0)])
@pytest.mark.parametrize("walled", [False, True])
def test_straight_free_path_stays_straight_and_no_longer(step, walled):
    """A straight collision-free grid path comes back straight and not longer."""
    occ = np.zeros(SHAPE, bool)
    d = np.array(step)
    start = np.where(d < 0, N - 2, 1)
    path = np.array([start + k * d for k in range(7)])
    if walled:  # block every neighbour of the line that the strict rule does not need
        keep = {tuple(c) for c in path}
        for c in path[:-1]:
            keep |= {tuple(c + np.array(e)) for e in corner_offsets(d, "strict")}
        for c in path:
            for e in MOVES:
                n = c + e
                if np.all((n >= 0) & (n < N)) and tuple(n) not in keep:
                    occ[tuple(n)] = True
        assert occ.sum() > 0 and check_path(path, occ) is None
    r = smooth(path, occ)
    assert r.collision_free
    t = r.trajectory
    cross = np.cross(t - t[0], t[-1] - t[0])
    assert np.abs(cross).max() <= 1e-12
    assert r.after["length"] <= r.before["length"] + 1e-12
    assert r.after["total_turning_deg"] == 0.0
    assert r.compile_s == 0.0  # a straight path needs no optimiser


def test_staircase_becomes_straighter_and_shorter():
    """A zig-zag grid path in free space is smoothed into a shorter, much straighter line."""
    occ = np.zeros(SHAPE, bool)
    cells = [(1, 1, 4)]
    for k in range(12):
        x, y, z = cells[-1]
        cells.append((x + 1, y, z) if k % 2 == 0 else (x, y + 1, z))
    path = np.array(cells)
    r = smooth(path, occ)
    assert r.smoothed and r.collision_free
    assert_safe(r, occ)
    assert r.after["length"] < r.before["length"]
    assert r.after["total_turning_deg"] < 0.2 * r.before["total_turning_deg"]
    assert r.after["max_curvature"] < r.before["max_curvature"]


def test_metrics_of_a_grid_path_are_hand_checked():
    """Length, turning and discrete curvature of an L-shaped path, by hand."""
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [3, 2, 0]], float)
    m = trajectory_metrics(p)
    assert m["length"] == pytest.approx(3 + np.sqrt(2))
    assert m["total_turning_deg"] == pytest.approx(90 + 45)
    # 90° over segments 1 and 1; 45° over 1 and √2
    assert m["max_curvature"] == pytest.approx(max(np.pi / 2, (np.pi / 4) / ((1 + np.sqrt(2)) / 2)))
    straight = np.array([[0, 0, 0], [1, 1, 0], [2, 2, 0]], float)
    assert trajectory_metrics(straight)["total_turning_deg"] == 0.0  # exact, no acos noise


def test_a_path_that_grazes_a_cube_has_no_corridor_and_is_returned_as_it_is():
    """Under 'sides' a 3D diagonal step may touch a blocked cube's edge: no free box holds the
    step, so there is no corridor; the grid path comes back, and the message says why."""
    occ = np.zeros(SHAPE, bool)
    occ[3, 3, 2] = True  # edge neighbour of the step (2,2,2) -> (3,3,3)
    path = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 3, 3], [5, 3, 3]])
    assert check_trajectory(path.astype(float), occ) is not None
    with pytest.raises(ValueError, match="cuts the corner"):
        smooth(path, occ)  # illegal under the default strict rule
    r = smooth(path, occ, rule="sides")
    assert not r.smoothed and not r.collision_free
    assert "no corridor" in r.message and "returned the grid path" in r.message
    np.testing.assert_array_equal(r.trajectory, path.astype(float))
    assert corridor(path, occ) is None


def test_paths_of_one_size_share_one_compilation():
    """Two paths of the same spline bucket and clearance window compile once; the weights
    are data."""
    occ = random_map(3, 0.2)
    p1 = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    p2 = bfs_path(occ, (0, 0, 1), (N - 1, N - 2, N - 1))
    smooth(p1, occ)
    r2 = smooth(p2, occ, w_curvature=0.3, w_clearance=2.0)
    assert r2.compile_s == 0.0 and r2.smoothed
    assert_safe(r2, occ)


def test_smooth_many_is_one_call_and_gives_what_smooth_gives():
    """A batch of paths on one map: one compiled solve, each result verified, and each
    curve the one smooth() returns for its path alone (up to float32 rounding)."""
    occ = random_map(11, 0.2)
    paths = [
        p
        for s, g in [((0, 0, 0), (9, 9, 9)), ((0, 1, 0), (9, 9, 8)), ((1, 0, 0), (8, 9, 9))]
        if (p := bfs_path(occ, s, g)) is not None
    ]
    assert len(paths) >= 2
    many = smooth_many(paths, occ)
    assert len(many) == len(paths)
    for p, r in zip(paths, many, strict=True):
        assert_safe(r, occ)
        one = smooth(p, occ)
        assert one.smoothed == r.smoothed
        if one.trajectory.shape == r.trajectory.shape:
            np.testing.assert_allclose(one.trajectory, r.trajectory, atol=1e-3)
    assert smooth_many([], occ) == []


# ---------------------------------------------------------------------------------------
# check_trajectory: exact, closed cubes, the map's box
# ---------------------------------------------------------------------------------------


def test_check_trajectory_closed_cubes_and_exactness():
    """Touching a cube counts; a near miss does not; a tiny corner clip is caught exactly."""
    occ = np.zeros(SHAPE, bool)
    occ[5, 5, 5] = True
    touch = np.array([[4.0, 4.5, 5.0], [6.0, 4.5, 5.0]])  # runs along the face y = 4.5
    assert check_trajectory(touch, occ) is not None
    miss = touch - [0, 1e-6, 0]
    assert check_trajectory(miss, occ) is None
    # clips the edge x = 4.5, y = 4.5 by 1e-4 only, between far-apart vertices: dense
    # sampling at 0.02 could miss it, the slab test does not
    clip = np.array([[1.0, 8.0 + 1e-4, 5.0], [8.0, 1.0 + 1e-4, 5.0]])  # x + y = 9 + 1e-4
    assert check_trajectory(clip, occ) is not None
    assert check_trajectory(clip - [0, 2e-4, 0], occ) is None  # x + y = 9 - 1e-4: a miss


def test_check_trajectory_off_the_map_is_a_collision():
    """Cells outside the map are blocked cubes too."""
    occ = np.zeros(SHAPE, bool)
    assert check_trajectory(np.array([[0.0, 0.0, 0.0], [0.0, -0.5, 0.0]]), occ) is not None
    assert check_trajectory(np.array([[0.0, 0.0, 0.0], [0.0, -0.49, 0.0]]), occ) is None
    assert check_trajectory(np.array([[9.0, 9.0, 9.0], [9.6, 9.0, 9.0]]), occ) is not None


# ---------------------------------------------------------------------------------------
# Bad input: one clear line each
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "path, match",
    [
        (np.zeros((4, 2), int), r"shape \(K, 3\)"),
        (np.zeros((2, 3, 1), int), r"shape \(K, 3\)"),
        (np.array([[0, 0, 0], [0.5, 0, 0]]), "integer cell coordinates"),
        (np.array([[0, 0, 0], [1, 0, 0]], bool), "integer cell coordinates"),
        (np.array([[0, 0, 0]]), "at least 2 cells"),
        (np.array([[0, 0, 0], [2, 0, 0]]), "not one of the 26 moves"),
        (np.array([[0, 0, 0], [0, 0, 0]]), "not one of the 26 moves"),
        (np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]), "blocked"),
        (np.array([[0, 0, 0], [-1, 0, 0]]), "outside the map"),
        (np.array([[5, 4, 4], [6, 5, 4]]), "cuts the corner"),
    ],
)
def test_invalid_path_gets_one_clear_line(path, match):
    """Every kind of bad path raises ValueError with one specific line."""
    occ = np.zeros(SHAPE, bool)
    occ[3, 0, 0] = True
    occ[6, 4, 4] = True
    with pytest.raises(ValueError, match=match) as e:
        smooth(path, occ)
    assert "\n" not in str(e.value)


def test_bad_options_are_refused():
    occ = np.zeros(SHAPE, bool)
    path = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0]])
    with pytest.raises(ValueError, match="margin"):
        smooth(path, occ, margin=0.5)
    with pytest.raises(ValueError, match="grow"):
        smooth(path, occ, grow=-1)
    with pytest.raises(ValueError, match="spans_per_cell"):
        smooth(path, occ, spans_per_cell=0)
    with pytest.raises(ValueError, match="cannot both be 0"):
        smooth(path, occ, w_length=0.0, w_curvature=0.0)
    with pytest.raises(ValueError, match="list of paths"):
        smooth_many(path, occ)
    with pytest.raises(ValueError, match=r"^paths\[1\]: invalid path: .*not one of the 26 moves"):
        smooth_many([path, np.array([[0, 0, 0], [2, 0, 0]])], occ)


def test_a_window_too_big_for_the_distance_field_leaves_the_clearance_out(monkeypatch):
    """Beyond CLEARANCE_CELLS the curve is solved without the clearance term (no distance
    transform of a huge window), still verified, and the result says so."""
    import importlib

    cor_mod = importlib.import_module("tgaco_jax.smooth.corridor")  # the name is a function too
    pipe = importlib.import_module("tgaco_jax.smooth.pipeline")

    occ = random_map(3, 0.2)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    assert smooth(path, occ).extras["clearance"] == "on"
    monkeypatch.setattr(cor_mod, "CLEARANCE_CELLS", 100)
    monkeypatch.setattr(pipe, "CLEARANCE_CELLS", 100)
    r = smooth(path, occ)
    assert r.extras["clearance"].startswith("off: a window of")
    assert r.smoothed
    assert_safe(r, occ)
    with pytest.raises(ValueError, match="unknown corner rule"):
        smooth(path, occ, rule="loose")


# ---------------------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------------------


def test_to_dict_is_json_and_csv_round_trips(tmp_path):
    """to_dict() serialises; the CSV has a header x,y,z and gives back the verified floats."""
    occ = random_map(7, 0.2)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    r = smooth(path, occ)
    d = json.loads(json.dumps(r.to_dict()))
    assert d["trajectory"][0] == [0.0, 0.0, 0.0]
    assert d["grid_path"] == path.tolist()
    assert set(d["before"]) == {"length", "max_curvature", "total_turning_deg"}
    f = tmp_path / "traj.csv"
    write_trajectory_csv(f, r.trajectory)
    lines = f.read_text().splitlines()
    assert lines[0] == "x,y,z" and len(lines) == len(r.trajectory) + 1
    back = np.loadtxt(f, delimiter=",", skiprows=1, ndmin=2)
    np.testing.assert_array_equal(back, r.trajectory)
