"""A map as the engine receives it, built in one place below the planners.

* :func:`per_map`: what is computed once per map and endpoints, kept for the next call on
  the same map (the key: the digest of its legal-move mask, :func:`legal_digest`, hashed
  once per array object, with the endpoints): the geodesic field of TGACO-plus, and whether
  and how the goal can be reached (asked for every failed run of a sweep);
* :func:`world_geo`: TGACO-plus's geodesic field of a prepared world, when the config asks;
* :func:`prepare_device_world`: the engine's :class:`~tgaco_jax.engine.colony.ColonyWorld`
  of a prepared world, with that field;
* :func:`shared_device_world`: one map's arrays with a leading map axis, for a batch of
  queries on the same map.

Every planner, batch and tune builds its device world here.
"""

from __future__ import annotations

import hashlib
import weakref
from collections.abc import Sequence
from typing import Any

import jax
import numpy as np

from .engine.colony import ColonyWorld, device_world
from .errors import InputError
from .params import Config
from .world import World

__all__ = [
    "legal_digest",
    "per_map",
    "world_geo",
    "prepare_device_world",
    "shared_device_world",
]

_MAP_CACHE: dict[tuple, Any] = {}  # (what, legal-mask digest, endpoints) -> per-map result


_DIGESTS: dict[int, tuple[Any, str]] = {}


def legal_digest(legal) -> str:
    """The SHA-1 of a legal-move mask, computed once per array object (a query on a 62 M-cell
    map would otherwise hash 250 MB again)."""
    hit = _DIGESTS.get(id(legal))
    if hit is not None and hit[0]() is legal:
        return hit[1]
    d = hashlib.sha1(np.ascontiguousarray(legal).view(np.uint8).data).hexdigest()
    if len(_DIGESTS) > 64:
        _DIGESTS.clear()
    _DIGESTS[id(legal)] = (weakref.ref(legal), d)
    return d


def per_map(what, world: World, compute):
    """``compute()`` once per map and endpoints (a few kept): the geodesic field, and
    whether the goal is reachable at all (asked for every failed run of a sweep)."""
    key = (
        what,
        legal_digest(world.legal),
        tuple(int(v) for v in world.start),
        tuple(int(v) for v in world.goal),
    )
    if key not in _MAP_CACHE:
        if len(_MAP_CACHE) >= 16:
            _MAP_CACHE.pop(next(iter(_MAP_CACHE)))
        _MAP_CACHE[key] = compute()
    return _MAP_CACHE[key]


def world_geo(world: World, cfg: Config, geodesic_weights, *, with_info: bool = False):
    """The geodesic field when ``cfg.geo_field`` (else None); a nonzero weight needs it.

    The field covers the paths from the world's start at most
    :data:`~tgaco_jax.engine.geodesic.GEO_RADIUS` times the shortest, or a smaller radius
    that fits ``cfg.geo_cells`` (so it is a function of the start, the goal and the budget,
    cached by all three). ``with_info``: ``(field, FieldInfo or None)``."""
    if cfg.geo_field:
        # imported here: the geodesic search is loaded by the colonies that use it
        from .engine.geodesic import geodesic_field

        # waited for here, so that it is never part of a run's runtime_s
        field, info = per_map(
            ("geo", cfg.geo_cells),
            world,
            lambda: jax.block_until_ready(
                geodesic_field(
                    world.legal,
                    world.goal,
                    [world.start],
                    rule=world.rule,
                    max_cells=cfg.geo_cells or None,
                    with_info=True,
                )
            ),
        )
        return (field, info) if with_info else field
    if any(float(w) != 0.0 for w in np.ravel(geodesic_weights)):
        raise InputError(
            "parameter 'geodesic' is nonzero but config.geo_field is false; set geo_field = true "
            "(a Config object is used as given: pass a dict of changes to keep an algorithm's preset)"
        )
    return (None, None) if with_info else None


def prepare_device_world(world: World, config: Config, geodesics: Sequence[float]) -> ColonyWorld:
    """The device arrays of a prepared ``World`` (with the geodesic field when ``config``
    asks for it and some weight in ``geodesics`` is nonzero)."""
    return device_world(world, world_geo(world, config, list(geodesics)))


def shared_device_world(world: World) -> ColonyWorld:
    """A map's device arrays with a leading map axis (one map for every query of a batch);
    no geodesic field (each query's is its own)."""
    one = device_world(world, None)
    return jax.tree.map(lambda a: a[None], one)
