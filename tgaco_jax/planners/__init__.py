"""Every planner, registered by name (see :mod:`~tgaco_jax.planners.registry`).

* ``tgaco``, ``aco``, ``tgaco-plus``: the colonies (:mod:`~tgaco_jax.planners.colony`, one
  engine with the plug-ins of each algorithm's preset);
* ``astar``: the exact shortest path (:mod:`~tgaco_jax.planners.astar`);
* ``optimal``: the exact optimum of Eq. (1) (:mod:`~tgaco_jax.planners.optimal`).

To add a planner, write ``plan(world, problem, *, params, config, seed) -> PlanResult`` and
call :func:`register` with a :class:`Planner`.
"""

from __future__ import annotations

import functools

from ..params import ALGORITHM_PRESETS
from .registry import PLANNERS, Planner, checked, get_planner, register

__all__ = ["PLANNERS", "Planner", "checked", "get_planner", "register"]


def _colony(world, problem, *, algorithm: str, params=None, config=None, seed: int = 0):
    from .colony import plan_colony  # imports JAX: only when a colony plans

    return plan_colony(world, problem, algorithm=algorithm, params=params, config=config, seed=seed)


def _astar(world, problem, **kw):
    from .astar import plan_astar

    return plan_astar(world, problem, **kw)


def _optimal(world, problem, **kw):
    from .optimal import plan_optimal

    return plan_optimal(world, problem, **kw)


def _astar_hint(msg: str) -> str:
    from .astar import astar_limit_hint

    return astar_limit_hint(msg)


for _name in ALGORITHM_PRESETS:
    register(Planner(_name, "colony", functools.partial(_colony, algorithm=_name), "best colony"))
register(Planner("astar", "exact", _astar, "shortest", _astar_hint))
register(
    Planner(
        "optimal",
        "exact",
        _optimal,
        "f-optimal",
        lambda msg: "optimal does not search under this limit; a colony (tgaco) does",
    )
)
