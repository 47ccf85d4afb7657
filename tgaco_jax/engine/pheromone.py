"""Pheromone layouts and updates: node pheromone (Eqs. 10–11) and edge pheromone (Eq. 7).

Paths arrive as padded stacks: ``cells int32[A, S+1]`` (flat cell indices), ``moves
int32[A, S+1]`` (``moves[a, d]`` = the move that entered ``cells[a, d]``), and ``depth
int32[A]`` (the path is ``cells[a, :depth+1]``). Each path visits a cell at most once, so
a scatter-add deposits on each of its cells (or edges) exactly once.
"""

from __future__ import annotations

import jax.numpy as jnp

__all__ = [
    "F_FLOOR",
    "init_tau",
    "evaporate",
    "node_deposit",
    "edge_deposit",
    "clip_tau",
    "deposit_amount",
    "tgaco_amounts",
]

#: The smallest objective a deposit divides by.
F_FLOOR = 1e-3


def init_tau(layout: str, n_cells: int, tau0):
    """τ0 everywhere: ``float32[N]`` (node) or ``float32[N, 26]`` (edge)."""
    shape = (n_cells,) if layout == "node" else (n_cells, 26)
    return jnp.full(shape, tau0, dtype=jnp.float32)


def evaporate(tau, rho):
    """The first term of Eqs. (7) and (10): ``τ ← (1 − ρ)·τ``."""
    return tau * (1.0 - rho)


def clip_tau(tau, tau_min, tau_max):
    """Optional bounds ``[τ_min, τ_max]`` (0 and ∞ leave τ unbounded), and never above the
    largest float32: an overflow to ∞ would make every log-weight infinite."""
    return jnp.clip(tau, tau_min, jnp.minimum(tau_max, jnp.finfo(jnp.float32).max))


def _path_mask(depth, width):
    return jnp.arange(width)[None, :] <= depth[:, None]  # (A, S+1)


def node_deposit(tau, cells, depth, amount):
    """``Δτ_j = Σ_k amount_k`` over the paths k passing node j (Eqs. 10–11).

    ``amount float32[A]``; a zero amount deposits nothing (failed ants).
    """
    n = tau.shape[0]
    on = _path_mask(depth, cells.shape[1]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells, n)  # out of range -> dropped
    val = jnp.broadcast_to(amount[:, None], cells.shape)
    return tau.at[idx.ravel()].add(val.ravel(), mode="drop")


def edge_deposit(tau, cells, moves, depth, amount):
    """``Δτ_ij = Σ_k amount_k`` over the paths k using edge (i, move) (Eq. 7).

    The edge of step d is ``(cells[d], moves[d+1])``.
    """
    n = tau.shape[0]
    width = cells.shape[1]
    on = (jnp.arange(width - 1)[None, :] < depth[:, None]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells[:, :-1] * 26 + moves[:, 1:], n * 26)
    val = jnp.broadcast_to(amount[:, None], idx.shape)
    flat = tau.reshape(-1).at[idx.ravel()].add(val.ravel(), mode="drop")
    return flat.reshape(tau.shape)


def deposit_amount(q, f, ok):
    """``Q / f`` for the ants with ``ok``, else 0. ``f`` is floored at :data:`F_FLOOR`, so that
    a path of objective 0 (λ1 = 0 on a straight path) deposits a large but finite amount."""
    return jnp.where(ok, q / jnp.maximum(jnp.where(ok, f, 1.0), F_FLOOR), 0.0).astype(jnp.float32)


def tgaco_amounts(early, q, f_ants, success, f_best):
    """Eq. (11): who deposits how much.

    Early iterations: only the best-so-far path, ``Q / f_best``. Middle and late: every
    successful ant k, ``Q / f_k``. Returns ``(ant_amounts float32[A], best_amount float32[])``.
    """
    ants = deposit_amount(q, f_ants, success & ~early)
    best = deposit_amount(q, f_best, early & jnp.isfinite(f_best))
    return ants, best
