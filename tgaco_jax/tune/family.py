"""The map family of a tune: the generated training and test maps and their references."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..api import prepare_world
from ..batch.runner import ColonyWorld, stack_worlds
from ..errors import InputError
from ..maps import GENERATORS
from ..planners import get_planner
from ..world_device import prepare_device_world
from .spec import TuneSpec

__all__ = ["Family", "prepare_family"]


@dataclass
class Family:
    """The training and test maps of a tune, on the host and stacked for the device."""

    names: list[str]  # one per map: training maps first, then the test maps
    worlds: list  # tgaco_jax.world.World, one per map
    dev: ColonyWorld  # stacked: legal uint32[W, C], dims/start/goal int32[W, 3], geo float32[W, C]
    ref: np.ndarray  # float[W], f_ref of every map (Eq. 1 with λ1 = 0.8, λ2 = 0.2)
    n_train: int

    @property
    def train(self) -> np.ndarray:
        return np.arange(self.n_train)

    @property
    def test(self) -> np.ndarray:
        return np.arange(self.n_train, len(self.names))


def _reference(spec: TuneSpec, world):
    """``(result, f_ref)`` of a map: the exact optimum of the tune's problem (Eq. 1 under its
    limits), or A*'s shortest path scored by it."""

    res = get_planner(spec.reference).plan(world, spec.problem)
    return res, res.objective


def prepare_family(spec: TuneSpec) -> Family:
    """Generate the maps (corner to opposite corner) and each map's reference ``f_ref``."""

    gen = GENERATORS[spec.generator]
    names, worlds, refs = [], [], []
    for part, seeds in (("train", spec.train_maps), ("test", spec.test_maps)):
        for s in seeds:
            name = f"{spec.generator}-{'x'.join(map(str, spec.shape))}-seed{s}"
            try:
                occ = gen(spec.shape, spec.fill, s, rule=spec.rule, **spec.map_options)
            except TypeError as e:
                raise InputError(f"{spec.where} [maps] options: {e}") from None
            _, world = prepare_world(occ, None, None, spec.rule)
            r, f_ref = _reference(spec, world)
            if not r.success or not math.isfinite(f_ref) or f_ref <= 0:
                raise InputError(
                    f"{spec.where} [maps]: {part} map seed {s}: no reference path ({r.message}); "
                    f"change the seeds, the fill or the limits"
                )
            names.append(name)
            worlds.append(world)
            refs.append(float(f_ref))
    geodesic = [spec.space.base["geodesic"]]
    dev = stack_worlds([prepare_device_world(w, spec.config, geodesic) for w in worlds])
    return Family(
        names=names, worlds=worlds, dev=dev, ref=np.array(refs), n_train=len(spec.train_maps)
    )
