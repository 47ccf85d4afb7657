"""Pheromone bounds plug-ins: fixed ``[τ_min, τ_max]``, or MAX–MIN Ant System's, which follow
the best-so-far path and restart the trails.

A :class:`Bounds` says, after each iteration's best-so-far update, the ``(τ_min, τ_max)``
that the iteration's deposit is clipped to and the next iteration's walks read τ with, and
whether the trails restart at ``τ_max``:

* :data:`FIXED` — the parameters ``tau_min`` and ``tau_max`` (0 and ∞ by default: none);
  never a restart. Every colony but MMAS.
* :data:`MAX_MIN` — MAX–MIN Ant System (Stützle & Hoos 2000; Dorigo & Stützle 2004, §3.3.4,
  Eqs. 3.12–3.13; ACOTSP): :func:`mmas_tau_max` ``= Q / (ρ·L_bs)``, :func:`mmas_tau_min`
  ``= τ_max·(1 − p_best^(1/n)) / ((avg − 1)·p_best^(1/n))`` with ``n`` the best-so-far
  path's moves (its decisions) and ``avg`` = 13, half the 26 moves of a cell (ACOTSP's
  ``avg`` is half a decision's candidates); the trails are set to ``τ_max`` after the
  iteration that finds the first path (ACOTSP initialises them to ``τ_max`` of a first
  tour) and again when the
  best-so-far path has not improved for ``restart`` iterations (:func:`mmas_restart`); the
  first path found sets them (the iterations before walk on ``tau0``).

Both bounds only grow over a run (the best-so-far L only falls; τ_min is held at its
largest so far, never above τ_max): so the lazy evaporation, which applies the current
``τ_min`` when a value is read (:mod:`~tgaco_jax.engine.pheromone`), stays equal to the eager
update that clips every entry every iteration.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax.numpy as jnp

__all__ = [
    "Bounds",
    "FIXED",
    "MAX_MIN",
    "BOUNDS",
    "MMAS_AVG",
    "mmas_tau_max",
    "mmas_tau_min",
    "mmas_restart",
]

#: MMAS's ``avg``: the mean number of candidates of a decision, half a cell's 26 moves.
MMAS_AVG = 13.0


def mmas_tau_max(q, rho, best_cost):
    """Eq. (3.12) of Dorigo & Stützle (2004), with the colony's Q: ``τ_max = Q / (ρ·L_bs)``,
    the trail an edge reaches when the best-so-far path deposits on it every iteration."""
    return q / (jnp.maximum(rho, 1e-6) * best_cost)


def mmas_tau_min(tau_max, p_best, n_moves):
    """Eq. (3.13) of Dorigo & Stützle (2004): ``τ_min = τ_max·(1 − p^(1/n)) / ((avg − 1)·
    p^(1/n))`` with ``p = p_best`` (the chance of building the best-so-far path once the
    trails converged) and ``n`` its decisions, ``avg =`` :data:`MMAS_AVG`."""
    root = jnp.power(p_best, 1.0 / jnp.maximum(n_moves, 1).astype(jnp.float32))
    return tau_max * (1.0 - root) / ((MMAS_AVG - 1.0) * root)


def mmas_restart(first, since, restart, found):
    """Whether the trails restart at ``τ_max`` after an iteration: after the one that found
    the first path (``first``: their initialisation, once a path gives ``τ_max``) and when
    the best-so-far path has not improved for ``restart`` iterations (Stützle & Hoos 2000,
    §4: re-initialisation on stagnation); never while no path is known (``found``)."""
    return found & (first | (since >= restart))


def _fixed_limits(params, best_cost, best_depth, prev):
    return jnp.stack([jnp.float32(params.tau_min), jnp.float32(params.tau_max)])


def _fixed_restart(params, first, since, found):
    return jnp.bool_(False)


def _max_min_limits(params, best_cost, best_depth, prev):
    """MMAS's bounds for the best-so-far ``best_cost`` (its path ``best_depth`` moves): the
    parameters' while no path is known. τ_max grows as the best-so-far cost falls; τ_min is
    held at its largest so far (``prev[0]``), never above τ_max."""
    found = jnp.isfinite(best_cost)
    tau_max = jnp.where(found, mmas_tau_max(params.q, params.rho, best_cost), params.tau_max)
    tau_min = mmas_tau_min(tau_max, params.p_best, best_depth)
    tau_min = jnp.where(found, jnp.minimum(jnp.maximum(tau_min, prev[0]), tau_max), params.tau_min)
    return jnp.stack([tau_min, tau_max]).astype(jnp.float32)


def _max_min_restart(params, first, since, found):
    return mmas_restart(first, since, params.restart, found)


class Bounds(NamedTuple):
    """A bounds plug-in (module docstring)."""

    name: str
    #: ``limits(params, best_cost, best_depth, prev float32[2]) -> float32[2]``: (τ_min, τ_max)
    limits: Callable
    #: ``restart(params, first, since, found) -> bool[]``: set every trail to τ_max now
    #: (``first``: this iteration found the first path; ``since``: iterations without a
    #: better one; ``found``: a path is known)
    restart: Callable
    #: whether a run may restart (a static switch: the fixed bounds never do)
    restarts: bool


#: The parameters' bounds, never a restart.
FIXED = Bounds("fixed", _fixed_limits, _fixed_restart, False)
#: MAX–MIN Ant System's bounds and restarts.
MAX_MIN = Bounds("max_min", _max_min_limits, _max_min_restart, True)
#: Every bounds plug-in by its ``Config.bounds`` name.
BOUNDS: dict[str, Bounds] = {b.name: b for b in (FIXED, MAX_MIN)}
