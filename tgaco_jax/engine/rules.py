"""The choice rules of a walk step: which move one uniform draw picks from Eq. (6)'s weights.

* :data:`PROPORTIONAL` — the random proportional rule of Eq. (6), :func:`roulette` (every
  colony but ACS);
* :data:`PSEUDO_RANDOM` — Ant Colony System's pseudo-random proportional rule
  (:func:`pseudo_random_pick`, Dorigo & Stützle 2004, Eq. 3.17; :mod:`~tgaco_jax.engine.acs`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

__all__ = [
    "roulette",
    "pseudo_random_pick",
    "ChoiceRule",
    "PROPORTIONAL",
    "PSEUDO_RANDOM",
    "CHOICE_RULES",
]

_TRIU = np.triu(np.ones((26, 26), np.float32))  # (26, 26) c = w @ _TRIU is cumsum(w)


def roulette(w, mask, u):
    """The move drawn by the roulette wheel from weights ``w`` with one uniform ``u``: the
    first move whose cumulative weight exceeds ``u·Σw``, and always a candidate. The matmul's
    columns are not all summed in one order (its kernels block them), so the cumulative sums
    can step down by an ulp where the weights are zero, and a draw near the top can count past
    the last candidate or stop on a zero weight: such a move becomes the last candidate, as
    when ``u·Σw`` rounds up to ``Σw``. With no candidate the move is 25, and unused."""
    c = w @ _TRIU  # the cumulative sum as one small matmul (XLA CPU lowers cumsum slowly)
    pick = jnp.sum(c <= u * c[-1])
    # the last candidate as a plain max over the move numbers (XLA vectorises it; the argmax
    # of the reversed mask is a two-output reduction, a tenth of a step at 1,000 ants)
    last = jnp.max(jnp.where(mask, jnp.arange(26, dtype=jnp.int32), -1))
    last = jnp.where(last < 0, 25, last)
    move = jnp.minimum(pick, last).astype(jnp.int32)
    return jnp.where(mask[move], move, last).astype(jnp.int32)


def pseudo_random_pick(w, mask, u, q0):
    """Eq. (3.17) of Dorigo & Stützle (2004): the arg-max of the weights ``w`` among the
    candidates when ``u < q0`` (the first on a tie), else the roulette wheel of Eq. (6) with
    ``(u − q0)/(1 − q0)``."""
    greedy = jnp.argmax(jnp.where(mask, w, -1.0)).astype(jnp.int32)
    rest = (u - q0) / jnp.maximum(1.0 - q0, 1e-12)
    return jnp.where(u < q0, greedy, roulette(w, mask, rest)).astype(jnp.int32)


class ChoiceRule(NamedTuple):
    """A choice-rule plug-in: ``pick(w, mask, u, q0) -> move`` from one uniform ``u``."""

    name: str
    pick: Callable


#: Eq. (6): the roulette wheel over the weights (every colony but ACS).
PROPORTIONAL = ChoiceRule("proportional", lambda w, mask, u, q0: roulette(w, mask, u))
#: ACS's pseudo-random proportional rule.
PSEUDO_RANDOM = ChoiceRule("pseudo_random", pseudo_random_pick)
#: Every choice rule by its ``Config.choice_rule`` name.
CHOICE_RULES: dict[str, ChoiceRule] = {r.name: r for r in (PROPORTIONAL, PSEUDO_RANDOM)}
