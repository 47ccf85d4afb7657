"""Our time parametrisation against toppra (TOPP-RA, Pham & Pham 2018) on the same curves:
the flight time of a smoothed trajectory within 2 % of toppra's under the same limits (speed
≤ v_max, |tangential acceleration| ≤ a_max, lateral acceleration ≤ a_max, rest to rest).
toppra comes with the ``bench`` extra; without it the test is skipped."""

from __future__ import annotations

import numpy as np
import pytest
from test_smooth import N, bfs_path, random_map

from tgaco_jax.smooth import smooth

ta = pytest.importorskip("toppra", reason="toppra is not installed (pip install -e '.[bench]')")
from toppra import algorithm as algo  # noqa: E402
from toppra import constraint as tc  # noqa: E402


class _Limit(tc.LinearConstraint):
    """A TOPP-RA constraint of one limit, the same at every grid point, interpolated."""

    def __init__(self, limit: float):
        super().__init__()
        self.limit = limit
        self.identical = True
        self.discretization_type = tc.DiscretizationType.Interpolation


class _Accelerations(_Limit):
    """``|a_t| ≤ a_max`` and ``a_n ≤ a_max`` as TOPP-RA's ``a u + b x + c ≤ 0`` (``u = s̈``,
    ``x = ṡ²``): ``a_t = |p'| u + (p'·p''/|p'|) x`` and ``a_n = (|p' × p''| / |p'|) x``."""

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        d1, d2 = path(gridpoints, 1), path(gridpoints, 2)
        speed = np.linalg.norm(d1, axis=1)
        along = np.einsum("ij,ij->i", d1, d2) / speed
        across = np.linalg.norm(np.cross(d1, d2), axis=1) / speed
        zero = np.zeros_like(speed)
        a = np.stack([speed, -speed, zero], 1)
        b = np.stack([along, -along, across], 1)
        return a, b, np.full_like(a, -self.limit), np.eye(3), np.zeros(3), None, None


class _Speed(_Limit):
    """``|p'| ṡ ≤ v_max``: a bound on ``x = ṡ²``."""

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        speed = np.linalg.norm(path(gridpoints, 1), axis=1)
        xbound = np.stack([np.zeros_like(speed), (self.limit / speed) ** 2], 1)
        return None, None, None, None, None, None, xbound


def toppra_duration(points: np.ndarray, v_max: float, a_max: float) -> float:
    """TOPP-RA's flight time along a cubic spline through ``points`` (by arc length)."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(s) > 1e-9])
    path = ta.SplineInterpolator(s[keep], points[keep], bc_type="natural")
    grid = np.linspace(0.0, s[-1], 2000)
    inst = algo.TOPPRA([_Speed(v_max), _Accelerations(a_max)], path, gridpoints=grid)
    return float(inst.compute_trajectory(0.0, 0.0).duration)


@pytest.mark.parametrize("seed, v_max, a_max", [(1, 2.0, 1.0), (6, 1.0, 2.0), (8, 3.0, 0.5)])
def test_flight_time_is_within_two_percent_of_toppra(seed, v_max, a_max):
    occ = random_map(seed, 0.2)
    path = bfs_path(occ, (0, 0, 0), (N - 1, N - 1, N - 1))
    r = smooth(path, occ, v_max=v_max, a_max=a_max)
    assert r.smoothed and r.timed_check.ok
    ours, theirs = r.after["duration_s"], toppra_duration(r.trajectory, v_max, a_max)
    assert ours == pytest.approx(theirs, rel=0.02)
