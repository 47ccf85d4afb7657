"""The built-in maps: fixed maps shipped as files inside the package (DESIGN §6).

The paper's maps are not published. These are built like its figures (20³, 30³, 100³,
start at one corner, goal at the opposite one, boxes and pillars) by the generators of
:mod:`tgaco_jax.maps.generators` from the fixed recipes in :data:`BUILTIN_SPECS`, and
stored as files, so that they never change with a library version. The seeds were chosen
so that the straight start→goal diagonal is blocked in several places.

``experiments/make_maps.py`` regenerates the maps from the recipes and checks (by
default) or rewrites (``--write``) the shipped files.

File format (``tgaco_jax/maps/builtin/<name>.npz``, compressed): ``occupancy_bits``
(``np.packbits`` of the row-major ``bool[X, Y, Z]``, True = blocked), ``shape``
(``int64[3]``), ``start`` and ``goal`` (``int32[3]``), ``name``, ``generator``, ``seed``,
``params`` (the generator's keyword arguments as JSON) and ``description``.
:func:`tgaco_jax.maps.load_npz` reads such files too.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InputError
from ..provenance import write_bytes_atomic
from ..world import as_occupancy, check_cell
from .io import MapData, load_npz

__all__ = [
    "BuiltinSpec",
    "BUILTIN_SPECS",
    "DEFAULT_MAP",
    "builtin_names",
    "builtin_spec",
    "builtin_path",
    "builtin_map",
    "list_maps",
    "save_builtin",
]

#: The map the CLI uses when none is given.
DEFAULT_MAP = "paper-20"

_DIR = Path(__file__).resolve().parent / "builtin"


class BuiltinSpec(NamedTuple):
    """The recipe of a built-in map: ``GENERATORS[generator](shape, seed=seed, start=start,
    goal=goal, **params)``."""

    name: str
    generator: str  # a key of tgaco_jax.maps.generators.GENERATORS
    shape: tuple[int, int, int]  # (X, Y, Z)
    seed: int
    start: tuple[int, int, int]
    goal: tuple[int, int, int]
    params: dict[str, Any]  # the generator's other keyword arguments (fill, ...)
    description: str


def _spec(name, generator, n, seed, description, **params) -> BuiltinSpec:
    return BuiltinSpec(
        name, generator, (n, n, n), seed, (0, 0, 0), (n - 1, n - 1, n - 1), params, description
    )


#: The recipes of all built-in maps, in the order :func:`list_maps` shows them.
BUILTIN_SPECS: tuple[BuiltinSpec, ...] = (
    _spec(
        "paper-20",
        "city",
        20,
        5,
        "20³ like the paper's Fig. 7: buildings, pillars and floating boxes; "
        "the start→goal diagonal is blocked in several places",
        fill=0.25,
    ),
    _spec(
        "paper-30",
        "city",
        30,
        5,
        "30³ like the paper's Fig. 8: buildings, pillars and floating boxes; "
        "the start→goal diagonal is blocked in several places",
        fill=0.25,
    ),
    _spec(
        "paper-100",
        "city",
        100,
        5,
        "100³ like the paper's Fig. 9: buildings, pillars and floating boxes; "
        "the start→goal diagonal is blocked in several places",
        fill=0.25,
    ),
    _spec(
        "paper-open-20",
        "city",
        20,
        167,
        "20³ in the paper's regime: paper-20's city class and density, but A* only 2.4 % "
        "above the free body diagonal (the paper's Table 3 A*: 2.4 %; paper-20: 16.6 %)",
        fill=0.25,
    ),
    _spec(
        "paper-open-30",
        "city",
        30,
        899,
        "30³ in the paper's regime: paper-30's city class and density, but A* only 1.4 % "
        "above the free body diagonal (the paper's Table 4 A*: 0.9 %; paper-30: 14.9 %)",
        fill=0.25,
    ),
    _spec(
        "walls-20",
        "walls",
        20,
        10,
        "20³ maze: 4 walls across the x axis with 3 holes each, plus boxes; paths must weave",
        fill=0.25,
        n_walls=4,
        holes=3,
    ),
    _spec(
        "walls-30",
        "walls",
        30,
        10,
        "30³ maze: 6 walls across the x axis with 3 holes each, plus boxes; paths must weave",
        fill=0.3,
        n_walls=6,
        holes=3,
    ),
)


def builtin_names() -> tuple[str, ...]:
    """The names of the built-in maps."""
    return tuple(s.name for s in BUILTIN_SPECS)


def builtin_spec(name: str) -> BuiltinSpec:
    """The recipe of the built-in map ``name``."""
    for s in BUILTIN_SPECS:
        if s.name == name:
            return s
    raise InputError(f"unknown built-in map {name!r}; built-in maps: {', '.join(builtin_names())}")


def builtin_path(name: str) -> Path:
    """The shipped file of the built-in map ``name``."""
    return _DIR / f"{builtin_spec(name).name}.npz"


def builtin_map(name: str) -> MapData:
    """Load the built-in map ``name`` from its shipped file (with its start and goal)."""
    spec = builtin_spec(name)
    path = builtin_path(name)
    if not path.is_file():
        raise InputError(
            f"built-in map file {path} is missing; reinstall the package or run "
            "experiments/make_maps.py --write"
        )
    data = load_npz(path)
    if data.occupancy.shape != spec.shape or data.start is None or data.goal is None:
        raise InputError(
            f"built-in map file {path} does not match its recipe (shape {spec.shape} with start "
            "and goal); run experiments/make_maps.py"
        )
    return data._replace(name=spec.name)


def list_maps() -> list[tuple[str, tuple[int, int, int], float, str]]:
    """``(name, shape, fill fraction, description)`` of every built-in map."""
    out = []
    for s in BUILTIN_SPECS:
        occ = builtin_map(s.name).occupancy
        out.append((s.name, s.shape, float(occ.mean()), s.description))
    return out


def save_builtin(path: str | os.PathLike, spec: BuiltinSpec, occupancy) -> None:
    """Write ``occupancy`` as a built-in map file for ``spec`` (packed bits, recipe stored)."""
    occ = as_occupancy(occupancy, name=str(path))
    if occ.shape != spec.shape:
        raise InputError(
            f"{spec.name}: occupancy has shape {occ.shape}, the recipe says {spec.shape}"
        )
    start = check_cell(occ, spec.start, what=f"{spec.name}: start")
    goal = check_cell(occ, spec.goal, what=f"{spec.name}: goal")
    buf = io.BytesIO()  # a file object: np.savez would append '.npz' to other names
    np.savez_compressed(
        buf,
        occupancy_bits=np.packbits(occ.ravel()),  # uint8[ceil(X*Y*Z / 8)]
        shape=np.array(occ.shape, dtype=np.int64),  # int64[3]
        start=start,  # int32[3]
        goal=goal,  # int32[3]
        name=np.array(spec.name),
        generator=np.array(spec.generator),
        seed=np.array(spec.seed, dtype=np.int64),
        params=np.array(json.dumps(spec.params, sort_keys=True)),
        description=np.array(spec.description),
    )
    write_bytes_atomic(path, buf.getvalue())
