"""tgaco-jax: 3D UAV path planning on voxel grids with TGACO, compiled and batched with JAX."""

from .metrics import check_path, is_valid_path, path_metrics
from .params import Config, Params, make_params
from .result import PlanResult
from .world import CORNER_RULES, MOVES, World, legal_move_mask, make_world

__version__ = "0.1.0"

__all__ = [
    "CORNER_RULES",
    "MOVES",
    "Config",
    "Params",
    "PlanResult",
    "World",
    "check_path",
    "is_valid_path",
    "legal_move_mask",
    "make_params",
    "make_world",
    "path_metrics",
]
