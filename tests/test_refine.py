"""The tube refinement (planners/refine.py, ``Config.refine``): hand-checked tubes and paths,
never worse than its input, exact when the tube is the whole map, a host step that never
recompiles the colony."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from _maps import random_map
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import tgaco_jax as tj
from tgaco_jax.grid import MOVES
from tgaco_jax.metrics import check_path, path_metrics
from tgaco_jax.params import Config
from tgaco_jax.planners.refine import refine, refine_path, tube_cells, tube_moves
from tgaco_jax.problem import make_problem
from tgaco_jax.world import make_world

SMALL = {"n_ants": 8, "n_iters": 4}


def test_tube_cells_of_a_corner_cell_are_its_ball_inside_the_map():
    # (0,0,0) in a 3x3x3 map, radius 1: x, y, z in {0, 1}; flat index 9x + 3y + z
    want = sorted(9 * x + 3 * y + z for x in (0, 1) for y in (0, 1) for z in (0, 1))
    assert tube_cells([[0, 0, 0]], (3, 3, 3), 1).tolist() == want
    assert tube_cells([[1, 1, 1]], (3, 3, 3), 0).tolist() == [13]
    assert len(tube_cells([[1, 1, 1]], (3, 3, 3), 1)) == 27
    # two path cells share their balls' overlap once
    assert len(tube_cells([[0, 0, 0], [0, 0, 1]], (1, 1, 5), 1)) == 3


@pytest.mark.parametrize("rule", ["strict", "none"])
def test_tube_moves_are_the_legal_moves_between_tube_cells(rule):
    """Against a brute force: bit m of cell c is set iff m is legal from c and c + m is in
    the tube."""
    occ, s, g = random_map(3, 0.25, (5, 4, 6))
    world = make_world(occ, s, g, rule)
    rng = np.random.default_rng(0)
    path = np.argwhere(~occ)[rng.choice(int((~occ).sum()), 4, replace=False)]
    tube = tube_cells(path, occ.shape, 1)
    words = tube_moves(world.legal, tube)
    assert words.shape == tube.shape and words.dtype == np.uint32
    got = dict(zip(tube.tolist(), words.tolist(), strict=True))
    inside = set(tube.tolist())
    for c in tube.tolist():
        xyz = np.array(np.unravel_index(c, occ.shape))
        want = 0
        for m, mv in enumerate(MOVES):
            d = xyz + mv
            if not (int(world.legal.reshape(-1)[c]) >> m) & 1:
                continue
            if np.all(d >= 0) and np.all(d < occ.shape):
                if int(np.ravel_multi_index(d, occ.shape)) in inside:
                    want |= 1 << m
        assert got[c] == want, (c, bin(got[c]), bin(want))


ZIGZAG = np.array([[0, 0, 0], [1, 1, 0], [2, 0, 0], [3, 1, 0], [4, 0, 0]])


def test_a_zigzag_becomes_the_straight_line_its_tube_holds():
    """On an empty 5x3x1 map the zigzag (length 4√2, three 90° turns: f = 0.8·4√2 + 0.2·270)
    refines, in its radius-1 tube, to the straight row y = 0 (f = 0.8·4 = 3.2)."""
    occ = np.zeros((5, 3, 1), bool)
    world = make_world(occ, (0, 0, 0), (4, 0, 0), "strict")
    prob = make_problem()
    r = refine_path(ZIGZAG, world.legal, prob, 1)
    assert r.changed and r.note == ""
    assert r.objective_before == pytest.approx(0.8 * 4 * math.sqrt(2) + 0.2 * 270)
    assert r.objective_after == pytest.approx(3.2)
    assert r.path.tolist() == [[x, 0, 0] for x in range(5)]
    # radius 0: the tube is the zigzag's own cells, and the zigzag is the only route through them
    r0 = refine_path(ZIGZAG, world.legal, prob, 0)
    assert not r0.changed and r0.path.tolist() == ZIGZAG.tolist()
    assert r0.note == "the colony's path is already the tube's optimum"


def test_a_search_that_spends_its_budget_keeps_the_path_and_halves_the_radius():
    """Budget 1: the zigzag's search stops after the start state; refine() then tries radius
    4, 2, 1 and 0 (four spent budgets) and keeps the input. Budget 100 is enough."""
    occ = np.zeros((5, 3, 1), bool)
    world = make_world(occ, (0, 0, 0), (4, 0, 0), "strict")
    prob = make_problem()
    r = refine_path(ZIGZAG, world.legal, prob, 1, budget=1)
    assert r.exhausted and not r.changed and r.expanded == 1
    assert r.note == "the search spent its budget of 1 states"
    path, info = refine(ZIGZAG, world.legal, prob, 4, 3, 1)
    assert path.tolist() == ZIGZAG.tolist()
    assert info["budget_spent"] == 4 and info["radius_used"] == 0
    assert info["rounds"] == 1 and info["changed"] == 0 and info["searches"] == 4
    assert "shrunk to 0 when a search spent its budget of 1 states" in info["message"]
    path, info = refine(ZIGZAG, world.legal, prob, 4, 3, 100)
    assert path.tolist() == [[x, 0, 0] for x in range(5)]
    assert info["budget_spent"] == 0 and info["changed"] == 1 and info["rounds"] == 2
    assert info["radius_used"] == 4


def test_an_obstacle_in_the_tube_is_respected():
    """Block the straight row's middle cell: the refined path goes round it (and never cuts
    a corner under the strict rule)."""
    occ = np.zeros((5, 3, 1), bool)
    occ[2, 0, 0] = True
    path = np.array([[0, 0, 0], [1, 1, 0], [2, 1, 0], [3, 1, 0], [4, 0, 0]])
    world = make_world(occ, (0, 0, 0), (4, 0, 0), "strict")
    prob = make_problem()
    r = refine_path(path, world.legal, prob, 1)
    assert check_path(r.path, world, problem=prob) is None
    assert r.objective_after <= r.objective_before
    assert [2, 0, 0] not in r.path.tolist()


@st.composite
def refine_case(draw):
    seed = draw(st.integers(0, 10**6))
    occ, s, g = random_map(seed, draw(st.sampled_from([0.0, 0.15, 0.3])), (5, 5, 5))
    lam1 = draw(st.sampled_from([0.05, 0.8, 1.0]))
    lam2 = draw(st.sampled_from([0.0, 0.2, 2.0]))
    turn = draw(st.sampled_from([180.0, 90.0]))
    radius = draw(st.sampled_from([0, 1, 2]))
    rule = draw(st.sampled_from(["strict", "sides", "none"]))
    budget = draw(st.sampled_from([None, 1, 30, 300]))
    return occ, s, g, rule, lam1, lam2, turn, radius, budget


@given(refine_case())
@settings(max_examples=40)
def test_refinement_is_valid_and_never_worse(case):
    """From any valid path (A*'s), the refined one is valid under every limit, runs between
    the same cells and has f no larger; with l_max = the input's length it stays within it."""
    occ, s, g, rule, lam1, lam2, turn, radius, budget = case
    world = make_world(occ, s, g, rule)
    base = tj.plan(world, algorithm="astar")
    assume(base.success)
    length = path_metrics(base.path).distance
    prob = make_problem(lambda1=lam1, lambda2=lam2, max_turn_deg=turn, l_max=length + 1e-9)
    assume(check_path(base.path, world, problem=prob) is None)
    r = refine_path(base.path, world.legal, prob, radius, budget=budget)
    assert check_path(r.path, world, problem=prob) is None
    assert r.objective_after <= r.objective_before + 1e-9
    assert r.objective_after == pytest.approx(path_metrics(r.path, problem=prob).objective)
    assert r.changed == (r.path.tolist() != np.asarray(base.path).tolist())
    assert r.expanded <= (budget if budget is not None else r.expanded)
    assert not (r.exhausted and r.changed)
    # the rounds: each around the last path, never worse, valid at every step; in stretches
    # of 2 moves too (every second round shifted by one)
    window = 3 if len(base.path) % 2 else 0
    path, info = refine(base.path, world.legal, prob, 2, 3, budget, window)
    assert check_path(path, world, problem=prob) is None
    f = path_metrics(path, problem=prob).objective
    assert f <= r.objective_before + 1e-9 and info["colony_objective"] == r.objective_before
    assert info["rounds"] <= 3 and info["changed"] <= info["rounds"]


@given(st.integers(0, 10**6), st.sampled_from([0.0, 0.2]))
@settings(max_examples=20)
def test_a_tube_that_covers_the_map_gives_the_exact_optimum(seed, p_block):
    """Radius = the map's size: the tube is the whole map, so the refined f is the exact
    planner's (an independent run of the same search over the unrestricted mask)."""
    occ, s, g = random_map(seed, p_block, (5, 5, 5))
    world = make_world(occ, s, g, "strict")
    base = tj.plan(world, algorithm="astar")
    assume(base.success)
    exact = tj.plan(world, algorithm="optimal")
    assume(exact.success)  # a simple path (no loop is the cheapest way to turn)
    prob = make_problem()
    assume(check_path(base.path, world, problem=prob) is None)
    r = refine_path(base.path, world.legal, prob, 5)
    assert r.objective_after == pytest.approx(exact.objective, rel=1e-12)


def test_config_refine_fields_are_checked():
    with pytest.raises(
        ValueError, match="config.refine = 'ball' is not allowed; allowed: none, tube"
    ):
        Config(refine="ball")
    with pytest.raises(ValueError, match="refine_radius must be an integer >= 0"):
        Config(refine_radius=-1)
    with pytest.raises(ValueError, match="refine_rounds must be a positive integer"):
        Config(refine_rounds=0)
    with pytest.raises(ValueError, match="refine_budget must be a positive integer"):
        Config(refine_budget=0)
    c = Config(refine="tube", refine_radius=2, refine_rounds=5, refine_budget=9, n_ants=7)
    assert c.engine() == Config(n_ants=7)
    assert np.int64(3) == Config(refine_radius=np.int64(3)).refine_radius


def test_the_preset_refines_the_colonys_path_without_recompiling():
    """TGACO-plus refines by default: its f is at most the colony's own (extras["refine"]
    ["colony_objective"], equal to a run with refine = none, whose history is the same); the
    radius and rounds change no compiled program."""
    plus = tj.plan("walls-20", algorithm="tgaco-plus", config=SMALL, seed=1)
    bare = tj.plan("walls-20", algorithm="tgaco-plus", config={**SMALL, "refine": "none"}, seed=1)
    assert bare.extras["traces"] == 0 and "refine" not in bare.extras
    info = plus.extras["refine"]
    assert info["colony_objective"] == bare.objective
    assert plus.objective <= bare.objective
    md = tj.load_map("walls-20")
    world = make_world(md.occupancy, md.start, md.goal, "strict")
    assert check_path(plus.path, world, problem=tj.Problem()) is None
    for k, v in bare.history.items():
        np.testing.assert_array_equal(plus.history[k], v)
    assert plus.extras["times"]["refine_s"] == info["seconds"]
    again = tj.plan(
        "walls-20",
        algorithm="tgaco-plus",
        config={**SMALL, "refine_radius": 1, "refine_rounds": 1},
        seed=1,
    )
    assert again.extras["traces"] == 0 and again.compile_s == 0.0
    assert again.extras["refine"]["radius"] == 1 and again.extras["refine"]["rounds"] == 1


def _zigzag_world():
    return make_world(np.zeros((5, 3, 1), bool), (0, 0, 0), (4, 0, 0), "strict")


def test_tube_moves_into_the_first_and_out_of_the_map():
    """A move into tube[0] (flat index 0) is kept; a move that leaves the map is dropped even
    when the mask claims it (a flat offset would wrap into another row)."""
    w = make_world(np.zeros((3, 3, 3), bool), (1, 1, 1), (2, 2, 2), "strict")
    tube = tube_cells([[1, 1, 1]], (3, 3, 3), 1)
    got = dict(zip(tube.tolist(), tube_moves(w.legal, tube).tolist(), strict=True))
    down = MOVES.tolist().index([0, 0, -1])
    assert got[1] >> down & 1  # (0,0,1) -> (0,0,0)
    legal = np.full((1, 2, 2), (1 << 26) - 1, dtype=np.uint32)
    up = MOVES.tolist().index([0, 0, 1])
    assert not tube_moves(legal, np.arange(4))[1] >> up & 1  # (0,0,1) + z leaves the map


def test_refined_records_are_frozen_and_timed():
    w = _zigzag_world()
    for radius in (0, 1):
        t = time.perf_counter()
        r = refine_path(ZIGZAG, w.legal, make_problem(), radius)
        assert 0 <= r.seconds <= time.perf_counter() - t
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.note = "x"  # type: ignore[misc]


def test_a_goal_at_the_origin_is_a_route_found():
    w = make_world(np.zeros((3, 3, 3), bool), (2, 2, 2), (0, 0, 0), "strict")
    p = np.array([[2, 2, 2], [2, 1, 1], [1, 1, 1], [0, 0, 0]])
    r = refine_path(p, w.legal, make_problem(), 1)
    assert r.changed and r.path.tolist() == [[2, 2, 2], [1, 1, 1], [0, 0, 0]]


@pytest.mark.parametrize("l_max", [4.0, 10.0])
def test_a_finite_l_max_that_the_refined_path_meets(l_max):
    """The straight row has length exactly 4: l_max 4 (equal) and 10 both let it through."""
    r = refine_path(ZIGZAG, _zigzag_world().legal, make_problem(l_max=l_max), 1)
    assert r.changed and r.path.tolist() == [[x, 0, 0] for x in range(5)]


def test_a_tiny_improvement_above_the_noise_floor_counts():
    """λ1 = 1e-9, λ2 = 0: f drops by 1e-9·(4√2 − 4) = 1.66e-9, above the 1e-9·max(1, |f|)
    noise floor, so the path changes."""
    r = refine_path(ZIGZAG, _zigzag_world().legal, make_problem(lambda1=1e-9, lambda2=0.0), 1)
    assert r.changed


TENT = np.array(
    [
        [0, 0, 0],
        [1, 1, 0],
        [2, 2, 0],
        [3, 3, 0],
        [4, 4, 0],
        [5, 3, 0],
        [6, 2, 0],
        [7, 1, 0],
        [8, 0, 0],
    ]
)


def test_rounds_and_their_record(monkeypatch):
    """refine(): the zigzag takes two rounds at radius 1 (one changes it, one confirms), its
    record sums the rounds; the tent needs three changing rounds at radius 1 to flatten;
    radius 0 keeps the zigzag with the reason."""
    import tgaco_jax.planners.refine as mod

    w = _zigzag_world()
    prob = make_problem()
    t = time.perf_counter()
    _, info = refine(ZIGZAG, w.legal, prob, 1, 3)
    wall = time.perf_counter() - t
    r1 = refine_path(ZIGZAG, w.legal, prob, 1)
    r2 = refine_path(r1.path, w.legal, prob, 1)
    assert info["rounds"] == 2 and info["changed"] == 1 and info["budget_spent"] == 0
    assert info["expanded"] == r1.expanded + r2.expanded
    assert info["tube_cells"] == max(r1.tube_cells, r2.tube_cells)
    assert 0 <= info["seconds"] <= wall
    assert info["message"].startswith("refined in its tube (radius 1; 1 of 2 searches changed it)")
    _, info0 = refine(ZIGZAG, w.legal, prob, 0, 3)
    assert info0["message"] == (
        "tube refinement (radius 0) kept the path: the colony's path is already the tube's optimum"
    )
    seen = []
    real = mod.refine_path

    def spy(*a, **k):
        seen.append(real(*a, **k))
        return seen[-1]

    monkeypatch.setattr(mod, "refine_path", spy)
    tent_world = make_world(np.zeros((9, 5, 1), bool), (0, 0, 0), (8, 0, 0), "strict")
    p, info = mod.refine(TENT, tent_world.legal, prob, 1, 5)
    assert info["rounds"] == 4 and info["changed"] == 3
    assert p.tolist() == [[x, 0, 0] for x in range(9)]
    assert info["seconds"] == sum(r.seconds for r in seen)
    assert info["expanded"] == sum(r.expanded for r in seen)
    assert info["tube_cells"] == max(r.tube_cells for r in seen)
    assert info["colony_objective"] == seen[0].objective_before


def test_windows_cut_a_path_every_window_moves():
    from tgaco_jax.planners.refine import _windows

    assert _windows(5, 0, 0) == [0, 4]  # no window: the whole path
    assert _windows(5, 4, 0) == [0, 4]  # a path no longer than the window
    assert _windows(11, 4, 0) == [0, 4, 8, 10]
    assert _windows(11, 4, 2) == [0, 2, 6, 10]
    assert _windows(9, 4, 0) == [0, 4, 8]


def test_a_stretch_is_searched_between_its_own_moves():
    """The tent's middle stretch (cells 2..6) flattens only as far as its ends allow: it must
    enter cell 2 by the path's move (1,1,0) and cell 6 by its move (1,-1,0), and the cells
    outside stay as they were; the whole stays valid and f drops."""
    world = make_world(np.zeros((9, 5, 1), bool), (0, 0, 0), (8, 0, 0), "strict")
    prob = make_problem()
    r = refine_path(TENT, world.legal, prob, 1, stretch=(2, 6))
    assert r.changed and r.objective_after < r.objective_before
    assert check_path(r.path, world, problem=prob) is None
    assert r.path[:3].tolist() == TENT[:3].tolist() and r.path[-3:].tolist() == TENT[-3:].tolist()
    k = len(r.path)
    assert (r.path[3] - r.path[2]).tolist() != [0, 0, 0]
    assert (r.path[k - 3] - r.path[k - 4]).tolist() == [1, -1, 0]  # enters cell 6 as before
    with pytest.raises(ValueError, match=r"stretch must be \(i, j\) with 0 <= i < j <= 8"):
        refine_path(TENT, world.legal, prob, 1, stretch=(5, 5))


def test_a_long_path_refined_in_windows_stays_valid_and_gains():
    """The tent in stretches of 4 moves: the first round's cut at the apex (cell 4) keeps it,
    the second round's cuts (2 and 6) let its stretch round it off (√2 + 1 + 1 + √2 with two
    45° turns instead of 4√2 with one of 90°); the result is valid."""
    world = make_world(np.zeros((9, 5, 1), bool), (0, 0, 0), (8, 0, 0), "strict")
    prob = make_problem()
    f0 = path_metrics(TENT, problem=prob).objective
    path, info = refine(TENT, world.legal, prob, 1, 6, None, 4)
    assert check_path(path, world, problem=prob) is None
    assert (
        path_metrics(path, problem=prob).objective
        < f0 - 0.8 * (4 * math.sqrt(2) - 2 - 2 * math.sqrt(2)) + 1e-9
    )
    assert info["window"] == 4 and info["searches"] >= 4 and info["changed"] >= 1
    assert "rounds over stretches of 4 moves" in info["message"]
    with pytest.raises(
        ValueError, match="refine_window must be 0 .the whole path. or an integer >= 3"
    ):
        Config(refine_window=2)


def test_windows_edge_cases():
    from tgaco_jax.planners.refine import _windows

    assert _windows(5, 1, 0) == [0, 1, 2, 3, 4]  # a window of one move cuts at every cell
    assert _windows(5, 4, 2) == [0, 4]  # last == window: one stretch, whatever the offset
    assert _windows(10, 2, 1) == [0, 1, 3, 5, 7, 9]  # an offset of 1 is an offset


def test_a_stretchs_tube_leaves_out_the_rest_of_the_path():
    """A straight 7-cell path on an empty 7x3x1 map, radius 1: the stretch (0, 3) has a tube
    of cells x ≤ 4 less the path's cells 4 (15 - 1 = 14); (1, 6) has x ≥ 0 less cell 0
    (21 - 1 = 20)."""
    world = make_world(np.zeros((7, 3, 1), bool), (0, 1, 0), (6, 1, 0), "strict")
    line = np.array([[x, 1, 0] for x in range(7)])
    prob = make_problem()
    assert refine_path(line, world.legal, prob, 1, stretch=(0, 3)).tube_cells == 14
    assert refine_path(line, world.legal, prob, 1, stretch=(1, 6)).tube_cells == 20


def test_a_stretch_enters_by_the_paths_own_move():
    """Rule none, no turn limit: the stretch (1, 4) starts at (3,1,0), entered by +y, and its
    first move is charged the turn from +y; so charged, the best way on is (3,2,1) directly.
    (Searched as if the stretch started with no move, the input comes out unchanged: the
    mutant that drops the start direction for i = 1 survived every other test.)"""
    world = make_world(np.zeros((4, 4, 5), bool), (3, 0, 0), (2, 2, 2), "none")
    path = np.array([[3, 0, 0], [3, 1, 0], [3, 2, 0], [3, 2, 1], [2, 2, 2]])
    prob = make_problem(lambda1=1.0, lambda2=0.2, max_turn_deg=180.0)
    r = refine_path(path, world.legal, prob, 2, stretch=(1, 4))
    assert r.changed and r.path.tolist() == [[3, 0, 0], [3, 1, 0], [3, 2, 1], [2, 2, 2]]


def test_a_stretch_ending_at_state_zero_keeps_its_entering_move():
    """The stretch (0, 3) ends at cell 0 = (0,0,0), entered by move 0 = (-1,-1,-1): goal state
    index 0 must still demand that move (the rest of the path leaves (0,0,0) by +y)."""
    world = make_world(np.zeros((3, 3, 3), bool), (2, 0, 0), (0, 2, 0), "none")
    path = np.array([[2, 0, 0], [2, 1, 1], [1, 1, 1], [0, 0, 0], [0, 1, 0], [0, 2, 0]])
    r = refine_path(path, world.legal, make_problem(max_turn_deg=180.0), 1, stretch=(0, 3))
    assert r.changed and r.path.tolist() == [[2, 0, 0], [1, 1, 1], [0, 0, 0], [0, 1, 0], [0, 2, 0]]


def test_no_route_in_the_tube_is_not_a_spent_budget():
    """The zigzag breaks a 45° turn limit: its own tube (radius 0) has no route, which is told
    apart from a search that spent its budget."""
    r = refine_path(ZIGZAG, _zigzag_world().legal, make_problem(max_turn_deg=45.0), 0)
    assert not r.exhausted and not r.changed
    assert r.note == "the tube search found no route (the input breaks a limit)"
