"""Ant Colony System's plug-ins (Dorigo & Gambardella 1997; Dorigo & Stützle 2004, §3.4.1).

ACS changes three things of the Ant System, each a plug-in here, so that any colony can
take any of them:

* the **pseudo-random proportional rule** (:data:`~tgaco_jax.engine.rules.PSEUDO_RANDOM`,
  Eq. 3.17, in :mod:`~tgaco_jax.engine.rules`): with
  probability ``q0`` the move of the largest weight ``τ^α·η^β`` (the lowest move number
  on a tie), else the random proportional rule of Eq. (6) — the ``proportional`` rule
  every other colony uses. One uniform ``u`` decides both: ``u < q0`` takes the arg-max,
  else the roulette draws with ``(u − q0)/(1 − q0)``, itself uniform on [0, 1); so
  ``q0 = 0`` is the roulette with ``u`` itself and ``q0 = 1`` the arg-max always;
* the **local update** (:data:`LOCAL_ACS`, Eq. 3.18): an ant that moves along an edge (or,
  with node pheromone, into a cell) sets its τ to ``(1 − ξ)·τ + ξ·τ0`` at once, so the ants
  that follow are less drawn to it. The colony walks in **lockstep**: step k of every ant,
  then the local updates of all the moves of step k together; ``k`` ants on one entry in
  one step apply the rule ``k`` times, ``τ0 + (1 − ξ)^k·(τ − τ0)``, which is what the
  sequential rule gives in any order (the updates commute: affine maps with one fixed
  point). With one ant, lockstep is the sequential rule;
* **evaporation where deposited** (``Config.evaporation = "deposited"``,
  :func:`deposited_update`, Eq. 3.19): the global update ``τ ← (1 − ρ)·τ + ρ·Δτ`` touches
  only the entries a deposit lands on (ACS: the best-so-far path's, the ``acs`` deposit
  rule of :mod:`~tgaco_jax.engine.deposits`); every other entry keeps its τ.

These colonies read τ from the store as it is (no clock of lazy evaporation, no table of
log τ: the walk changes it) and keep it dense, one entry an edge or a cell.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax.numpy as jnp

from .ant import WALKING, AntState
from .pheromone import TauState

__all__ = [
    "LocalUpdate",
    "LOCAL_NONE",
    "LOCAL_ACS",
    "LOCAL_UPDATES",
    "acs_local_update",
    "deposited_update",
]


def acs_local_update(tau: TauState, before: AntState, after: AntState, node: bool, tau0, xi):
    """Eq. (3.18) of Dorigo & Stützle (2004) for one lockstep of the colony (module
    docstring): every ant that moved forward from ``before`` to ``after`` updates the edge
    it used (``node``: the cell it entered) to ``τ0 + (1 − ξ)^k·(τ − τ0)``, ``k`` the ants on
    that entry in this step."""
    fwd = (before.status == WALKING) & (after.depth == before.depth + 1)
    move = jnp.take_along_axis(after.moves, after.depth[:, None], axis=1)[:, 0]
    idx = after.pos if node else before.pos * 26 + move
    idx = jnp.where(fwd, idx, -1)
    srt = jnp.sort(idx)  # the ants on one entry: its run in the sorted entries
    k = jnp.searchsorted(srt, idx, side="right") - jnp.searchsorted(srt, idx, side="left")
    flat = tau.store.reshape(-1)
    cur = flat[jnp.clip(idx, 0, flat.shape[0] - 1)]
    new = tau0 + jnp.power(1.0 - xi, k.astype(jnp.float32)) * (cur - tau0)
    flat = flat.at[jnp.where(fwd, idx, flat.shape[0])].set(new, mode="drop")
    return tau._replace(store=flat.reshape(tau.store.shape))


class LocalUpdate(NamedTuple):
    """A local-update plug-in: whether the colony walks in lockstep with an update of τ
    after every step (``update(tau, before, after, node, tau0, xi) -> tau``)."""

    name: str
    active: bool
    update: Callable


#: No update during the walk (every colony but ACS).
LOCAL_NONE = LocalUpdate("none", False, lambda tau, before, after, node, tau0, xi: tau)
#: ACS's local update, in lockstep.
LOCAL_ACS = LocalUpdate("acs", True, acs_local_update)
#: Every local update by its ``Config.local_update`` name.
LOCAL_UPDATES: dict[str, LocalUpdate] = {u.name: u for u in (LOCAL_NONE, LOCAL_ACS)}


def deposited_update(state: TauState, entries, cells, moves, depth, amount, rho, tau_min, tau_max):
    """Eq. (3.19) of Dorigo & Stützle (2004), on a dense store read as it is: every entry a
    deposit lands on evaporates once, ``τ ← (1 − ρ)·τ``, then receives the deposits
    (``Σ amount``) and is capped at ``τ_max``; the other entries keep their τ. The arguments
    are :func:`~tgaco_jax.engine.pheromone.deposit_paths`'s; ``tau_min`` is applied where τ
    is read, as for every store.

    ``cells``, ``moves``: padded stacks ``int32[P, S+1]`` (or sequences of them, joined),
    ``depth int32[P]``, ``amount float32[P]``; ``entries`` the layout's. The clock moves on
    (``t + 1``) but no read decays with it (the colony reads with ``log(1 − ρ) = 0``)."""
    cells = jnp.concatenate(tuple(cells), 0) if isinstance(cells, list | tuple) else cells
    moves = jnp.concatenate(tuple(moves), 0) if isinstance(moves, list | tuple) else moves
    width = cells.shape[1]
    cols = jnp.arange(width, dtype=jnp.int32)
    nxt = jnp.concatenate([moves[:, 1:], moves[:, -1:]], 1)
    idx, val = entries(cells, nxt, cols, depth, amount)
    flat = state.store.reshape(-1)
    at = jnp.where(idx < 0, flat.shape[0], idx)
    cur = flat[jnp.clip(idx, 0, flat.shape[0] - 1)]
    flat = flat.at[at].set(cur * (1.0 - rho), mode="drop")
    flat = flat.at[at].add(val, mode="drop")
    cap = jnp.minimum(tau_max, jnp.finfo(jnp.float32).max)
    flat = flat.at[at].set(jnp.minimum(flat[jnp.clip(idx, 0, flat.shape[0] - 1)], cap), mode="drop")
    return state._replace(store=flat.reshape(state.store.shape), t=state.t + 1)
