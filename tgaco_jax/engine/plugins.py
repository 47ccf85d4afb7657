"""The plug-ins of a colony, chosen once from the static config.

A colony algorithm is the shared walk and iteration loop plus small, static plug-ins, each
a NamedTuple of functions (the way optax composes a ``GradientTransformation``):

* a heuristic (:mod:`~tgaco_jax.engine.heuristics`): target guidance Eqs. (8)–(9), the goal
  distance, or the step length of Eq. (5);
* a pheromone layout (:mod:`~tgaco_jax.engine.pheromone`): node (Eq. 10) or edge (Eq. 7);
* a deposit rule and its measure (:mod:`~tgaco_jax.engine.pheromone`,
  :mod:`~tgaco_jax.engine.deposits`): Eq. (11), the Ant System of Eq. (7), the elitist or the
  rank-based Ant System, dividing Q by the length or by f;
* a deadlock policy (:mod:`~tgaco_jax.engine.deadlock`): backtracking (§3.3), with or
  without releasing the dead marks, or fail;
* a bias (:mod:`~tgaco_jax.engine.bias`): TGACO-plus's turn terms and geodesic pull;
* pheromone bounds (:mod:`~tgaco_jax.engine.bounds`): fixed, or MAX–MIN Ant System's;
* a choice rule (:mod:`~tgaco_jax.engine.rules`) and an update during the walk
  (:mod:`~tgaco_jax.engine.acs`): Eq. (6)'s roulette and none, or Ant Colony System's.

:func:`plugins_for` maps the names in a :class:`~tgaco_jax.params.Config` to them. A new
variant is one new object in the plug-in's module, registered in its table.
"""

from __future__ import annotations

from typing import NamedTuple

from .acs import LOCAL_UPDATES, LocalUpdate
from .bias import Bias, bias_for
from .bounds import BOUNDS, Bounds
from .deadlock import Deadlock, deadlock_for
from .deposits import DEPOSIT_RULES
from .heuristics import HEURISTICS, Heuristic
from .pheromone import MEASURES, PHEROMONES, DepositMeasure, DepositRule, Pheromone
from .rules import CHOICE_RULES, ChoiceRule

__all__ = ["Plugins", "plugins_for"]


class Plugins(NamedTuple):
    """The static plug-ins of one colony algorithm (hashable: a jit static argument)."""

    heuristic: Heuristic
    pheromone: Pheromone
    deposit: DepositRule
    deadlock: Deadlock
    #: what ranks the ants and what a deposit divides Q by (Eqs. 7, 11: L; or f)
    measure: DepositMeasure
    #: TGACO-plus's extra terms of Eq. (6)
    bias: Bias
    #: the pheromone bounds: fixed, or MMAS's (they follow the best path; restarts)
    bounds: Bounds
    #: the choice rule: Eq. (6)'s roulette, or ACS's pseudo-random proportional rule
    rule: ChoiceRule
    #: an update of τ during the walk: none, or ACS's local update (in lockstep)
    local: LocalUpdate


def plugins_for(config) -> Plugins:
    """The plug-ins named by ``config`` (a :class:`~tgaco_jax.params.Config`)."""
    return Plugins(
        heuristic=HEURISTICS[config.heuristic],
        pheromone=PHEROMONES[config.pheromone],
        deposit=DEPOSIT_RULES[config.deposit],
        deadlock=deadlock_for(config.deadlock, config.dead_marks),
        measure=MEASURES[config.deposit_measure],
        bias=bias_for(config.geo_field, config.geo_scale),
        bounds=BOUNDS[config.bounds],
        rule=CHOICE_RULES[config.choice_rule],
        local=LOCAL_UPDATES[config.local_update],
    )
