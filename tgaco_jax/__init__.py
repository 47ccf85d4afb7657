"""tgaco-jax: 3D UAV path planning on voxel grids with TGACO, compiled and batched with JAX.

The public API, by name::

    plan, ALGORITHMS            one call for every planner (tgaco, aco, tgaco-plus, astar, optimal)
    sweep, SweepResult, SweepSpec, load_sweep_config
                                batched (parameter set × seed) runs in one compiled, sharded call
    (tgaco_jax.tune.tune, TuneResult: evolution-strategies tuning with optax, kept in its module)
    load_map, list_maps, save_map, MapData     maps: built-ins, .npy/.npz/.3dmap files
    make_world, legal_move_mask, World, MOVES, CORNER_RULES      the world model (§2.1)
    check_path, is_valid_path, path_metrics    metrics and the validity check (Eqs. 1–4)
    Config, Params, make_params                static config and dynamic parameters
    PlanResult                                 what every planner returns
    smooth, SmoothResult                       flyable trajectories from grid paths
    plot_paths, plot_convergence               pictures (matplotlib, imported lazily)
"""

from .api import ALGORITHMS, plan
from .batch import SweepResult, SweepSpec, load_sweep_config, sweep
from .maps import MapData, list_maps, load_map, save_map
from .metrics import check_path, is_valid_path, path_metrics
from .params import Config, Params, make_params
from .result import PlanResult
from .smooth import SmoothResult, smooth
from .viz import plot_convergence, plot_paths
from .world import CORNER_RULES, MOVES, World, legal_move_mask, make_world

__version__ = "0.1.0"

__all__ = [
    "ALGORITHMS",
    "CORNER_RULES",
    "MOVES",
    "Config",
    "MapData",
    "Params",
    "PlanResult",
    "SmoothResult",
    "SweepResult",
    "SweepSpec",
    "World",
    "check_path",
    "is_valid_path",
    "legal_move_mask",
    "load_sweep_config",
    "list_maps",
    "load_map",
    "make_params",
    "make_world",
    "path_metrics",
    "plan",
    "plot_convergence",
    "plot_paths",
    "save_map",
    "smooth",
    "sweep",
]
