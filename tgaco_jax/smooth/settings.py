"""The smoother's options and their check, without JAX (``import tgaco_jax`` stays light;
the solver itself, :mod:`.spline`, is imported when a path is smoothed)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import InputError

__all__ = ["SplineSettings", "check_settings", "CANDIDATE_SCALES"]

#: The weight sets tried for a path, smoothest first: the jerk and acceleration weights
#: times each factor (a curve that turns more than its grid path is replaced by the next,
#: tauter one).
CANDIDATE_SCALES: tuple[float, ...] = (1.0, 0.25, 1.0 / 16, 1.0 / 64)


class SplineSettings(NamedTuple):
    """The smoother's options, as :func:`~tgaco_jax.smooth.smooth` takes them (see there)."""

    iterations: int  # the projected optimiser's iterations (static: a new value compiles)
    weights: tuple[float, float, float]  # w_length, w_curvature, w_clearance
    margin: float  # the corridor's distance from blocked cubes, cells, in [0, 0.5)
    clearance: float  # the distance the clearance term asks for, cells, >= 0
    grow: int  # layers of cells a corridor box may grow by on each face
    spans_per_cell: float  # spline spans per cell of path length


def _number(name: str, v, lo: float, hi: float, *, open_hi: bool = False) -> None:
    ok = isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
    ok = (
        ok
        and math.isfinite(float(v))
        and lo <= float(v)
        and (float(v) < hi if open_hi else float(v) <= hi)
    )
    if not ok:
        bound = f"[{lo:g}, {hi:g})" if open_hi else f"[{lo:g}, {hi:g}]"
        raise InputError(f"{name} must be a number in {bound}, got {v!r}")


def check_settings(s: SplineSettings) -> None:
    """Raise a one-line ``ValueError`` for the first bad option of ``s``."""
    it = s.iterations
    if isinstance(it, bool) or not isinstance(it, int | np.integer) or not 1 <= it <= 100_000:
        raise InputError(f"iterations must be an integer from 1 to 100000, got {it!r}")
    for name, v in zip(("w_length", "w_curvature", "w_clearance"), s.weights, strict=True):
        _number(name, v, 0.0, 1e6)
    if float(s.weights[0]) + float(s.weights[1]) == 0.0:
        raise InputError("w_length and w_curvature cannot both be 0 (nothing to minimise)")
    _number("margin", s.margin, 0.0, 0.5, open_hi=True)
    _number("clearance", s.clearance, 0.0, 10.0)
    g = s.grow
    if isinstance(g, bool) or not isinstance(g, int | np.integer) or not 0 <= g <= 64:
        raise InputError(f"grow must be an integer from 0 to 64, got {g!r}")
    _number("spans_per_cell", s.spans_per_cell, 0.25, 8.0)
