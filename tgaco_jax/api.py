"""``plan``: one call for every planner, from a map name, file, :class:`MapData` or array."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .maps import MapData, default_endpoints, load_map
from .params import PAPER_DEFAULTS, Config, Params, preset
from .planners.colony import COLONY_ALGORITHMS, plan_colony, resolve
from .result import PlanResult
from .world import World, as_occupancy, check_rule, make_world

__all__ = ["ALGORITHMS", "plan", "prepare_world", "resolve_map"]

#: Every planner ``plan`` offers.
ALGORITHMS: tuple[str, ...] = COLONY_ALGORITHMS + ("astar", "optimal")


def resolve_map(map_spec) -> MapData:
    """A :class:`MapData` from a built-in name, a file path, a ``MapData`` or an array."""
    if isinstance(map_spec, MapData):
        return map_spec
    if isinstance(map_spec, str | Path):
        return load_map(map_spec)
    return MapData(name="array", occupancy=as_occupancy(map_spec), start=None, goal=None)


def prepare_world(map_spec, start=None, goal=None, rule: str = "strict") -> tuple[MapData, World]:
    """Load and validate a map and its endpoints; the map's own or the opposite corners by default."""
    md = resolve_map(map_spec)
    s, g = start, goal
    if s is None or g is None:
        if md.start is not None and md.goal is not None:
            ds, dg = md.start, md.goal
        else:
            ds, dg = default_endpoints(md.occupancy)
        s = ds if s is None else s
        g = dg if g is None else g
    return md, make_world(md.occupancy, s, g, rule)


def plan(
    map_spec,
    start=None,
    goal=None,
    *,
    algorithm: str = "tgaco",
    params: Mapping[str, Any] | Params | None = None,
    config: Config | Mapping[str, Any] | None = None,
    seed: int = 0,
    rule: str | None = None,
) -> PlanResult:
    """Plan a path from ``start`` to ``goal`` on a map.

    Args:
      map_spec: a built-in map name (``tgaco maps`` lists them), a ``.npy``/``.npz``/
        ``.3dmap`` file, a :class:`~tgaco_jax.maps.MapData`, or a ``bool[X, Y, Z]`` array
        (True = blocked).
      start, goal: cells ``(x, y, z)``; default: the map's own, else the corners
        ``(0, 0, 0)`` and ``(X−1, Y−1, Z−1)``.
      algorithm: one of :data:`ALGORITHMS`.
      params: dynamic parameters (a dict of overrides or :class:`Params`); for the exact
        planners only ``lambda1``, ``lambda2``, ``max_turn_deg`` and ``max_pitch_deg`` matter.
      config: the static :class:`Config` of a colony, used as it is, or a dict of changes to
        the algorithm's preset (``aco``: edge pheromone, goal heuristic, no anti-deadlock,
        Ant System deposit; ``tgaco-plus``: the geodesic field).
      seed: the colony's random seed (the same seed gives the same path).
      rule: the corner rule; default ``config.rule`` (``strict``).

    Returns:
      a :class:`PlanResult`; ``success=False`` with a reason when no path was found.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}; allowed: {', '.join(ALGORITHMS)}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    colony = algorithm in COLONY_ALGORITHMS
    cfg, p = resolve(algorithm if colony else "tgaco", params, config)
    if rule is not None:
        cfg = cfg.replace(rule=check_rule(rule))
    md, world = prepare_world(map_spec, start, goal, cfg.rule)

    def exact(name: str) -> float:
        # results are scored in float64 with the caller's own numbers, not float32 ones
        if isinstance(params, Mapping) and name in params:
            return float(params[name])
        if isinstance(params, Params):
            return float(getattr(p, name))
        preset_value = preset(algorithm)[1].get(name) if colony else None
        return float(PAPER_DEFAULTS[name] if preset_value is None else preset_value)

    if colony:
        res = plan_colony(
            world,
            algorithm=algorithm,
            params=p,
            config=cfg,
            seed=int(seed),
            weights=(exact("lambda1"), exact("lambda2")),
        )
    elif algorithm == "astar":
        from .planners.astar import astar

        res = astar(world.occupancy, world.start, world.goal, rule=cfg.rule, legal=world.legal)
        if res.success:  # score the shortest path with the caller's weights of Eq. (1)
            res.objective = exact("lambda1") * res.distance + exact("lambda2") * res.total_angle_deg
    else:
        from .planners.optimal import optimal

        res = optimal(
            world.occupancy,
            world.start,
            world.goal,
            rule=cfg.rule,
            lambda1=exact("lambda1"),
            lambda2=exact("lambda2"),
            max_turn_deg=exact("max_turn_deg"),
            max_pitch_deg=exact("max_pitch_deg"),
            legal=world.legal,
        )
    res.extras.setdefault("map", md.name)
    return res
