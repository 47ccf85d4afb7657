"""``load_map``: a built-in map by name, or a map file by path (the one entry point).

It sits above :mod:`~tgaco_jax.maps.io` (file formats) and :mod:`~tgaco_jax.maps.builtin`
(the shipped maps, stored with :mod:`~tgaco_jax.maps.io`), so neither imports the other's
caller.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError, InputTypeError, show
from ..provenance import input_file
from .builtin import builtin_map, builtin_names
from .io import MAP_SUFFIXES, MapData, PathLike, file_suffix, load_3dmap, load_npy, load_npz

__all__ = ["load_map"]


def load_map(
    spec: PathLike, *, free_is_one: bool = False, threshold: float | None = None
) -> MapData:
    """Load a built-in map by name, or a map file by path (``.npy``, ``.npz``, ``.3dmap``).

    A built-in name wins over a file of the same name. Files without start and goal give
    ``start = goal = None`` (see :func:`~tgaco_jax.maps.io.default_endpoints`).

    Args:
      spec: a built-in name (see :func:`tgaco_jax.maps.list_maps`) or a file path.
      free_is_one: for ``.npy``/``.npz`` files stored in the paper's convention
        (0 = obstacle, 1 = free). Not allowed for ``.3dmap`` and built-in maps.
      threshold: for ``.npy``/``.npz`` files of other numbers (occupancy probabilities,
        0–255 scans): values ``>= threshold`` count as 1. Not allowed for ``.3dmap`` and
        built-in maps.
    """
    what = "free_is_one" if free_is_one else "threshold" if threshold is not None else None
    if isinstance(spec, str) and spec in builtin_names():
        if what:
            raise InputError(
                f"{spec}: {what} applies to .npy/.npz files only; built-in maps are True = blocked"
            )
        return builtin_map(spec)
    if not isinstance(spec, str | os.PathLike):
        raise InputTypeError(
            f"a map is a built-in name or a file path, got {type(spec).__name__} {show(spec)}"
        )
    p = Path(spec)
    suffix = file_suffix(p)
    if p.exists() and not p.is_file():
        input_file(p, "map file")  # a folder, FIFO or device: said as such
    if not p.is_file():
        known = ", ".join(builtin_names())
        kind = "map file not found" if p.suffix or p.parent != Path(".") else "unknown map"
        raise InputError(
            f"{kind} {str(spec)!r}: neither an existing file nor a built-in map; built-in maps: {known}"
        )
    if suffix == ".npy":
        return MapData(
            p.name, load_npy(p, free_is_one=free_is_one, threshold=threshold), None, None
        )
    if suffix == ".npz":
        return load_npz(p, free_is_one=free_is_one, threshold=threshold)
    if suffix == ".3dmap":
        if what:
            raise InputError(
                f"{p}: {what} applies to .npy/.npz files only; a .3dmap lists blocked voxels"
            )
        return MapData(p.name, load_3dmap(p), None, None)
    if suffix == ".3dscen":
        raise InputError(
            f"{p}: a .3dscen file holds scenarios, not a map; load its .3dmap and read the "
            "scenarios with load_3dscen"
        )
    raise InputError(
        f"{p}: unknown map file suffix {p.suffix!r}; allowed: {', '.join(MAP_SUFFIXES)}"
    )
