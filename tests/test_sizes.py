"""Size classes: one compiled colony program serves every map of a class, and a map planned in
its class returns what it would in a program of its own size."""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tgaco_jax as tj
from tgaco_jax.engine import colony as C
from tgaco_jax.params import resolve
from tgaco_jax.sizes import BIG_ANCHOR, RATIO, cell_class, size_of, step_class
from tgaco_jax.world import make_world

#: the three shapes of the issue: 8,000, 8,778 and 9,072 cells, within 15 % of each other
SHAPES = [(20, 20, 20), (22, 19, 21), (24, 21, 18)]


def test_hand_checked_classes():
    # 1.25**41 = 9,403.95: the class of 8,000 .. 9,404 cells, rounded up to 32-cell words;
    # 12 * 9,408 ** (1/3) = 253.4: the first step class, above 4 * (24 + 21 + 18) = 252
    assert [size_of(s) for s in SHAPES] == [(9408, 254)] * 3
    assert size_of((100, 100, 100)) == (1_019_584, 1208)  # 1.25**62 = 1,019,545
    assert size_of((1, 1, 1)) == (32, 39)
    # beyond 4 M cells the classes are 3.125 % apart, from the first 1.25 class above 2**22
    # (1.25**69 = 4,861,754): the 62 M-cell level pads by 0.5 %, its stack by 1.2 %
    assert BIG_ANCHOR == 4_861_760
    big = size_of((389, 313, 511))
    assert big.cells == 32 * math.ceil(math.ceil(4_861_760 * 1.03125**83) / 32)
    assert 1.0 < big.cells / (389 * 313 * 511) < 1.03125 and 4852 <= big.steps < 4852 * 1.03125
    # an elongated map of the class needs a longer stack: a later step class
    assert size_of((80, 10, 10)).steps == math.ceil(12 * 9408 ** (1 / 3) * RATIO**3)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 10**9), st.integers(1, 10**9))
def test_a_cell_class_holds_the_map_pads_by_less_than_the_ratio_and_is_monotone(n, m):
    c = cell_class(n)
    assert c >= n and c % 32 == 0 and c <= RATIO * n + 33
    assert cell_class(min(n, m)) <= cell_class(max(n, m))


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 10**5), st.integers(32, 10**9))
def test_a_step_class_holds_the_budget(budget, cells):
    s = step_class(budget, cells)
    assert s >= budget and s <= max(math.ceil(12 * cells ** (1 / 3)), RATIO * budget + 1)


def _occ(shape):
    occ = np.zeros(shape, bool)
    occ[5:8, 3:15, :12] = True  # a wall to go around
    return occ


@pytest.mark.parametrize("algorithm", ["tgaco", "tgaco-plus"])
def test_maps_of_three_shapes_in_one_class_trace_once(algorithm):
    cfg = {"n_ants": 7, "n_iters": 3}  # a config of this test's own: nothing cached before
    traces = []
    for shape in SHAPES:
        goal = tuple(v - 1 for v in shape)
        res = tj.plan(_occ(shape), start=(0, 0, 0), goal=goal, algorithm=algorithm, config=cfg)
        assert res.success and tuple(res.path[-1]) == goal  # plan checks every path it returns
        traces.append(res.extras["traces"])
    assert traces == [1, 0, 0]


def test_the_program_of_a_class_is_the_same_for_every_map_of_it():
    """The lowered program (what the persistent cache keys on) of two maps of one class is
    the same text: the map's dimensions, start and goal are data, never constants."""
    cfg, p, prob = resolve("tgaco", None, {"n_ants": 4, "n_iters": 2}, None)

    def text(shape):
        world = make_world(_occ(shape), (0, 0, 0), tuple(v - 1 for v in shape))
        dev = C.device_world(world)
        return (
            jax.jit(C.run, static_argnums=4)
            .lower(jax.random.key(0), dev, prob.device(), p, cfg)
            .as_text()
        )

    assert text(SHAPES[0]) == text(SHAPES[2])


def _padded(dev: C.ColonyWorld, more_cells: int, more_steps: int) -> C.ColonyWorld:
    """The same map in a bigger class: more blocked cells past it, a longer stack."""

    def pad(a):
        return None if a is None else jax.numpy.pad(a, (0, more_cells))

    return dev._replace(legal=pad(dev.legal), geo=pad(dev.geo), steps=dev.steps + more_steps)


@pytest.mark.parametrize("algorithm", ["tgaco-plus", "aco"])
def test_a_map_returns_the_same_bits_in_a_bigger_class(algorithm):
    """TGACO-plus (geodesic field, shortcuts, node store) and ACO (edge store, slotted here)
    on a small map, in its class and in one with 96 cells and 40 steps more: the same best
    path, cost and per-iteration figures, bit for bit."""
    occ = np.zeros((7, 6, 5), bool)
    occ[3, :5, :4] = True
    world = make_world(occ, (0, 0, 0), (6, 5, 4))
    cfg, p, prob = resolve(algorithm, None, {"n_ants": 6, "n_iters": 4}, None)
    geo = None
    if cfg.geo_field:
        from tgaco_jax.world_device import world_geo  # the field of TGACO-plus

        geo = world_geo(world, cfg, [float(p.geodesic)])
    dev = C.device_world(world, geo)
    outs = [
        jax.jit(C.run, static_argnums=4)(jax.random.key(5), d, prob.device(), p, cfg)
        for d in (dev, _padded(dev, 96, 40))
    ]
    a, b = outs
    d = int(a.best_depth)
    assert d > 0 and int(b.best_depth) == d
    np.testing.assert_array_equal(a.best_cells[: d + 1], b.best_cells[: d + 1])
    assert float(a.best_objective) == float(b.best_objective)
    for k in a.history:
        np.testing.assert_array_equal(a.history[k], b.history[k])


def test_with_max_steps_the_stack_class_of_a_map_does_not_matter():
    """20×20×20 and 40×20×10 share a cell class but not a default stack class (254 and 317
    steps); with config.max_steps set the stack is that budget, and one program serves both,
    in a plan and in a batch."""
    assert size_of((20, 20, 20)).cells == size_of((40, 20, 10)).cells
    assert size_of((20, 20, 20)).steps != size_of((40, 20, 10)).steps
    cfg = {"n_ants": 5, "n_iters": 2, "max_steps": 150}
    traces = []
    for shape in [(20, 20, 20), (40, 20, 10)]:
        res = tj.plan(_occ(shape), start=(0, 0, 0), goal=(9, 9, 9), config=cfg)
        traces.append(res.extras["traces"])
    assert traces == [1, 0]
    config = resolve("tgaco", None, cfg, None)[0]
    sw = [
        tj.sweep(_occ(s), (0, 0, 0), (9, 9, 9), [{}], seeds=[0, 1], config=config)
        for s in [(20, 20, 20), (40, 20, 10)]
    ]
    assert [s.traces for s in sw] == [1, 0]
