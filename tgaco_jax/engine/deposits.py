"""The deposit rules of the Ant System family beside TGACO's Eq. (11) and the Ant System's Eq. (7).

Each rule is a :class:`~tgaco_jax.engine.pheromone.DepositRule`: from the iteration's
ants (their cost by the deposit measure, L or f, and whether they arrived) and the
best-so-far path it says how much each ant's path and the best-so-far path deposit; the
colony then evaporates and deposits as for every rule
(:func:`~tgaco_jax.engine.pheromone.deposit_paths`). Definitions and default parameters
follow Dorigo & Stützle, *Ant Colony Optimization* (MIT Press, 2004), §3.3–3.4, and
Stützle's ACOTSP reference code:

* :func:`elitist_amounts` — Elitist Ant System (EAS, §3.3.2): every ant as in the Ant System,
  and the best-so-far path ``e`` times more, ``e·Q/L_bs``;
* :func:`rank_amounts` — rank-based Ant System (AS_rank, §3.3.3): the ``w − 1`` best ants of
  the iteration deposit by rank, ``(w − r)·Q/L_r``, and the best-so-far path ``w·Q/L_bs``;
* :func:`max_min_amounts` — MAX–MIN Ant System (MMAS, §3.3.4): the iteration-best ant alone,
  ``Q/L_ib``, with the bounds and restarts of :mod:`~tgaco_jax.engine.bounds`;
* :func:`acs_amounts` — Ant Colony System's global update (§3.4.1): the best-so-far path
  alone, ``ρ·Q/L_bs`` (with the local update and the choice rule of
  :mod:`~tgaco_jax.engine.acs`).

``Q`` is the colony's ``q`` (the book's rules deposit ``1/L``: ``Q = 1``); ``L`` is the cost
by the deposit measure (the length, or f of Eq. 1).
"""

from __future__ import annotations

import jax.numpy as jnp

from .pheromone import DEPOSITS, DepositRule, deposit_amount

__all__ = [
    "elitist_amounts",
    "rank_amounts",
    "max_min_amounts",
    "acs_amounts",
    "ACS_RULE",
    "ELITIST_RULE",
    "RANK_RULE",
    "MAX_MIN_RULE",
    "DEPOSIT_RULES",
]


def elitist_amounts(early, params, cost, success, best_cost):
    """Elitist Ant System (Dorigo & Stützle 2004, §3.3.2, Eq. 3.10): every successful ant k
    deposits ``Q / L_k`` (the Ant System's Eq. 3.3) and the best-so-far path ``e·Q / L_bs``,
    ``e = params.elite``. Returns ``(ant_amounts float32[A], best_amount float32[])``."""
    ants = deposit_amount(params.q, cost, success)
    best = params.elite * deposit_amount(params.q, best_cost, jnp.isfinite(best_cost))
    return ants, best.astype(jnp.float32)


def rank_amounts(early, params, cost, success, best_cost):
    """Rank-based Ant System (Dorigo & Stützle 2004, §3.3.3, Eq. 3.11): the iteration's ants
    ranked by cost (ties by index), the ``w − 1`` best successful ones deposit
    ``(w − r)·Q / L_r`` at rank ``r = 1 … w − 1``, and the best-so-far path ``w·Q / L_bs``,
    ``w = params.ranks``. Returns ``(ant_amounts float32[A], best_amount float32[])``."""
    order = jnp.argsort(jnp.where(success, cost, jnp.inf), stable=True)
    rank = jnp.zeros_like(order).at[order].set(jnp.arange(1, order.shape[0] + 1))
    w = params.ranks
    paid = success & (rank <= w - 1)
    ants = jnp.where(paid, (w - rank) * deposit_amount(params.q, cost, paid), 0.0)
    best = w * deposit_amount(params.q, best_cost, jnp.isfinite(best_cost))
    return ants.astype(jnp.float32), best.astype(jnp.float32)


def max_min_amounts(early, params, cost, success, best_cost):
    """MAX–MIN Ant System (Stützle & Hoos 2000; Dorigo & Stützle 2004, §3.3.4, Eq. 3.14):
    only the iteration-best ant deposits, ``Q / L_ib`` (the least cost, the lower index on a
    tie); the best-so-far path deposits nothing of its own. The bounds and restarts are the
    ``max_min`` bounds plug-in's (:mod:`~tgaco_jax.engine.bounds`). Returns
    ``(ant_amounts float32[A], 0)``."""
    c = jnp.where(success, cost, jnp.inf)
    best_ant = (jnp.arange(c.shape[0]) == jnp.argmin(c)) & success
    return deposit_amount(params.q, cost, best_ant), jnp.float32(0.0)


def acs_amounts(early, params, cost, success, best_cost):
    """Ant Colony System's global update (Dorigo & Stützle 2004, §3.4.1, Eq. 3.19): only the
    best-so-far path deposits, ``ρ·Q / L_bs`` (the ``ρ·Δτ`` of ``τ ← (1 − ρ)·τ + ρ·Δτ``; with
    ``evaporation = "deposited"`` only its entries evaporate). Returns ``(0, best_amount)``."""
    best = params.rho * deposit_amount(params.q, best_cost, jnp.isfinite(best_cost))
    return jnp.zeros_like(cost, jnp.float32), best.astype(jnp.float32)


#: EAS: the Ant System plus ``e`` times the best-so-far path.
ELITIST_RULE = DepositRule("elitist", elitist_amounts)
#: AS_rank: the ``w − 1`` best ants by rank and ``w`` times the best-so-far path.
RANK_RULE = DepositRule("rank", rank_amounts)
#: MMAS: the iteration-best ant alone.
MAX_MIN_RULE = DepositRule("max_min", max_min_amounts)
#: ACS: the best-so-far path alone, ρ·Q/L_bs.
ACS_RULE = DepositRule("acs", acs_amounts)
#: Every deposit rule by its ``Config.deposit`` name (the two of ``pheromone`` and these).
DEPOSIT_RULES: dict[str, DepositRule] = {
    **DEPOSITS,
    **{r.name: r for r in (ELITIST_RULE, RANK_RULE, MAX_MIN_RULE, ACS_RULE)},
}
