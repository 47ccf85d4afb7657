"""Maps: readers and writers (``.npy``, ``.npz``, MovingAI ``.3dmap``/``.3dscen``), seeded
generators with a reachability guarantee, and the built-in named maps (DESIGN §6)."""

from .builtin import (
    BUILTIN_SPECS,
    DEFAULT_MAP,
    BuiltinSpec,
    builtin_map,
    builtin_names,
    builtin_path,
    builtin_spec,
    list_maps,
    save_builtin,
)
from .generators import GENERATORS, city, random_boxes, reachable, step_distances, terrain, walls
from .io import (
    MAP_SUFFIXES,
    MapData,
    Scenario,
    default_endpoints,
    load_3dmap,
    load_3dscen,
    load_npy,
    load_npz,
    save_3dmap,
    save_3dscen,
    save_map,
)
from .load import load_map

__all__ = [
    "BUILTIN_SPECS",
    "DEFAULT_MAP",
    "GENERATORS",
    "MAP_SUFFIXES",
    "BuiltinSpec",
    "MapData",
    "Scenario",
    "builtin_map",
    "builtin_names",
    "builtin_path",
    "builtin_spec",
    "city",
    "default_endpoints",
    "list_maps",
    "load_3dmap",
    "load_3dscen",
    "load_map",
    "load_npy",
    "load_npz",
    "random_boxes",
    "reachable",
    "save_3dmap",
    "save_3dscen",
    "save_builtin",
    "save_map",
    "step_distances",
    "terrain",
    "walls",
]
