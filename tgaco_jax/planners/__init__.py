"""Every planner, registered by name (see :mod:`~tgaco_jax.planners.registry`).

* ``tgaco``, ``aco``, ``tgaco-plus``: the colonies (:mod:`~tgaco_jax.planners.colony`, one
  engine with the plug-ins of each algorithm's preset);
* ``astar``: the exact shortest path (:mod:`~tgaco_jax.planners.astar`);
* ``optimal``: the exact optimum of Eq. (1) (:mod:`~tgaco_jax.planners.optimal`).

To add a planner, write ``plan(world, problem, *, params, config, seed, memory_budget_mb)
-> PlanResult`` and call :func:`register` with a :class:`Planner`.
"""

from __future__ import annotations

import functools

from ..exact.status import PAGE
from ..memory import budget_bytes, check_memory, map_bytes, search_bytes
from ..params import ALGORITHM_PRESETS
from .astar import astar_limit_hint, plan_astar
from .optimal import plan_optimal
from .registry import PLANNERS, Planner, checked, get_planner, register

__all__ = ["PLANNERS", "Planner", "checked", "get_planner", "register"]


def _colony(world, problem, *, algorithm: str, params=None, config=None, seed: int = 0, **kw):
    from .colony import plan_colony  # imports JAX: only when a colony plans

    return plan_colony(
        world, problem, algorithm=algorithm, params=params, config=config, seed=seed, **kw
    )


def _exact_cap(name: str, world, memory_budget_mb) -> int:
    """The memory cap of an exact search: the budget less the map's own memory, checked
    before the search (a map whose own memory and a first page of the search do not fit is
    refused). The search stops at the cap, failing with a message that says so; the most it
    can need is :func:`~tgaco_jax.memory.exact_bytes`."""
    shape = world.occupancy.shape
    budget = budget_bytes(memory_budget_mb)
    check_memory(
        f"{name} on a {'x'.join(map(str, shape))} map",
        map_bytes(shape) + search_bytes(PAGE),
        budget,
        explicit=memory_budget_mb is not None,
    )
    return budget - map_bytes(shape)


def _astar(world, problem, *, memory_budget_mb=None, **kw):

    return plan_astar(world, problem, max_bytes=_exact_cap("astar", world, memory_budget_mb), **kw)


def _optimal(world, problem, *, memory_budget_mb=None, **kw):

    cap = _exact_cap("optimal", world, memory_budget_mb)
    return plan_optimal(world, problem, max_bytes=cap, **kw)


def _astar_hint(msg: str) -> str:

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
