"""The compiled exact searches (tgaco_jax.exact) against the pure-Python searches they replace.

``experiments/python_search.py`` is the heapq A* the package ran before: the compiled search
must be the same algorithm step for step, so on random maps, rules, weights and limits it
gives the same path, the same f to the last bit and the same number of expanded states,
over cells (A*) and over (cell, incoming move) states (``optimal``), on the whole map and in
a tube with a fixed entering and leaving move and a budget of states (the refinement). The
heap pops in the order of ``heapq`` over the same tuples, ties included; the memory cap
stops a search with a failure that says so; the geodesic field is the float32 fixed point
of a whole-map relaxation, bit for bit.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tgaco_jax as tj
from tgaco_jax.exact.status import BUDGET, FOUND, MEMORY, NO_ROUTE
from tgaco_jax.grid import MOVE_LENGTHS, MOVES, flat_offsets, move_bits
from tgaco_jax.maps import random_boxes
from tgaco_jax.memory import exact_bytes, search_bytes
from tgaco_jax.metrics import move_indices
from tgaco_jax.planners.astar import astar, search_cells
from tgaco_jax.planners.optimal import allowed_masks, optimal, state_search
from tgaco_jax.planners.refine import tube_cells, tube_moves
from tgaco_jax.world import legal_move_mask

_PATH = Path(__file__).resolve().parents[1] / "experiments" / "python_search.py"
_spec = importlib.util.spec_from_file_location("python_search", _PATH)
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _query(seed: int, density: float, shape=(7, 6, 5)):
    """A random map (boxes, or blocked cells at random), its legal mask under a random rule,
    and two free cells."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        occ = rng.random(shape) < density
    else:
        occ = random_boxes(shape, fill=density, seed=seed).astype(bool)
    if occ.all():
        occ[0, 0, :2] = False
    rule = ("strict", "sides", "none")[seed % 3]
    free = np.argwhere(~occ)
    s, g = free[rng.choice(len(free), 2, replace=False)]
    return occ, legal_move_mask(occ, rule), s, g


def _states_to_cells(found: int, parent: dict) -> list[int]:
    states = [found]
    while states[-1] in parent:
        states.append(parent[states[-1]])
    return [st // 27 for st in states[::-1]]


@SETTINGS
@given(seed=st.integers(0, 10_000), density=st.sampled_from([0.0, 0.15, 0.3, 0.45]))
def test_cells_search_is_the_python_search_step_for_step(seed, density):
    occ, lg, s, g = _query(seed, density)
    pitch = int(move_bits(np.abs(MOVES[:, 2]) == 0)) if seed % 4 == 0 else (1 << 26) - 1
    want, want_expanded = ref.search_cells(lg, s, g, pitch)
    got, expanded, status = search_cells(lg, s, g, pitch)
    assert expanded == want_expanded
    if want is None:
        assert got is None and status == NO_ROUTE
    else:
        assert status == FOUND and got.tolist() == want


@SETTINGS
@given(
    seed=st.integers(0, 10_000),
    density=st.sampled_from([0.0, 0.2, 0.35]),
    lambdas=st.sampled_from([(0.8, 0.2), (1.0, 0.0), (0.3, 1.5), (0.0, 1.0)]),
    turn=st.sampled_from([45.0, 90.0, 135.0, 180.0]),
    pitch=st.sampled_from([30.0, 90.0]),
)
def test_state_search_is_the_python_search_step_for_step(seed, density, lambdas, turn, pitch):
    occ, lg, s, g = _query(seed, density)
    allowed = allowed_masks(turn, pitch)
    found, parent, want_expanded = ref.state_search(lg, s, g, *lambdas, allowed)
    status, path, expanded = state_search(lg, s, g, *lambdas, allowed)
    assert expanded == want_expanded
    if found < 0:
        assert path is None and status == NO_ROUTE
    else:
        assert status == FOUND and path.tolist() == _states_to_cells(found, parent)


@SETTINGS
@given(seed=st.integers(0, 10_000), radius=st.integers(0, 2), budget=st.sampled_from([None, 40]))
def test_tube_search_with_fixed_ends_is_the_python_search(seed, radius, budget):
    """A stretch of an A* path in its tube, entered and left by the path's own moves."""
    occ, lg, s, g = _query(seed, 0.2, (8, 7, 6))
    flat, _, _ = search_cells(lg, s, g)
    if flat is None or len(flat) < 5:
        return
    p = np.stack(np.unravel_index(flat, occ.shape), -1)
    i, j = 1, len(p) - 2
    tube = tube_cells(p[i : j + 1], occ.shape, radius)
    rest = np.ravel_multi_index(np.concatenate([p[:i], p[j + 1 :]]).T, occ.shape)
    tube = np.setdiff1d(tube, rest, assume_unique=True)
    words = tube_moves(lg, tube)
    moves = move_indices(p)
    ends = dict(start_dir=int(moves[i - 1]), goal_dir=int(moves[j - 1]), max_expanded=budget)
    allowed = allowed_masks(90.0, 90.0)
    within = dict(zip(tube.tolist(), words.tolist(), strict=True))
    found, parent, want_expanded = ref.state_search(
        lg, p[i], p[j], 0.8, 0.2, allowed, within=within, **ends
    )
    status, path, expanded = state_search(lg, p[i], p[j], 0.8, 0.2, allowed, (tube, words), **ends)
    assert expanded == want_expanded
    if found == -2:
        assert status == BUDGET and path is None
    elif found < 0:
        assert status == NO_ROUTE and path is None
    else:
        assert status == FOUND and path.tolist() == _states_to_cells(found, parent)


@settings(max_examples=60, deadline=None)
@given(
    entries=st.lists(
        st.tuples(
            st.sampled_from([0.0, 1.0, 1.5, 2.0, 7.25]),
            st.sampled_from([0.0, 0.5, 3.0]),
            st.integers(0, 50),
        ),
        min_size=1,
        max_size=300,
    ),
    pops=st.lists(st.booleans(), max_size=300),
)
def test_the_heap_pops_in_the_order_of_heapq(entries, pops):
    """Pushes and pops interleaved, ties in f and h included: the same states as heapq."""
    import heapq

    from tgaco_jax.exact.states import grow_heap, heap_pop, heap_push, new_heap

    heap, n, mirror, got, want = new_heap(4), 0, [], [], []
    for k, (f, h, s) in enumerate(entries):
        if n == heap.shape[0]:
            heap = grow_heap(heap)
        heap_push(heap, n, f, h, s)
        n += 1
        heapq.heappush(mirror, (f, h, s))
        if k < len(pops) and pops[k]:
            got.append(heap_pop(heap, n))
            n -= 1
            want.append(heapq.heappop(mirror)[2])
    while n:
        got.append(heap_pop(heap, n))
        n -= 1
        want.append(heapq.heappop(mirror)[2])
    assert got == want


def test_the_store_grows_page_by_page_across_a_big_map():
    """A corridor across 3 × 3 × 4096 cells touches pages far apart in the state space: the
    store grows past its first 4 pages and the path is the straight line."""
    occ = np.zeros((3, 3, 4096), bool)
    res = optimal(occ, (1, 1, 0), (1, 1, 4095))
    assert res.success and len(res.path) == 4096 and res.total_angle_deg == 0.0
    assert res.extras["expanded"] == 4095


def test_a_search_past_its_memory_cap_stops_and_says_so():
    occ = np.zeros((30, 30, 30), bool)
    occ[15, :29, :] = True  # a wall with a gap at the far side: a long way round
    cap = search_bytes(600)
    for res in (
        astar(occ, (0, 0, 0), (29, 0, 0), max_bytes=cap),
        optimal(occ, (0, 0, 0), (29, 0, 0), max_bytes=cap),
    ):
        assert not res.success and len(res.path) == 0
        assert "would pass" in res.message and "memory" in res.message, res.message
    assert astar(occ, (0, 0, 0), (29, 0, 0), max_bytes=None).success
    status, path, _ = state_search(
        legal_move_mask(occ, "strict"),
        np.array([0, 0, 0]),
        np.array([29, 0, 0]),
        0.8,
        0.2,
        allowed_masks(90.0, 90.0),
        max_bytes=cap,
    )
    assert status == MEMORY and path is None


def test_the_registry_checks_the_budget_before_the_search_and_caps_it():
    """Too small a budget for the map itself is refused before anything runs (a ValueError
    naming the need); a budget the map fits but the search does not is a failed result."""
    occ = np.zeros((40, 40, 40), bool)
    occ[20, :39, :] = True
    with pytest.raises(ValueError, match="needs about"):
        tj.plan(occ, (0, 0, 0), (39, 0, 0), algorithm="astar", memory_budget_mb=0.1)
    res = tj.plan(occ, (0, 0, 0), (39, 0, 0), algorithm="optimal", memory_budget_mb=4.0)
    assert not res.success and "would pass" in res.message
    assert tj.plan(occ, (0, 0, 0), (39, 0, 0), algorithm="astar").success


def test_exact_bytes_is_every_state_of_the_map_touched_once():
    assert exact_bytes((10, 10, 10), "astar") == 1000 * (16 + 24) + 4 * 2
    assert exact_bytes((10, 10, 10), "optimal") == 27_000 * (16 + 24) + 4 * 53


def _relaxed_field(lg: np.ndarray, goal) -> np.ndarray:
    """The whole-map float32 fixed point ``D[c] = min_m legal(c, m)·(l_m + D[c + m])``, by
    relaxing every cell along every move until nothing changes (NumPy, no queue)."""
    shape = lg.shape
    n = lg.size
    flat = lg.reshape(-1)
    off = flat_offsets(shape)
    lengths = MOVE_LENGTHS.astype(np.float32)
    d = np.full(n, np.inf, np.float32)
    d[np.ravel_multi_index(tuple(goal), shape)] = 0.0
    cells = np.arange(n)
    while True:
        before = d.copy()
        for m in range(26):
            ok = (flat >> np.uint32(m)) & 1 == 1
            src = cells[ok]
            np.minimum.at(d, src, d[src + off[m]] + lengths[m])
        if np.array_equal(before, d):
            return d


@pytest.mark.parametrize("rule", ["strict", "sides"])
@pytest.mark.parametrize("seed", [4, 5, 6])
def test_the_compiled_field_is_the_relaxed_fixed_point_bit_for_bit(rule, seed):
    """Maps of 14 × 13 × 12 with a third of the cells blocked at random (ways that bend
    round many walls), the goal in a corner and in the middle."""
    from tgaco_jax.engine.geodesic import geodesic_field, unreachable_value

    occ = np.random.default_rng(seed).random((14, 13, 12)) < 0.33
    goal = (13, 12, 11) if seed % 2 else (7, 6, 5)
    occ[0, 0, 0] = occ[goal] = False
    lg = legal_move_mask(occ, rule)
    want = _relaxed_field(lg, goal)
    want[~np.isfinite(want)] = np.float32(unreachable_value(occ.shape))
    got = np.asarray(geodesic_field(lg, goal, rule=rule))
    assert got.view(np.uint32).tolist() == want.view(np.uint32).tolist()
    pruned = np.asarray(geodesic_field(lg, goal, [(0, 0, 0)], 1.05, rule))
    inside = pruned < np.float32(unreachable_value(occ.shape))
    assert inside.any() and np.array_equal(pruned[inside], want[inside])


def _octile32(dx, dy, dz):
    """The float32 octile distance as engine.geodesic computes it (max/min as (a+b±|a−b|)/2)."""
    ax, ay, az = (np.abs(np.float32(v)) for v in (dx, dy, dz))
    half = np.float32(0.5)
    hi = (
        ax + (ay + az + np.abs(ay - az)) * half + np.abs(ax - (ay + az + np.abs(ay - az)) * half)
    ) * half
    lo_yz = (ay + az - np.abs(ay - az)) * half
    lo = (ax + lo_yz - np.abs(ax - lo_yz)) * half
    mid = ax + ay + az - hi - lo
    return np.float32(3.0**0.5) * lo + np.float32(2.0**0.5) * (mid - lo) + (hi - mid)


def test_the_pruned_field_keeps_exactly_the_cells_within_its_bound():
    """``D(x) + h(x) <= L`` (h: the octile distance to the start), in float32 as the search
    sums it: every such cell has its exact value and no other cell is kept, with the bound
    put just below one cell's key (that cell lies in the search's float margin and must be
    dropped)."""
    from tgaco_jax.engine.geodesic import _dijkstra

    occ = np.random.default_rng(9).random((12, 11, 10)) < 0.3
    start, goal = (0, 0, 0), (11, 10, 9)
    occ[start] = occ[goal] = False
    lg = legal_move_mask(occ, "strict")
    want = _relaxed_field(lg, goal)
    x, y, z = np.unravel_index(np.arange(lg.size), lg.shape)
    key = want + _octile32(x - start[0], y - start[1], z - start[2])
    finite = np.isfinite(key)
    bound = float(np.median(key[finite])) - 0.005
    d, cells, pruned, done = _dijkstra(lg, np.array(goal), np.array([start]), bound, True)
    inside = finite & (key <= np.float32(bound))
    assert pruned and cells == int(inside.sum()) > 0
    np.testing.assert_array_equal(done, inside)
    np.testing.assert_array_equal(d[inside], want[inside])


def test_a_budget_of_states_is_spent_exactly():
    """``max_expanded = n``: the search stops with ``BUDGET`` after exactly n expanded states
    (as the heapq search does), and a budget of the whole search's expansions still finds the
    path."""
    md = tj.load_map("walls-20")
    lg = legal_move_mask(md.occupancy, "strict")
    s, g = np.asarray(md.start), np.asarray(md.goal)
    allowed = allowed_masks(90.0, 90.0)
    _, _, full = state_search(lg, s, g, 0.8, 0.2, allowed)
    for n in (1, 100, full - 1):
        status, path, expanded = state_search(lg, s, g, 0.8, 0.2, allowed, max_expanded=n)
        found, _, want = ref.state_search(lg, s, g, 0.8, 0.2, allowed, max_expanded=n)
        assert (status, path, expanded) == (BUDGET, None, n) and (found, want) == (-2, n)
    status, path, expanded = state_search(lg, s, g, 0.8, 0.2, allowed, max_expanded=full)
    assert status == FOUND and expanded == full and path is not None
