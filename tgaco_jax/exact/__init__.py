"""The exact searches in compiled code (numba): A* over cells or (cell, move) states
(:mod:`~tgaco_jax.exact.states`) and the geodesic field's Dijkstra
(:mod:`~tgaco_jax.exact.field`), each kernel module self-contained.

Numba compiles a kernel on its first call in a process, or loads it from its cache (beside
the source, ``__pycache__``); :func:`ready` does that ahead of a planner's timed search, so
that the seconds are a result's ``compile_s`` and never its ``runtime_s``.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["ready"]

_READY: set[str] = set()


def ready(*, search: bool = False, field: bool = False) -> float:
    """Compile or load the kernels asked for (``search``: A* and the state search;
    ``field``: the geodesic field) with a query of two cells each; the seconds it took, 0
    for kernels this process already has."""
    search, field = search and "search" not in _READY, field and "field" not in _READY
    if not (search or field):
        return 0.0
    t0 = time.perf_counter()
    if search:
        # numba loads with the kernel: only when an exact search is about to run
        from .states import run_search

        run_search(np.zeros(2, np.uint32), (1, 1, 2), 0, 1, [0], np.zeros((1, 26)))
        _READY.add("search")
    if field:
        # numba (and JAX) load with the kernel: only when a geodesic field is about to be made
        from ..engine.geodesic import geodesic_field

        # one signature: the rule and the starts are data of the kernel, not its types
        geodesic_field(np.zeros((1, 1, 2), np.uint32), (0, 0, 0), [(0, 0, 1)], rule="strict")
        _READY.add("field")
    return time.perf_counter() - t0
