"""Tests of tgaco_jax.planners.optimal: the exact minimum of Eq. (1) under Eqs. (2)–(3)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from tgaco_jax.api import plan
from tgaco_jax.metrics import check_path, first_revisit, objective, path_metrics
from tgaco_jax.planners.astar import astar
from tgaco_jax.planners.optimal import optimal
from tgaco_jax.world import CORNER_RULES, MOVES, corner_offsets

SHAPE = (5, 5, 4)
TINY = (4, 4, 3)
_T, _F = True, False
_LOOP_MAP = np.array(
    [
        [[_T, _F, _F], [_T, _T, _F], [_T, _F, _F], [_F, _F, _F]],
        [[_F, _F, _F], [_F, _F, _F], [_T, _T, _T], [_T, _T, _T]],
        [[_T] * 3] * 4,
        [[_T] * 3] * 4,
    ]
)
SETTINGS = settings(max_examples=30)


def _angle_deg(a, b) -> float:
    """The angle between two integer move vectors, from the vectors themselves."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.array_equal(a, b):
        return 0.0
    cos = float(a @ b) / math.sqrt(float(a @ a) * float(b @ b))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def reference_optimum(occ, start, goal, rule, lambda1, lambda2, max_turn, max_pitch) -> float:
    """Plain Dijkstra over (cell, incoming move) states, written from the definitions:
    corner_offsets for legality, vector angles for θ and pitch, no start-state turn."""
    shape = np.array(occ.shape)

    def free(c) -> bool:
        return bool(np.all(c >= 0) and np.all(c < shape) and not occ[tuple(c)])

    moves = []
    for m in MOVES:
        length = math.sqrt(float(m @ m))
        pitch = math.degrees(math.atan2(abs(int(m[2])), math.hypot(int(m[0]), int(m[1]))))
        if pitch <= max_pitch + 1e-9:
            moves.append((tuple(int(v) for v in m), length, corner_offsets(m, rule)))
    start_state = (tuple(start), None)
    best = {start_state: 0.0}
    heap = [(0.0, 0, start_state)]
    counter = 1
    done = set()
    while heap:
        f, _, state = heapq.heappop(heap)
        if state in done:
            continue
        cell, d = state
        if cell == tuple(goal):
            return f
        done.add(state)
        for m, length, need in moves:
            theta = 0.0 if d is None else _angle_deg(d, m)
            if theta > max_turn + 1e-9:
                continue
            if not all(free(np.add(cell, e)) for e in need):
                continue
            nxt = (tuple(int(v) for v in np.add(cell, m)), m)
            cost = f + lambda1 * length + lambda2 * theta
            if cost < best.get(nxt, math.inf):
                best[nxt] = cost
                heapq.heappush(heap, (cost, counter, nxt))
                counter += 1
    return math.inf


@st.composite
def problem(draw, shape=SHAPE):
    """A random map with about 25 % blocked cells, and two distinct free cells."""
    n = shape[0] * shape[1] * shape[2]
    occ = (np.array(draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))) == 0).reshape(shape)
    free = np.argwhere(~occ)
    assume(len(free) >= 2)
    i = draw(st.integers(0, len(free) - 1))
    j = draw(st.integers(0, len(free) - 2))
    j += j >= i
    return occ, tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j])


@SETTINGS
@given(problem(), st.sampled_from(CORNER_RULES))
def test_lambda2_zero_gives_astar_distance(prob, rule):
    """With λ2 = 0 and no turn limit, the optimum's length is A*'s shortest length."""
    occ, s, g = prob
    a = astar(occ, s, g, rule=rule)
    o = optimal(occ, s, g, rule=rule, lambda1=1.0, lambda2=0.0, max_turn_deg=180.0)
    assert a.success == o.success
    if a.success:
        assert abs(o.distance - a.distance) < 1e-9
        assert abs(o.objective - a.distance) < 1e-9


@SETTINGS
@given(problem())
def test_optimum_is_no_worse_than_astar_path(prob):
    """The optimum's Eq. (1) never exceeds that of A*'s path (when A*'s path is admissible)."""
    occ, s, g = prob
    a = astar(occ, s, g)
    if not a.success:
        return
    a_obj = objective(a.path, 0.8, 0.2)
    loose = optimal(occ, s, g, max_turn_deg=180.0)
    assert loose.success
    assert loose.objective <= a_obj + 1e-9
    tight = optimal(occ, s, g, max_turn_deg=90.0)
    if check_path(a.path, occ, s, g, max_turn_deg=90.0) is None:
        assert tight.success
        assert tight.objective <= a_obj + 1e-9
    if tight.success:
        assert tight.objective >= loose.objective - 1e-9
        assert check_path(tight.path, occ, s, g, max_turn_deg=90.0) is None


@SETTINGS
@given(
    problem(TINY),
    st.sampled_from(CORNER_RULES),
    st.sampled_from([(0.8, 0.2), (1.0, 0.0), (0.3, 1.5), (1.0, 0.01)]),
    st.sampled_from([45.0, 90.0, 135.0, 180.0]),
    st.sampled_from([45.0, 90.0]),
)
@example(  # found by hypothesis: under a 45° pitch limit the cheapest route loops through (1,0,2)
    prob=(_LOOP_MAP, (1, 0, 0), (0, 0, 1)),
    rule="strict",
    lambdas=(0.8, 0.2),
    max_turn=90.0,
    max_pitch=45.0,
)
def test_optimum_equals_brute_force_state_dijkstra(prob, rule, lambdas, max_turn, max_pitch):
    """On a tiny map, optimal() equals an independent Dijkstra over (cell, direction) states."""
    occ, s, g = prob
    l1, l2 = lambdas
    ref = reference_optimum(occ, s, g, rule, l1, l2, max_turn, max_pitch)
    res = optimal(
        occ,
        s,
        g,
        rule=rule,
        lambda1=l1,
        lambda2=l2,
        max_turn_deg=max_turn,
        max_pitch_deg=max_pitch,
    )
    if math.isinf(ref):
        assert not res.success and res.path.shape == (0, 3) and "not reachable" in res.message
        return
    assert res.success, res.message
    assert abs(res.objective - ref) < 1e-9
    assert abs(path_metrics(res.path, l1, l2).objective - ref) < 1e-9
    why = check_path(res.path, occ, s, g, rule=rule, max_turn_deg=max_turn, max_pitch_deg=max_pitch)
    # a tight turn or pitch limit can make a loop the cheapest way to turn: the raw search
    # returns that route (plan() turns it into a failure with a lower bound, tested below);
    # every other rule of a path holds either way
    if first_revisit(res.path) is None:
        assert why is None
    else:
        assert why is not None and "revisits cell" in why


@pytest.mark.parametrize(
    "seed, rule, l1, l2, turn",
    [
        (1, "strict", 0.8, 0.2, 90.0),
        # the maps on which a wrong sign or bound in the heuristic's angle term (its cross
        # product, dot product, cap or shrink factor) or in the queue's key returned a worse
        # route (mutation testing, TESTING.md)
        (0, "strict", 0.8, 0.2, 90.0),
        (2, "none", 0.8, 0.2, 90.0),
        (17, "none", 0.8, 0.2, 90.0),
        (8, "strict", 0.05, 2.0, 45.0),
        (8, "strict", 0.3, 1.5, 135.0),
    ],
)
def test_optimum_equals_brute_force_on_a_larger_random_map(seed, rule, l1, l2, turn):
    """8×8×6 maps, corner to corner: optimal() equals the reference."""
    rng = np.random.default_rng(seed)
    occ = rng.random((8, 8, 6)) < 0.25
    occ[0, 0, 0] = occ[7, 7, 5] = False
    ref = reference_optimum(occ, (0, 0, 0), (7, 7, 5), rule, l1, l2, turn, 90.0)
    res = optimal(occ, (0, 0, 0), (7, 7, 5), rule=rule, lambda1=l1, lambda2=l2, max_turn_deg=turn)
    assert res.success and abs(res.objective - ref) < 1e-9


@pytest.mark.parametrize("shape, goal", [((4, 4, 4), (1, 2, 3)), ((5, 5, 5), (1, 4, 2))])
def test_optimum_equals_brute_force_on_an_empty_map(shape, goal):
    """Open space, a goal off every move direction: the angle heuristic must stay a bound."""
    occ = np.zeros(shape, bool)
    ref = reference_optimum(occ, (0, 0, 0), goal, "strict", 0.8, 0.2, 90.0, 90.0)
    assert abs(optimal(occ, (0, 0, 0), goal).objective - ref) < 1e-9


def test_expanded_states_on_routes_the_heuristic_knows_exactly():
    """Along a move direction in open space h is exact, so A* expands one state a move; a
    goal off the directions costs a little more (hand-counted)."""
    empty = np.zeros((4, 4, 4), bool)
    assert optimal(np.zeros((6, 6, 6), bool), (0, 0, 0), (0, 5, 5)).extras["expanded"] == 5
    assert optimal(empty, (0, 0, 0), (0, 0, 1)).extras["expanded"] == 1
    assert optimal(empty, (0, 0, 0), (0, 0, 2), lambda1=1.0, lambda2=0.01).extras["expanded"] == 2
    assert optimal(empty, (0, 0, 0), (0, 1, 2)).extras["expanded"] == 3


def test_pitch_precheck_fails_before_the_state_search():
    """A goal straight above under max_pitch_deg = 0: the cell pre-check fails, no state is
    expanded, and the message blames the pitch limit only; runtimes are real durations."""
    import time

    occ = np.zeros((4, 4, 4), bool)
    t = time.perf_counter()
    flat = optimal(occ, (0, 0, 0), (0, 0, 3), max_pitch_deg=0.0)
    wall = time.perf_counter() - t
    assert not flat.success and flat.extras["expanded"] == 0
    assert "max_pitch_deg 0" in flat.message and "max_turn_deg" not in flat.message
    assert 0 <= flat.runtime_s <= wall
    t = time.perf_counter()
    ok = optimal(occ, (0, 0, 0), (0, 0, 3))
    assert ok.success and 0 <= ok.runtime_s <= time.perf_counter() - t


def test_a_goal_at_the_origin_reached_by_move_zero():
    """State index 0 is (cell 0, move 0 = (-1,-1,-1)): a real goal state, not "none found"."""
    r = optimal(np.zeros((3, 3, 3), bool), (2, 2, 2), (0, 0, 0))
    assert r.success and r.path.tolist() == [[2, 2, 2], [1, 1, 1], [0, 0, 0]]
    assert "max_turn_deg 90," in optimal(np.zeros((3, 3, 3), bool), (0, 0, 0), (2, 2, 2)).message


def test_straight_corridor_has_zero_angle():
    """A straight corridor: the optimum goes straight, no turn, f = λ1·length."""
    occ = np.ones((3, 8, 3), bool)
    occ[1, :, 1] = False
    res = optimal(occ, (1, 0, 1), (1, 7, 1))
    assert res.success and res.algorithm == "optimal"
    assert res.distance == pytest.approx(7.0)
    assert res.total_angle_deg == 0.0 and res.turns == 0
    assert res.objective == pytest.approx(0.8 * 7.0)


def test_open_map_prefers_one_turn_over_the_staircase():
    """Empty 5×3×1 from (0,0,0) to (4,2,0): two diagonals then two straight moves, one 45° turn."""
    res = optimal(np.zeros((5, 3, 1), bool), (0, 0, 0), (4, 2, 0))
    assert res.turns == 1
    assert res.total_angle_deg == pytest.approx(45.0)
    assert res.objective == pytest.approx(0.8 * (2 + 2 * math.sqrt(2)) + 0.2 * 45.0)


def _l_corridor(width: int) -> np.ndarray:
    """A flat L-shaped corridor of the given width: along +y, then along +x."""
    occ = np.ones((8, 8, 1), bool)
    occ[:width, :, 0] = False
    occ[:, 8 - width :, 0] = False
    return occ


def test_turn_limit_is_respected_when_the_map_forces_a_turn():
    """max_turn_deg = 45 in a wide L: two 45° turns instead of one 90° turn."""
    occ = _l_corridor(3)
    res = optimal(occ, (0, 0, 0), (7, 7, 0), max_turn_deg=45.0)
    assert res.success, res.message
    assert check_path(res.path, occ, (0, 0, 0), (7, 7, 0), max_turn_deg=45.0) is None
    assert path_metrics(res.path).max_turn_deg <= 45.0 + 1e-9
    loose = optimal(occ, (0, 0, 0), (7, 7, 0), max_turn_deg=90.0)
    assert loose.objective <= res.objective + 1e-9


def test_turn_limit_can_make_the_goal_unreachable():
    """A width-1 L corridor needs a 90° turn: with max_turn_deg = 45 there is no path."""
    occ = _l_corridor(1)
    assert optimal(occ, (0, 0, 0), (7, 7, 0), max_turn_deg=90.0).success
    res = optimal(occ, (0, 0, 0), (7, 7, 0), max_turn_deg=45.0)
    assert not res.success and res.path.shape == (0, 3)
    assert "not reachable" in res.message and "max_turn_deg 45" in res.message
    assert math.isinf(res.objective)


def test_pitch_limit_is_respected():
    """max_pitch_deg = 0 forbids every climb; 45 forbids vertical moves only."""
    occ = np.zeros((4, 4, 4), bool)
    flat = optimal(occ, (0, 0, 0), (0, 0, 3), max_pitch_deg=0.0)
    assert not flat.success and "max_pitch_deg 0" in flat.message
    res = optimal(occ, (0, 0, 0), (0, 0, 3), max_pitch_deg=45.0)
    assert res.success
    assert check_path(res.path, occ, (0, 0, 0), (0, 0, 3), max_pitch_deg=45.0) is None
    assert path_metrics(res.path).max_pitch_deg <= 45.0 + 1e-9


def test_unreachable_goal_fails_with_reason():
    """A full wall: a failed result whose message names the cells and the rule."""
    occ = np.zeros(SHAPE, bool)
    occ[:, 2] = True
    res = optimal(occ, (0, 0, 0), (4, 4, 3))
    assert not res.success
    assert res.message.startswith(
        "goal (4, 4, 3) is not reachable from start (0, 0, 0) under rule 'strict'"
    )


def test_deterministic():
    """Same inputs, same path."""
    rng = np.random.default_rng(3)
    occ = rng.random((8, 8, 6)) < 0.25
    occ[0, 0, 0] = occ[7, 7, 5] = False
    a = optimal(occ, (0, 0, 0), (7, 7, 5))
    b = optimal(occ, (0, 0, 0), (7, 7, 5))
    assert np.array_equal(a.path, b.path) and a.extras == b.extras


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"lambda1": -1.0}, "lambda1"),
        ({"lambda2": float("nan")}, "lambda2"),
        ({"max_turn_deg": 200.0}, "max_turn_deg"),
        ({"max_pitch_deg": -1.0}, "max_pitch_deg"),
        ({"rule": "corner"}, "unknown corner rule"),
        ({"goal": (9, 9, 9)}, "outside the map"),
    ],
)
def test_bad_inputs_raise_value_error(kwargs, match):
    """Out-of-range weights, limits, rules and cells raise ValueError."""
    args = {"goal": (3, 3, 3), **kwargs}
    goal = args.pop("goal")
    with pytest.raises(ValueError, match=match):
        optimal(np.zeros((4, 4, 4), bool), (0, 0, 0), goal, **args)


def test_an_optimal_route_that_loops_is_a_lower_bound_not_a_path():
    """Under a 45° turn limit the exact optimum over (cell, move) states may pass a cell twice
    (a loop is its cheapest way to turn): plan() then fails, naming the loop, and reports the
    route's f as a lower bound that no colony path beats."""
    rng = np.random.default_rng(11)  # found by search: the optimum revisits cell 5
    occ = rng.random((6, 6, 6)) < 0.2
    free = np.argwhere(~occ)
    i, j = rng.choice(len(free), 2, replace=False)
    s, g = (tuple(int(v) for v in free[k]) for k in (i, j))
    prob = {"lambda1": 1.0, "lambda2": 0.0, "max_turn_deg": 45.0}
    route = optimal(occ, s, g, max_turn_deg=45.0, lambda1=1.0, lambda2=0.0)
    assert route.success and "revisits cell 5" in first_revisit(route.path)
    res = plan(occ, s, g, algorithm="optimal", params=prob)
    assert not res.success and "passes a cell twice" in res.message
    assert res.extras["lower_bound"] == pytest.approx(route.objective)
    colony = plan(occ, s, g, algorithm="tgaco", params=prob, config={"n_ants": 16, "n_iters": 8})
    if colony.success:
        assert check_path(colony.path, occ, s, g, max_turn_deg=45.0) is None
        assert colony.objective >= res.extras["lower_bound"] - 1e-9
