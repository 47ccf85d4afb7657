"""What :func:`~tgaco_jax.smooth.smooth` returns (:class:`SmoothResult`), and the CSV writers."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, InputTypeError
from ..provenance import write_text_atomic
from .timing import TimedTrajectory
from .timing_check import TimingCheck

__all__ = ["SmoothResult", "write_trajectory_csv", "write_timed_csv"]


@dataclass
class SmoothResult:
    """What :func:`~tgaco_jax.smooth.smooth` returns.

    Attributes:
      trajectory: ``float[M, 3]`` the polyline to fly, from start to goal (the grid path as
        floats when smoothing was not used).
      grid_path: ``int[K, 3]`` the input grid path.
      smoothed: whether ``trajectory`` is a smoothed curve (``False``: the grid path).
      collision_free: whether ``trajectory`` passed :func:`~tgaco_jax.smooth.check_trajectory`.
      message: what happened, in one line (why smoothing fell back, whether the grid path
        itself collides under the continuous model).
      before: metrics of the grid path (``length``, ``max_curvature``, ``total_turning_deg``).
      after: the same metrics of ``trajectory``; with a timed trajectory also
        ``duration_s``, its duration in seconds.
      runtime_s: wall time of the call without compilation, seconds.
      compile_s: tracing + XLA compilation time, seconds (0 when the program was cached).
      iterations: the solver's iterations behind a spline ``trajectory`` (0 otherwise).
      extras: ``boxes`` (the corridor's), ``spans`` (the spline's), ``corridor`` (``[lo,
        hi]``, each box's corners), ``curve`` (``"spline"`` or ``"rounded"``), ``weighting``
        (which of the weightings passed), ``rejected`` (why every curve failed, when all did),
        ``clearance`` (``"on"``, or why the clearance term was left out).
      timed: the :class:`~tgaco_jax.smooth.timing.TimedTrajectory` of ``trajectory`` when
        :func:`~tgaco_jax.smooth.smooth` was given ``v_max`` and ``a_max``, else ``None``.
      timed_check: what :func:`~tgaco_jax.smooth.timing_check.check_timed_trajectory` measured on
        ``timed`` (the limits, the geometry being ``trajectory``'s, collision-free), else
        ``None``. ``timed_check.ok`` is the timed trajectory's verification.
    """

    trajectory: np.ndarray  # float64[M, 3]
    grid_path: np.ndarray  # int64[K, 3]
    smoothed: bool
    collision_free: bool
    message: str
    before: dict[str, float]
    after: dict[str, float]
    runtime_s: float = 0.0
    compile_s: float = 0.0
    iterations: int = 0
    extras: dict[str, Any] = field(default_factory=dict)
    timed: TimedTrajectory | None = None
    timed_check: TimingCheck | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (trajectory as a list of ``[x, y, z]`` floats).

        ``"timed"`` is :meth:`TimedTrajectory.to_dict` (``t``, ``position``, ``velocity``,
        ``speed``, ``v_max``, ``a_max``, ``duration_s``, ...) or ``None``; ``"timed_check"``
        is :meth:`TimingCheck.to_dict` or ``None``.
        """
        return {
            "trajectory": [[float(v) for v in row] for row in np.asarray(self.trajectory)],
            "grid_path": [[int(v) for v in row] for row in np.asarray(self.grid_path)],
            "smoothed": bool(self.smoothed),
            "collision_free": bool(self.collision_free),
            "message": self.message,
            "before": {k: float(v) for k, v in self.before.items()},
            "after": {k: float(v) for k, v in self.after.items()},
            "runtime_s": float(self.runtime_s),
            "compile_s": float(self.compile_s),
            "iterations": int(self.iterations),
            "extras": {
                k: (v if isinstance(v, str | int | list) else float(v))
                for k, v in self.extras.items()
            },
            "timed": None if self.timed is None else self.timed.to_dict(),
            "timed_check": None if self.timed_check is None else self.timed_check.to_dict(),
        }


def write_trajectory_csv(path: str | os.PathLike, trajectory: ArrayLike) -> None:
    """Write ``trajectory`` (``float[M, 3]``) as CSV: a header ``x,y,z``, then one point a line.

    Coordinates are written with ``repr`` precision, so reading them back gives the very
    floats that were verified.
    """
    t = np.asarray(trajectory, dtype=np.float64)
    if t.ndim != 2 or t.shape[1] != 3:
        raise InputError(f"a trajectory must be an array of shape (M, 3), got shape {t.shape}")

    rows = "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in t.tolist())
    write_text_atomic(path, "x,y,z\n" + rows)


def write_timed_csv(path: str | os.PathLike, timed: TimedTrajectory) -> None:
    """Write a timed trajectory as CSV: a header ``t,x,y,z,vx,vy,vz,speed``, then one sample a line.

    Seconds, cells, cells/s; written with ``repr`` precision, so reading them back gives the
    very floats that were checked.
    """
    if not isinstance(timed, TimedTrajectory):
        raise InputTypeError(f"timed must be a TimedTrajectory, got {type(timed).__name__}")

    cols = np.column_stack(
        [np.asarray(timed.t), timed.position, timed.velocity, np.asarray(timed.speed)]
    ).astype(np.float64)
    rows = "".join(",".join(repr(v) for v in row) + "\n" for row in cols.tolist())
    write_text_atomic(path, "t,x,y,z,vx,vy,vz,speed\n" + rows)
