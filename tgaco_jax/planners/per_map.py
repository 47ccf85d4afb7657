"""What is computed once per map and endpoints, kept for the next call on the same map.

The key of a map is the digest of its legal-move mask (:func:`legal_digest`, hashed once
per array object) with the endpoints: the geodesic field of TGACO-plus, and whether and how
the goal can be reached (asked for every failed run of a sweep).
"""

from __future__ import annotations

import hashlib
import weakref
from typing import Any

import numpy as np

from ..world import World

__all__ = ["legal_digest", "per_map"]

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
