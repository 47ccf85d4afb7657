"""tgaco-jax: 3D UAV path planning on voxel grids with TGACO, compiled and batched with JAX.

The public API, by name::

    plan, ALGORITHMS            one call for every planner (tgaco, aco, tgaco-plus, astar, optimal)
    plan_many                   many start/goal pairs on one map, the colonies in one compiled call
    sweep, SweepResult, SweepSpec, load_sweep_config
                                batched (parameter set × seed) runs in one compiled, sharded call
    (tgaco_jax.tune.tune, TuneResult: evolution-strategies tuning with optax, kept in its module)
    load_map, list_maps, save_map, MapData     maps: built-ins, .npy/.npz/.3dmap files
    make_world, legal_move_mask, World, MOVES, CORNER_RULES      the world model (§2.1)
    inflate                                    obstacles grown by a vehicle's radius
    check_path, is_valid_path, path_metrics    metrics and the validity check (Eqs. 1–4)
    Config, ColonyParams, make_colony_params   static config and colony parameters
    Problem, make_problem                      the problem: Eq. (1) weights and Eqs. (2)-(4) limits
    PlanResult, load_result                    what every planner returns; read a --json file back
    smooth, smooth_many, SmoothResult          flyable trajectories from grid paths
    plot_paths, plot_convergence, plot_speed   pictures (matplotlib, imported lazily)
    write_html                                 an interactive 3D view (plotly, the viz extra)
"""

from typing import Any

from .maps import MapData, list_maps, load_map, save_map
from .metrics import check_path, is_valid_path, path_metrics
from .params import ColonyParams, Config, make_colony_params
from .problem import Problem, make_problem
from .result import PlanResult, load_result

# imported now (JAX with it): the package `tgaco_jax.smooth` and its function `smooth` share a
# name, and a lazy import would leave the module where the function belongs
from .smooth import SmoothResult, smooth, smooth_many  # noqa: E402
from .world import CORNER_RULES, MOVES, World, inflate, legal_move_mask, make_world

#: names imported on first use: they pull in JAX (the planners), the batch machinery or
#: matplotlib (viz), which ``import tgaco_jax`` need not pay for (``tgaco --help`` stays fast)
_LAZY = {
    "ALGORITHMS": "api",
    "plan": "api",
    "plan_many": "many",
    "SweepResult": "batch",
    "SweepSpec": "batch",
    "load_sweep_config": "batch",
    "sweep": "batch",
    "plot_convergence": "viz",
    "plot_paths": "viz",
    "plot_speed": "viz",
    "write_html": "viz",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__version__ = "0.1.0"

__all__ = [
    "ALGORITHMS",
    "CORNER_RULES",
    "MOVES",
    "Config",
    "MapData",
    "ColonyParams",
    "Problem",
    "PlanResult",
    "SmoothResult",
    "SweepResult",
    "SweepSpec",
    "World",
    "check_path",
    "inflate",
    "is_valid_path",
    "legal_move_mask",
    "load_sweep_config",
    "list_maps",
    "load_map",
    "load_result",
    "make_colony_params",
    "make_problem",
    "make_world",
    "path_metrics",
    "plan",
    "plan_many",
    "plot_convergence",
    "plot_paths",
    "save_map",
    "smooth",
    "smooth_many",
    "sweep",
]
