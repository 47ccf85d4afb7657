"""``plan``: one call for every planner, from a map name, file, :class:`MapData` or array."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .maps import MapData, default_endpoints, load_map
from .metrics import ANGLE_TOL_DEG, check_path
from .params import PAPER_DEFAULTS, Config, Params, check_seed, preset
from .planners.colony import COLONY_ALGORITHMS, plan_colony, resolve
from .result import PlanResult, failed_result
from .world import MOVE_PITCH_DEG, N_MOVES, World, as_occupancy, check_rule, make_world

__all__ = ["ALGORITHMS", "exact_value", "plan", "prepare_world", "resolve_map"]

#: Every planner ``plan`` offers.
ALGORITHMS: tuple[str, ...] = COLONY_ALGORITHMS + ("astar", "optimal")


def resolve_map(map_spec) -> MapData:
    """A :class:`MapData` from a built-in name, a file path, a ``MapData``, a ``World`` or an array."""
    if isinstance(map_spec, MapData):
        return map_spec
    if isinstance(map_spec, World):
        return MapData(
            name="world",
            occupancy=as_occupancy(map_spec.occupancy),
            start=map_spec.start,
            goal=map_spec.goal,
        )
    if isinstance(map_spec, str | Path):
        return load_map(map_spec)
    return MapData(name="array", occupancy=as_occupancy(map_spec), start=None, goal=None)


def prepare_world(map_spec, start=None, goal=None, rule: str = "strict") -> tuple[MapData, World]:
    """Load and validate a map and its endpoints; the map's own or the opposite corners by default.

    A :class:`World` made under the same rule, with no other endpoints asked for, is used as
    it is (its legal-move mask is not computed again).
    """
    md = resolve_map(map_spec)
    if isinstance(map_spec, World) and map_spec.rule == rule:
        same = all(
            c is None or np.array_equal(np.asarray(c), own)
            for c, own in ((start, map_spec.start), (goal, map_spec.goal))
        )
        if same:
            return md, map_spec
    s, g = start, goal
    if s is None or g is None:
        if md.start is not None and md.goal is not None:
            ds, dg = md.start, md.goal
        else:
            ds, dg = default_endpoints(md.occupancy)
        s = ds if s is None else s
        g = dg if g is None else g
    return md, make_world(md.occupancy, s, g, rule)


def exact_value(algorithm: str, params, name: str) -> float:
    """The caller's own value of parameter ``name`` (float64): results are scored with it,
    not with the float32 value the engine runs on. From ``params`` (a dict or
    :class:`Params`), else the algorithm's preset, else the defaults."""
    if isinstance(params, Mapping) and name in params:
        return float(params[name])
    if isinstance(params, Params):
        return float(getattr(params, name))
    preset_value = preset(algorithm)[1].get(name) if algorithm in COLONY_ALGORITHMS else None
    return float(PAPER_DEFAULTS[name] if preset_value is None else preset_value)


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
      params: dynamic parameters (a dict of overrides or :class:`Params`). The exact
        planners use ``lambda1``/``lambda2`` (the score), the pitch limit (A* and optimal
        search under it) and the turn limit (optimal searches under it); a returned path is
        checked against every limit, and one that breaks a limit the planner cannot search
        under (A*: turns; both: L_max beyond the shortest length) is a failure that says so.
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
    seed = check_seed(seed)
    if isinstance(params, Mapping):
        for k, v in params.items():
            if np.ndim(v) != 0:
                raise ValueError(
                    f"params[{k!r}] must be one number for plan(); use tgaco_jax.sweep for several values"
                )
    colony = algorithm in COLONY_ALGORITHMS
    cfg, p = resolve(algorithm if colony else "tgaco", params, config)
    if rule is not None:
        cfg = cfg.replace(rule=check_rule(rule))
    md, world = prepare_world(map_spec, start, goal, cfg.rule)

    def exact(name: str) -> float:
        return exact_value(algorithm, params, name)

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

        # the pitch limit is a property of single moves: mask them out, and A* stays exact
        pitch_ok = MOVE_PITCH_DEG <= exact("max_pitch_deg") + ANGLE_TOL_DEG
        bits = np.uint32(sum(1 << m for m in range(N_MOVES) if pitch_ok[m]))
        res = astar(
            world.occupancy, world.start, world.goal, rule=cfg.rule, legal=world.legal & bits
        )
        if not res.success and not pitch_ok.all():
            res.message += f" with moves of pitch <= {exact('max_pitch_deg'):g} deg"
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
    if res.success and not colony:
        # A* minimises distance and optimal f; neither searches under every limit (A*: not
        # the turn limit, nor L_max when the shortest path is too long; optimal: not L_max).
        # A path that breaks a limit is no answer: say which, and what to use instead.
        problem = check_path(
            res.path,
            world.occupancy,
            world.start,
            world.goal,
            rule=cfg.rule,
            max_turn_deg=exact("max_turn_deg"),
            max_pitch_deg=exact("max_pitch_deg"),
            l_max=exact("l_max"),
        )
        if problem is not None:
            hint = (
                "algorithm 'optimal' searches under the turn limit"
                if algorithm == "astar" and "turn" in problem
                else f"{algorithm} does not search under this limit; a colony (tgaco) does"
            )
            if algorithm == "astar" and "length" in problem:
                hint = "the shortest path is longer than l_max, so no path fits"
            res = failed_result(
                algorithm,
                f"the {'shortest' if algorithm == 'astar' else 'f-optimal'} path breaks a limit: {problem}; {hint}",
                runtime_s=res.runtime_s,
                extras=res.extras,
            )
    res.extras.setdefault("map", md.name)
    return res
