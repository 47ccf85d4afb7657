"""Flyable trajectories: a grid path's safe corridor, a smooth curve inside it, verified, timed.

A grid path (``int[K, 3]``, DESIGN §2) turns in 35–90° steps at cells. :func:`smooth` builds
its safe flight corridor (overlapping free boxes around its straight runs), fits a cubic
B-spline whose spans each lie in one box (collision-free by the convex-hull property),
from rest at the start to rest at the goal, minimising jerk, acceleration and velocity
energy with a clearance term, and returns it only if an independent check passes (no
blocked cube met, every span in its box, total turning no larger than the grid path's);
otherwise the grid path. :func:`smooth_many` does the same for many paths in one compiled
call.

The continuous world (the continuous form of the ``strict`` corner rule): a blocked cell is
the *closed* unit cube ``[c − 0.5, c + 0.5]³`` around its integer centre ``c``; every cell
outside the map is blocked. A trajectory collides when any of its points lies in such a
cube. Under the ``strict`` rule every grid path is clear (each step stays in the free
2×2×2 box of its two cells, at least 0.5 from every other cube); under ``sides`` and
``none`` a diagonal step may graze a blocked cube (such a path has no corridor).

The package:

* :mod:`.pipeline`: :func:`smooth` and :func:`smooth_many`, the entry points (validate,
  corridor, solve, verify, pick, time);
* :mod:`.corridor`: the corridor of a grid path and the clearance field around it (NumPy);
* :mod:`.spline`: the B-spline's control-point problem and its batched projected solver (JAX);
* :mod:`.verify`: the collision checks against the voxel map, the polyline metrics
  (length, curvature, turning) and the corridor check of a curve (NumPy);
* :mod:`.timing`: :func:`time_parametrise`, a polyline timed from rest to rest within a
  speed limit and an acceleration limit (tangential and lateral), as a
  :class:`TimedTrajectory`, and :func:`check_timed_trajectory`, its independent check by
  finite differences (NumPy); ``smooth(..., v_max=, a_max=)`` uses both;
* :mod:`.result`: :class:`SmoothResult`, :func:`write_trajectory_csv` (``x,y,z``) and
  :func:`write_timed_csv` (``t,x,y,z,vx,vy,vz,speed``).
"""

from __future__ import annotations

from .corridor import Corridor, corridor
from .pipeline import smooth, smooth_many
from .result import SmoothResult, write_timed_csv, write_trajectory_csv
from .timing import TimedTrajectory, time_parametrise
from .timing_check import TimingCheck, check_timed_trajectory
from .verify import check_trajectory, trajectory_metrics

__all__ = [
    "SmoothResult",
    "smooth",
    "smooth_many",
    "corridor",
    "Corridor",
    "check_trajectory",
    "trajectory_metrics",
    "write_trajectory_csv",
    "write_timed_csv",
    "TimedTrajectory",
    "TimingCheck",
    "time_parametrise",
    "check_timed_trajectory",
]
