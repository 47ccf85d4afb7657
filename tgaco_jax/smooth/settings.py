"""The optimiser's options and their check, without JAX (``import tgaco_jax`` stays light;
the optimiser itself, :mod:`.optimise`, is imported when a path is smoothed)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import InputError

__all__ = ["METHODS", "OptimiserSettings", "check_settings"]

METHODS: tuple[str, ...] = ("lbfgs", "adam")


class OptimiserSettings(NamedTuple):
    """The optimiser's options, as :func:`~tgaco_jax.smooth.smooth` takes them (see there)."""

    method: str  # "lbfgs" or "adam"
    iterations: int  # static: a new value compiles once more
    samples_per_step: int  # static: points per grid step of the initial polyline
    learning_rate: float  # Adam's peak step size (cells)
    weights: tuple[float, float, float, float]  # w_length, w_curvature, w_spacing, w_clearance
    margin: float  # cells, in [0, 0.5]
    adam_eps: float  # Adam's ε


def check_settings(s: OptimiserSettings) -> None:
    """Raise a one-line ``ValueError`` for the first bad option of ``s``."""
    if s.method not in METHODS:
        raise InputError(f"unknown method {s.method!r}; allowed: {', '.join(METHODS)}")
    it = s.iterations
    if isinstance(it, bool) or not isinstance(it, int | np.integer) or not 1 <= it <= 100_000:
        raise InputError(f"iterations must be an integer from 1 to 100000, got {it!r}")
    if int(s.samples_per_step) < 1:
        raise InputError(f"samples_per_step must be >= 1, got {s.samples_per_step}")
    if not 0.0 <= s.margin <= 0.5:
        raise InputError(f"margin must be in [0, 0.5], got {s.margin}")
    w_length, w_curvature, w_spacing, w_clearance = s.weights
    for name, v in (
        ("w_length", w_length),
        ("w_spacing", w_spacing),
        ("w_curvature", w_curvature),
        ("w_clearance", w_clearance),
    ):
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} must be a finite number >= 0, got {v}")
    if not (math.isfinite(s.learning_rate) and s.learning_rate > 0):
        raise InputError(f"learning_rate must be > 0, got {s.learning_rate}")
