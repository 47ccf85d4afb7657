"""Tests of tgaco_jax.smooth.timing: timed trajectories never exceed their limits.

Hand-checked profiles (trapezoid, triangle, a circle's lateral cap, stop-and-turn at a grid
corner), properties on random polylines and limits (checked by ``check_timed_trajectory``
and by independent arithmetic here), the checker catching broken trajectories, bad input,
and ``smooth(..., v_max=, a_max=)`` end to end on the 10×10×10 maps of test_smooth.py (same
settings, so the optimiser compiled there is reused).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_smooth import N, bfs_path, dense_collides, random_map

from tgaco_jax.errors import InputError
from tgaco_jax.smooth import (
    TimedTrajectory,
    check_timed_trajectory,
    smooth,
    time_parametrise,
    write_timed_csv,
)

# ---------------------------------------------------------------------------------------
# Independent helpers
# ---------------------------------------------------------------------------------------


def profile_time(length: float, v_max: float, a_max: float) -> float:
    """Rest-to-rest time on a straight line: trapezoid ``L/v + v/a`` or triangle ``2√(L/a)``."""
    if length >= v_max**2 / a_max:
        return length / v_max + v_max / a_max
    return 2.0 * math.sqrt(length / a_max)


def distance_to_polyline(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Brute force: the distance of every point to the nearest segment of ``poly``."""
    if len(poly) == 1:
        return np.linalg.norm(points - poly[0], axis=1)
    a, b = poly[:-1], poly[1:]  # (S, 3)
    d = b - a
    q = points[:, None, :] - a[None]  # (M, S, 3)
    dd = np.maximum(np.sum(d * d, axis=1), 1e-300)
    tau = np.clip(np.sum(q * d[None], axis=2) / dd, 0.0, 1.0)
    return np.min(np.linalg.norm(q - tau[..., None] * d[None], axis=2), axis=1)


def turn_deg(poly: np.ndarray) -> np.ndarray:
    """Turning angle (degrees) at every interior vertex, by arccos."""
    s = np.diff(poly, axis=0)
    u = s / np.linalg.norm(s, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)))


def sample_index(timed: TimedTrajectory, point) -> int:
    """The index of the sample that is exactly ``point``."""
    hits = np.flatnonzero(np.all(timed.position == np.asarray(point, float), axis=1))
    assert len(hits) == 1, f"{point} is {len(hits)} samples"
    return int(hits[0])


def assert_valid(timed, poly, v_max, a_max, *, combined=False, tol=1e-6):
    """The checker passes, and the basic properties hold by independent arithmetic too."""
    c = check_timed_trajectory(timed, v_max, a_max, polyline=poly, combined=combined, tol=tol)
    assert c.ok, c.problems
    assert c.max_speed <= v_max * (1 + tol)
    assert c.max_tangential_accel <= a_max * (1 + tol)
    assert c.max_lateral_accel <= a_max * (1 + tol)
    assert c.on_polyline and c.time_increasing and c.at_rest_at_ends
    t, v = timed.t, timed.speed
    assert t[0] == 0.0 and np.all(np.diff(t) > 0) and timed.duration == t[-1]
    assert v[0] == 0.0 and v[-1] == 0.0
    assert np.all(np.isfinite(timed.velocity)) and np.all(np.isfinite(t))
    np.testing.assert_allclose(np.linalg.norm(timed.velocity, axis=1), v, atol=1e-12 * v_max)
    # constant acceleration per piece: the trapezoid rule gives back the distances
    dist = np.linalg.norm(np.diff(timed.position, axis=0), axis=1)
    np.testing.assert_allclose(0.5 * (v[:-1] + v[1:]) * np.diff(t), dist, rtol=1e-9, atol=1e-12)
    assert distance_to_polyline(timed.position, np.asarray(poly, float)).max() <= 1e-9
    return c


# ---------------------------------------------------------------------------------------
# Hand-checked profiles
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "length, v_max, a_max, expected",
    [
        (10.0, 2.0, 1.0, 7.0),  # trapezoid: 10/2 + 2/1
        (1.0, 2.0, 1.0, 2.0),  # triangle, never reaches v_max: 2·√(1/1)
        (4.0, 2.0, 1.0, 4.0),  # exactly reaches v_max at the middle: both formulas
        (6.0, 1.0, 0.5, 8.0),  # 6/1 + 1/0.5
    ],
)
@pytest.mark.parametrize("direction", [(1, 0, 0), (1, 1, 1), (0, -3, 4)])
def test_straight_line_duration_is_the_trapezoid_or_triangle_formula(
    length, v_max, a_max, expected, direction
):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    poly = np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0] + length * d])
    timed = time_parametrise(poly, v_max, a_max)
    assert expected == pytest.approx(profile_time(length, v_max, a_max))
    assert timed.duration == pytest.approx(expected, rel=1e-9)
    peak = min(v_max, math.sqrt(a_max * length))
    assert timed.speed.max() == pytest.approx(peak, rel=1e-12)
    c = assert_valid(timed, poly, v_max, a_max)
    assert c.max_tangential_accel == pytest.approx(a_max, rel=1e-9)  # bang-bang, full a_max
    assert c.max_lateral_accel <= 1e-9 and c.max_heading_error_deg <= 1e-6
    # a grid path along the same line (collinear vertices at every cell) is no slower
    if direction == (1, 0, 0) and length == int(length):
        cells = np.array([[k, 0, 0] for k in range(int(length) + 1)], float)
        assert time_parametrise(cells, v_max, a_max).duration == pytest.approx(expected, rel=1e-9)


@settings(max_examples=60)
@given(
    length=st.floats(0.05, 40.0),
    v_max=st.floats(0.1, 10.0),
    a_max=st.floats(0.1, 10.0),
    spacing=st.sampled_from([0.03, 0.1, 0.37, 1.0]),
    cuts=st.integers(0, 3),
    combined=st.booleans(),
)
def test_straight_line_is_exactly_time_optimal(length, v_max, a_max, spacing, cuts, combined):
    """Any length, spacing, collinear vertices: the bends of the profile fall between samples
    and are inserted, so the duration is the formula to rounding."""
    pts = np.linspace(0.0, 1.0, cuts + 2)[:, None] * np.array([[0.6 * length, 0.0, 0.8 * length]])
    timed = time_parametrise(pts, v_max, a_max, spacing=spacing, combined=combined)
    assert timed.duration == pytest.approx(profile_time(length, v_max, a_max), rel=1e-9)
    assert np.linalg.norm(np.diff(timed.position, axis=0), axis=1).max() <= spacing * (1 + 1e-12)
    assert_valid(timed, pts, v_max, a_max, combined=combined)


def circle(radius: float, n: int, arc: float = math.pi) -> np.ndarray:
    ang = np.linspace(0.0, arc, n + 1)
    return np.column_stack([radius * np.cos(ang), radius * np.sin(ang), np.full(n + 1, 2.0)])


def test_circle_arc_speed_is_capped_by_lateral_acceleration():
    """On a half circle of radius R the speed levels off at √(a_max·R); lateral = a_max there."""
    radius, a_max = 5.0, 1.0
    poly = circle(radius, 360)  # 0.5° per vertex, 0.044-cell segments
    timed = time_parametrise(poly, 10.0, a_max)
    cap = math.sqrt(a_max * radius)  # 2.236 < v_max: the lateral limit binds
    assert timed.speed.max() == pytest.approx(cap, rel=1e-4)
    assert timed.speed.max() <= cap  # the discrete κ = θ/ℓ is a hair above 1/R
    mid = len(timed.t) // 2
    assert timed.speed[mid] == pytest.approx(cap, rel=1e-4)
    c = assert_valid(timed, poly, 10.0, a_max)
    assert c.max_lateral_accel == pytest.approx(a_max, rel=1e-4)
    assert timed.speed[mid] ** 2 / radius == pytest.approx(a_max, rel=1e-4)  # v²/R by hand
    # the velocity is tangent to the circle: perpendicular to the radius
    radial = timed.position[:, :2] / np.linalg.norm(timed.position[:, :2], axis=1, keepdims=True)
    assert np.abs(np.sum(radial * timed.velocity[:, :2], axis=1)).max() <= 0.01 * cap
    assert np.all(timed.velocity[:, 2] == 0.0)
    # accelerating from rest to the cap takes cap²/(2a) = R/2 of arc: same time as a line
    plateau = timed.speed.max()
    ramp_end = int(np.argmax(timed.speed >= plateau * (1 - 1e-9)))  # κ noise: 1e-12
    assert timed.t[ramp_end] == pytest.approx(plateau / a_max, rel=1e-6)
    arc = np.linalg.norm(np.diff(timed.position[: ramp_end + 1], axis=0), axis=1).sum()
    assert arc == pytest.approx(plateau**2 / (2 * a_max), rel=1e-6)


def test_circle_below_the_lateral_cap_is_speed_limited():
    """With v_max < √(a_max·R) the speed limit binds and the lateral acceleration is v²/R."""
    radius = 5.0
    poly = circle(radius, 180)
    timed = time_parametrise(poly, 1.0, 1.0)
    assert timed.speed.max() == pytest.approx(1.0, rel=1e-12)
    c = assert_valid(timed, poly, 1.0, 1.0)
    assert c.max_lateral_accel == pytest.approx(1.0 / radius, rel=1e-3)
    arc = math.pi * radius
    polyline_len = np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()
    assert polyline_len == pytest.approx(arc, rel=1e-4)
    assert timed.duration == pytest.approx(profile_time(polyline_len, 1.0, 1.0), rel=1e-9)


def test_combined_limit_bounds_the_norm_and_is_slower():
    """combined=True keeps |a| ≤ a_max where the separate limits reach ≈ √2·a_max."""
    poly = circle(3.0, 240)
    sep = time_parametrise(poly, 10.0, 1.0)
    comb = time_parametrise(poly, 10.0, 1.0, combined=True)
    c_sep = assert_valid(sep, poly, 10.0, 1.0)
    c_comb = assert_valid(comb, poly, 10.0, 1.0, combined=True)
    assert c_sep.max_accel > 1.3  # full tangential while already turning
    assert c_comb.max_accel <= 1.0 * (1 + 1e-9)
    assert comb.duration > sep.duration
    assert comb.combined and not sep.combined
    # both reach the lateral cap √(a R) on the middle of the arc
    assert comb.speed.max() == pytest.approx(math.sqrt(3.0), rel=1e-3)


def test_grid_corner_is_stop_and_turn():
    """A 90° turn of a grid path: the speed drops to 0 at the corner; each leg is a triangle."""
    path = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [3, 1, 0], [3, 2, 0], [3, 3, 0]])
    timed = time_parametrise(path, 2.0, 1.0)
    corner = sample_index(timed, [3, 0, 0])
    assert timed.speed[corner] == 0.0
    np.testing.assert_array_equal(timed.velocity[corner], 0.0)
    assert timed.duration == pytest.approx(2 * profile_time(3.0, 2.0, 1.0), rel=1e-9)
    assert timed.duration == pytest.approx(4 * math.sqrt(3.0), rel=1e-9)
    # straight legs: velocity exactly along +x before the corner, +y after
    before, after = timed.velocity[1:corner], timed.velocity[corner + 1 : -1]
    assert np.all(before[:, 0] > 0) and np.all(before[:, 1:] == 0)
    assert np.all(after[:, 1] > 0) and np.all(after[:, [0, 2]] == 0)
    c = assert_valid(timed, path, 2.0, 1.0)
    assert c.max_lateral_accel <= 1e-9  # the turn happens at rest
    # the collinear cells are not stops
    for cell in ([1, 0, 0], [2, 0, 0], [3, 1, 0], [3, 2, 0]):
        assert timed.speed[sample_index(timed, cell)] > 0


@pytest.mark.parametrize("step", [(1, 1, 0), (1, 1, 1), (0, 1, 1)])
def test_every_grid_turn_is_a_corner_at_the_default(step):
    """The smallest turn between two of the 26 moves is 35.26° > 30°: grid paths stop at each."""
    path = np.array([[0, 0, 0], [1, 0, 0], np.add([1, 0, 0], step)])
    if step == (0, 1, 1):
        path = np.array([[0, 0, 0], [1, 1, 0], [2, 2, 1]])  # (1,1,0) then (1,1,1): 35.26°
    assert turn_deg(path.astype(float))[0] >= 35.26
    timed = time_parametrise(path, 3.0, 2.0)
    assert timed.speed[sample_index(timed, path[1])] == 0.0
    assert_valid(timed, path, 3.0, 2.0)


def gentle_bend(theta_deg: float) -> np.ndarray:
    """20 + 5 cells along x, a turn of ``theta_deg`` at (25, 0, 0), then 5 + 20 cells."""
    th = math.radians(theta_deg)
    d = np.array([math.cos(th), math.sin(th), 0.0])
    c = np.array([25.0, 0.0, 0.0])
    return np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], c, c + 5 * d, c + 25 * d])


def test_gentle_vertex_caps_speed_by_its_discrete_curvature():
    """A 20° vertex between 5-cell segments: κ = θ/ℓ̄, v = √(a/κ) over its region."""
    theta = math.radians(20.0)
    poly = gentle_bend(20.0)
    timed = time_parametrise(poly, 10.0, 1.0)
    kappa = theta / 5.0  # ℓ̄ = (5 + 5)/2
    cap = math.sqrt(1.0 / kappa)  # 3.78 cells/s, reachable: 2·a·22.5 > cap²
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(timed.position, axis=0), axis=1))])
    region = np.abs(s - 25.0) <= 2.5 + 1e-9  # the half of each segment next to the vertex
    np.testing.assert_allclose(timed.speed[region], cap, rtol=1e-12)
    assert timed.speed[sample_index(timed, poly[2])] == pytest.approx(cap, rel=1e-12)
    # outside the region it speeds up as fast as allowed: v² = cap² + 2·a·distance
    outside = (np.abs(s - 25.0) > 2.5) & (np.abs(s - 25.0) < 6.0)
    np.testing.assert_allclose(
        timed.speed[outside] ** 2, cap**2 + 2 * (np.abs(s[outside] - 25.0) - 2.5), rtol=1e-9
    )
    c = assert_valid(timed, poly, 10.0, 1.0)
    assert c.max_lateral_accel == pytest.approx(1.0, rel=1e-5)  # the chord: 1 − (κ·Δs)²/24
    # the velocity turns across the region (no jump): heading error below θ
    assert 0 < c.max_heading_error_deg < 20.0
    # with corner_deg below the turn the same vertex is a stop, and that is slower
    stop = time_parametrise(poly, 10.0, 1.0, corner_deg=10.0)
    assert stop.speed[sample_index(stop, poly[2])] == 0.0
    assert stop.duration > timed.duration
    assert stop.duration == pytest.approx(2 * profile_time(25.0, 10.0, 1.0), rel=1e-9)
    assert_valid(stop, poly, 10.0, 1.0)
    # corner_deg=0: every turning vertex stops; a collinear one does not
    line = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1e-3, 0]])
    exact = time_parametrise(line, 1, 1, corner_deg=0)
    assert exact.speed[sample_index(exact, [1, 0, 0])] > 0
    assert exact.speed[sample_index(exact, [2, 0, 0])] == 0.0


def test_single_point_and_duplicates():
    one = time_parametrise([[1.0, 2.0, 3.0]], 1.0, 1.0)
    assert one.duration == 0.0 and one.t.tolist() == [0.0] and one.speed.tolist() == [0.0]
    assert_valid(one, [[1.0, 2.0, 3.0]], 1.0, 1.0)
    dup = time_parametrise([[0, 0, 0], [0, 0, 0], [2, 0, 0], [2, 0, 0]], 1.0, 1.0)
    assert dup.duration == pytest.approx(profile_time(2.0, 1.0, 1.0), rel=1e-9)
    assert_valid(dup, [[0, 0, 0], [2, 0, 0]], 1.0, 1.0)


# ---------------------------------------------------------------------------------------
# Properties on random polylines and limits
# ---------------------------------------------------------------------------------------


@st.composite
def polylines(draw):
    """2–8 vertices on a 0.01-cell lattice in a 10-cell box, consecutive ones distinct."""
    k = draw(st.integers(2, 8))
    pts = draw(st.lists(st.tuples(*[st.integers(0, 1000)] * 3), min_size=k, max_size=k))
    p = np.array(pts, float) / 100.0
    assume(np.all(np.linalg.norm(np.diff(p, axis=0), axis=1) >= 0.01))
    return p


@settings(max_examples=150)
@given(
    poly=polylines(),
    v_max=st.floats(0.05, 20.0),
    a_max=st.floats(0.05, 20.0),
    spacing=st.sampled_from([0.05, 0.1, 0.25, 1.0]),
    corner_deg=st.sampled_from([0.0, 10.0, 30.0, 60.0, 90.0]),
    combined=st.booleans(),
)
def test_random_polylines_never_exceed_their_limits(
    poly, v_max, a_max, spacing, corner_deg, combined
):
    timed = time_parametrise(
        poly, v_max, a_max, spacing=spacing, corner_deg=corner_deg, combined=combined
    )
    assert_valid(timed, poly, v_max, a_max, combined=combined)
    # the geometry is the polyline's: its vertices are samples, in order, bit for bit
    last, at = -1, []
    for v in poly:
        later = np.flatnonzero(np.all(timed.position == v, axis=1))
        later = later[later > last]
        assert len(later), f"vertex {v} missing after sample {last}"
        last = int(later[0])
        at.append(last)
    assert at[0] == 0 and at[-1] == len(timed.t) - 1
    # sample spacing ≤ spacing
    assert np.linalg.norm(np.diff(timed.position, axis=0), axis=1).max() <= spacing * (1 + 1e-12)
    # every corner is a stop
    th = turn_deg(poly)
    for i, angle in zip(at[1:-1], th, strict=True):
        if angle > corner_deg + 1e-9:
            assert timed.speed[i] == 0.0
    # no faster than flying the length at v_max
    length = np.linalg.norm(np.diff(poly, axis=0), axis=1).sum()
    assert timed.duration >= length / v_max * (1 - 1e-12)
    json.dumps(timed.to_dict())


# ---------------------------------------------------------------------------------------
# The checker catches what is wrong
# ---------------------------------------------------------------------------------------


def _copy(timed, **kw) -> TimedTrajectory:
    d = dict(timed.__dict__)
    d.update(kw)
    return TimedTrajectory(**d)


def test_checker_catches_broken_trajectories():
    poly = np.array([[1.0, 1.0, 1.0], [8.0, 1.0, 1.0], [8.0, 6.0, 1.0]])
    timed = time_parametrise(poly, 2.0, 1.0)
    assert check_timed_trajectory(timed, 2.0, 1.0, polyline=poly).ok
    # the same samples judged against tighter limits
    c = check_timed_trajectory(timed, 1.9, 1.0)
    assert not c.ok and any("v_max" in p for p in c.problems)
    c = check_timed_trajectory(timed, 2.0, 0.9)
    assert not c.ok and any("tangential" in p for p in c.problems)
    # twice as fast in time, same speeds: distances no longer match, and a doubles
    c = check_timed_trajectory(_copy(timed, t=timed.t / 2), 2.0, 1.0)
    assert not c.ok and c.max_distance_error > 0.4 and c.max_tangential_accel > 1.9
    # everything twice as fast: consistent, but over both limits
    c = check_timed_trajectory(
        _copy(timed, t=timed.t / 2, velocity=2 * timed.velocity, speed=2 * timed.speed), 2.0, 1.0
    )
    assert c.max_distance_error < 1e-9 and not c.ok and c.max_speed == pytest.approx(4.0)
    # a velocity that turns the corner at speed: lateral acceleration
    vel = timed.velocity.copy()
    corner = sample_index(timed, poly[1])
    vel[corner] = [0.0, 1.0, 0.0]
    spd = np.linalg.norm(vel, axis=1)
    c = check_timed_trajectory(_copy(timed, velocity=vel, speed=spd), 2.0, 1.0)
    assert not c.ok and c.max_lateral_accel > 1.0
    # speed not |velocity|, not at rest, time not increasing
    c = check_timed_trajectory(_copy(timed, speed=timed.speed * 0.5), 2.0, 1.0)
    assert not c.ok and any("|velocity|" in p for p in c.problems)
    vel = timed.velocity.copy()
    vel[-1] = [0.5, 0.0, 0.0]
    c = check_timed_trajectory(_copy(timed, velocity=vel, speed=np.linalg.norm(vel, axis=1)), 2, 1)
    assert not c.at_rest_at_ends and not c.ok
    t = timed.t.copy()
    t[5] = t[4]
    assert not check_timed_trajectory(_copy(timed, t=t), 2.0, 1.0).time_increasing
    # off the polyline, or a vertex missing
    pos = timed.position.copy()
    pos[3] += [0.0, 1e-6, 0.0]
    c = check_timed_trajectory(_copy(timed, position=pos), 2.0, 1.0, polyline=poly)
    assert c.on_polyline is False and not c.ok
    c = check_timed_trajectory(timed, 2.0, 1.0, polyline=poly + [0, 0, 1e-9])
    assert c.on_polyline is False
    # through a blocked cube
    occ = np.zeros((10, 10, 10), bool)
    occ[5, 1, 1] = True
    c = check_timed_trajectory(timed, 2.0, 1.0, occupancy=occ)
    assert c.collision_free is False and any("collides" in p for p in c.problems)
    occ[5, 1, 1] = False
    assert check_timed_trajectory(timed, 2.0, 1.0, occupancy=occ).collision_free is True


# ---------------------------------------------------------------------------------------
# Bad input: one specific line each
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"v_max": -1}, r"^v_max must be a finite number > 0, got -1$"),
        ({"v_max": 0.0}, r"^v_max must be a finite number > 0, got 0\.0$"),
        ({"v_max": math.inf}, r"^v_max must be a finite number > 0, got inf$"),
        ({"v_max": math.nan}, r"^v_max must be a finite number > 0, got nan$"),
        ({"v_max": "2"}, r"^v_max must be a finite number > 0, got '2'$"),
        ({"v_max": True}, r"^v_max must be a finite number > 0, got True$"),
        ({"a_max": -0.5}, r"^a_max must be a finite number > 0, got -0\.5$"),
        ({"a_max": None}, r"^a_max must be a finite number > 0, got None$"),
        ({"v_max": 1e-300}, r"^v_max must be in \[1e-06, 1e\+06\] cells/s, got 1e-300$"),
        ({"a_max": 1e7}, r"^a_max must be in \[1e-06, 1e\+06\] cells/s², got 10000000\.0$"),
        ({"spacing": 0}, r"^spacing must be a number in \(0, 1\], got 0$"),
        ({"spacing": 1.5}, r"^spacing must be a number in \(0, 1\], got 1\.5$"),
        ({"corner_deg": 91}, r"^corner_deg must be a number in \[0, 90\], got 91$"),
        ({"corner_deg": -1}, r"^corner_deg must be a number in \[0, 90\], got -1$"),
        ({"combined": "yes"}, r"^combined must be True or False, got 'yes'$"),
    ],
)
def test_bad_options_raise_one_specific_line(kw, match):
    args = {"v_max": 2.0, "a_max": 1.0} | kw
    v, a = args.pop("v_max"), args.pop("a_max")
    with pytest.raises(InputError, match=match):
        time_parametrise([[0, 0, 0], [1, 0, 0]], v, a, **args)


@pytest.mark.parametrize(
    "traj, match",
    [
        (np.zeros((3, 2)), r"shape \(M, 3\), got shape \(3, 2\)"),
        (np.zeros((0, 3)), r"shape \(M, 3\), got shape \(0, 3\)"),
        ([[0, 0, 0], [1, math.nan, 0]], r"non-finite coordinates in row 1"),
        ([["a", 0, 0]], r"array of shape \(M, 3\) of numbers"),
    ],
)
def test_bad_polyline_raises_one_specific_line(traj, match):
    with pytest.raises(InputError, match=match) as e:
        time_parametrise(traj, 1.0, 1.0)
    assert "\n" not in str(e.value)


def test_smooth_needs_both_limits_and_checks_them():
    occ = np.zeros((N, N, N), bool)
    path = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0]])
    with pytest.raises(InputError, match=r"^v_max needs a_max too"):
        smooth(path, occ, v_max=2.0)
    with pytest.raises(InputError, match=r"^a_max needs v_max too"):
        smooth(path, occ, a_max=1.0)
    with pytest.raises(InputError, match=r"^a_max must be a finite number > 0, got -1$"):
        smooth(path, occ, v_max=2.0, a_max=-1)
    with pytest.raises(InputError, match=r"^timing_spacing must be a number in \(0, 1\]"):
        smooth(path, occ, v_max=2.0, a_max=1.0, timing_spacing=0.0)
    with pytest.raises(InputError, match=r"^combined_accel must be True or False"):
        smooth(path, occ, v_max=2.0, a_max=1.0, combined_accel=1)
    with pytest.raises(InputError, match="timed must be a TimedTrajectory"):
        check_timed_trajectory(path, 1.0, 1.0)


# ---------------------------------------------------------------------------------------
# smooth(..., v_max=, a_max=) end to end
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 7])
def test_smooth_returns_a_verified_timed_trajectory_on_its_geometry(seed, tmp_path):
    occ = random_map(seed, 0.25)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    plain = smooth(path, occ)
    r = smooth(path, occ, v_max=2.0, a_max=1.5)
    assert plain.timed is None and plain.timed_check is None
    assert "duration_s" not in plain.after and "timed" not in plain.message
    np.testing.assert_array_equal(r.trajectory, plain.trajectory)  # timing changes no geometry
    assert r.smoothed and r.collision_free
    timed = r.timed
    assert timed is not None and r.timed_check is not None and r.timed_check.ok
    assert r.timed_check.collision_free and r.timed_check.on_polyline
    assert_valid(timed, r.trajectory, 2.0, 1.5)
    again = check_timed_trajectory(timed, 2.0, 1.5, polyline=r.trajectory, occupancy=occ)
    assert again.ok and again == r.timed_check
    assert not dense_collides(occ, timed.position)  # the independent test of test_smooth
    for v in r.trajectory:  # every vertex of the verified polyline is a sample
        assert np.any(np.all(timed.position == v, axis=1))
    assert r.after["duration_s"] == timed.duration > 0
    assert {k: v for k, v in r.after.items() if k != "duration_s"} == plain.after
    assert f"timed: {timed.duration:.4g} s" in r.message and "verified" in r.message
    # the smoothed polyline turns gently: no stop between start and goal
    assert np.all(timed.speed[1:-1] > 0)

    d = json.loads(json.dumps(r.to_dict()))
    assert json.loads(json.dumps(plain.to_dict()))["timed"] is None
    td = d["timed"]
    assert td["duration_s"] == timed.duration and td["v_max"] == 2.0 and td["a_max"] == 1.5
    assert td["t"] == timed.t.tolist() and td["position"] == timed.position.tolist()
    assert td["velocity"] == timed.velocity.tolist() and td["speed"] == timed.speed.tolist()
    assert d["timed_check"]["ok"] is True and d["timed_check"]["problems"] == []

    f = tmp_path / "timed.csv"
    write_timed_csv(f, timed)
    lines = f.read_text().splitlines()
    assert lines[0] == "t,x,y,z,vx,vy,vz,speed" and len(lines) == len(timed.t) + 1
    back = np.loadtxt(f, delimiter=",", skiprows=1, ndmin=2)
    np.testing.assert_array_equal(back[:, 0], timed.t)
    np.testing.assert_array_equal(back[:, 1:4], timed.position)
    np.testing.assert_array_equal(back[:, 4:7], timed.velocity)
    np.testing.assert_array_equal(back[:, 7], timed.speed)


def test_smooth_fallback_grid_path_stops_at_every_turn():
    """When smoothing falls back to the grid path (a 'sides' path that grazes a blocked
    cube has no corridor), the timed trajectory stops at its turns."""
    occ = np.zeros((N, N, N), bool)
    occ[3, 3, 2] = True  # edge neighbour of the step (2,2,2) -> (3,3,3) (as in test_smooth.py)
    path = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 3, 3], [5, 3, 3]])
    r = smooth(path, occ, rule="sides", v_max=1.0, a_max=1.0)
    assert not r.smoothed and r.timed is not None
    turns = turn_deg(path.astype(float))
    assert np.any(turns > 0)
    for cell, angle in zip(path[1:-1], turns, strict=True):
        speed = r.timed.speed[sample_index(r.timed, cell)]
        assert (speed == 0.0) if angle > 1e-3 else (speed > 0.0)  # arccos noise at 0


def test_smooth_straight_path_is_timed_too():
    occ = np.zeros((N, N, N), bool)
    path = np.array([[1, 1, 1], [2, 2, 2], [3, 3, 3], [4, 4, 4]])
    r = smooth(path, occ, v_max=1.0, a_max=2.0, combined_accel=True)
    assert r.compile_s == 0.0 and r.timed is not None and r.timed_check.ok
    assert r.timed.combined
    assert r.timed.duration == pytest.approx(profile_time(3 * math.sqrt(3), 1.0, 2.0), rel=1e-9)
