"""Tests of tgaco_jax.engine: target guidance (Eq. 9), candidate masks (DESIGN §3), the
choice of Eq. (6), one walk step, the pheromone updates (Eqs. 7, 10–11) and backtracking.

Every jitted helper below is compiled once for one fixed map shape; the hand-made ant
states are built by setting the :class:`AntState` fields directly.
"""

from __future__ import annotations

import math
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tgaco_jax.engine import ant as WA
from tgaco_jax.engine import choice as WC
from tgaco_jax.engine import paths as WP
from tgaco_jax.engine import pheromone as ph
from tgaco_jax.engine.ant import (
    EXHAUSTED,
    FAILED,
    REACHED,
    WALKING,
    AntState,
    init_ant,
    make_tables,
)
from tgaco_jax.engine.choice import candidate_mask, make_choice, move_probabilities
from tgaco_jax.engine.heuristics import TG_DELTA, sign_pattern, target_guidance
from tgaco_jax.engine.plugins import plugins_for
from tgaco_jax.engine.walk import walk_colony, walk_step
from tgaco_jax.grid import NO_MOVE, TURN_CLASS_DEG
from tgaco_jax.metrics import ANGLE_TOL_DEG, LENGTH_TOL, check_path
from tgaco_jax.params import Config, make_colony_params, split_params
from tgaco_jax.problem import make_problem
from tgaco_jax.world import CORNER_RULES, MOVES, corner_offsets, make_world

SHAPE = (6, 6, 6)
N_CELLS = SHAPE[0] * SHAPE[1] * SHAPE[2]
N_STEPS = 16
MOVE_INDEX = {tuple(int(v) for v in m): i for i, m in enumerate(MOVES)}
SQ2, SQ3 = math.sqrt(2.0), math.sqrt(3.0)
HS = settings(max_examples=25)


# --------------------------------------------------------------------------- helpers


def mi(d) -> int:
    """Index into MOVES of the offset ``d``."""
    return MOVE_INDEX[tuple(int(v) for v in d)]


def flat(c, shape=SHAPE) -> int:
    return (int(c[0]) * shape[1] + int(c[1])) * shape[2] + int(c[2])


def pack_bits(cells, n_cells=N_CELLS) -> np.ndarray:
    """The engine's visited bitset (bit f%32 of word f//32) of a set of cells."""
    words = np.zeros((n_cells + 31) // 32, np.uint32)
    for c in cells:
        f = flat(c)
        words[f >> 5] |= np.uint32(1) << np.uint32(f & 31)
    return words


def make_ant(cell, *, prev=None, counts=(0, 0, 0), visited=()) -> AntState:
    """A walking ant at ``cell`` (marked visited, with ``visited``), entered by move ``prev``."""
    cell = np.asarray(cell, np.int32)
    depth = 0 if prev is None else 1
    stack = np.zeros(N_STEPS + 1, np.int32)
    moves = np.full(N_STEPS + 1, NO_MOVE, np.int32)
    if prev is not None:
        stack[0] = flat(cell - MOVES[prev])
        moves[1] = prev
    stack[depth] = flat(cell)
    return AntState(
        pos=jnp.int32(flat(cell)),
        xyz=jnp.asarray(cell),
        depth=jnp.int32(depth),
        stack=jnp.asarray(stack),
        moves=jnp.asarray(moves),
        visited=jnp.asarray(pack_bits([tuple(cell), *visited])),
        counts=jnp.asarray(counts, jnp.int32),
        turns=jnp.zeros(len(TURN_CLASS_DEG), jnp.int32),
        status=jnp.int32(WALKING),
        steps=jnp.int32(depth),
        entered=jnp.zeros(N_STEPS + 1, jnp.int32),
        n_entered=jnp.int32(0),
    )


def make_params(**kw):
    """The walk's dynamic inputs from one flat dict: (problem arrays, colony parameters)."""
    colony, problem = split_params(kw)
    return make_problem(problem).device(), make_colony_params(colony)


def plugins(deadlock="backtrack"):
    """TGACO's plug-ins (target heuristic, node pheromone) with the given deadlock policy."""
    return plugins_for(Config(deadlock=deadlock))


def empty_world(goal=(5, 5, 5), start=(0, 0, 0), rule="strict", occ=None):
    occ = np.zeros(SHAPE, bool) if occ is None else occ
    return make_world(occ, start, goal, rule)


@jax.jit
def _mask(legal, goal, params, ant):
    tab = make_tables(legal, goal, params[0])
    return candidate_mask(ant, tab)[0]


@jax.jit
def _probs(legal, goal, params, ant, tau):
    tab, ch = make_tables(legal, goal, params[0]), make_choice(params[1], plugins())
    return move_probabilities(ant, tab, ch, ph.init_state(tau), plugins())


@partial(jax.jit, static_argnames=("deadlock",))
def _step(legal, goal, params, ant, tau, u, deadlock="backtrack"):
    tab, ch = make_tables(legal, goal, params[0]), make_choice(params[1], plugins())
    return walk_step(ant, u, tab, ch, ph.init_state(tau), plugins(deadlock), N_STEPS)


def mask_of(world, ant, **params) -> set[tuple[int, int, int]]:
    """The engine's candidate moves, as a set of offsets."""
    m = np.asarray(
        _mask(jnp.asarray(world.legal), jnp.asarray(world.goal), make_params(**params), ant)
    )
    return {tuple(int(v) for v in MOVES[i]) for i in np.flatnonzero(m)}


def offsets(pred) -> set[tuple[int, int, int]]:
    return {tuple(int(v) for v in d) for d in MOVES if pred(d)}


ALL = offsets(lambda d: True)


def octile_ref(r) -> float:
    """Free-space 26-move shortest distance: body diagonals, then face diagonals, then axis."""
    a = sorted(abs(int(v)) for v in r)
    lo, mid, hi = a
    return SQ3 * lo + SQ2 * (mid - lo) + (hi - mid)


def ref_candidates(occ, rule, cell, goal, visited, prev, counts, max_turn, max_pitch, l_max):
    """DESIGN §3 candidates straight from the occupancy and corner_offsets, ``bool[26]``."""
    shape = np.array(occ.shape)
    cell = np.asarray(cell)

    def free(c):
        return bool(np.all(c >= 0) and np.all(c < shape) and not occ[tuple(c)])

    dist = counts[0] + SQ2 * counts[1] + SQ3 * counts[2]
    out = np.zeros(26, bool)
    for m, d in enumerate(MOVES):
        t = cell + d
        ok = all(free(cell + np.array(e)) for e in corner_offsets(d, rule))
        ok &= tuple(int(v) for v in t) not in visited
        if prev is not None:
            p = MOVES[prev].astype(float)
            cos = float(p @ d) / (np.linalg.norm(p) * np.linalg.norm(d))
            ok &= math.degrees(math.acos(max(-1.0, min(1.0, cos)))) <= max_turn + ANGLE_TOL_DEG
        pitch = math.degrees(math.atan2(abs(d[2]), math.hypot(d[0], d[1])))
        ok &= pitch <= max_pitch + ANGLE_TOL_DEG
        ok &= (
            dist + float(np.linalg.norm(d)) + octile_ref(np.asarray(goal) - t) <= l_max + LENGTH_TOL
        )
        out[m] = ok
    return out


# --------------------------------------------------------------------------- 1. T_G, Eq. (9)


def tg(cell, goal, d) -> float:
    """The engine's T_G for move ``d`` from ``cell`` towards ``goal``."""
    pat = int(sign_pattern(jnp.asarray(cell, jnp.int32), jnp.asarray(goal, jnp.int32)))
    return float(target_guidance(TG_DELTA[pat, mi(d)]))


def test_target_guidance_values_of_eq9():
    """T_G(δ) = (sin(δ·π/6) + 1)/2: 1 at δ=3, 0 at δ=−3, ½ at δ=0, ¾ and ¼ at ±1."""
    want = {
        3: 1.0,
        2: (1 + SQ3 / 2) / 2,
        1: 0.75,
        0: 0.5,
        -1: 0.25,
        -2: (1 - SQ3 / 2) / 2,
        -3: 0.0,
    }
    got = np.asarray(target_guidance(jnp.arange(-3, 4)))
    np.testing.assert_allclose(got, [want[k] for k in range(-3, 4)], atol=1e-6)


def test_target_guidance_straight_at_goal_on_body_diagonal_is_one_and_away_is_zero():
    """On a body diagonal to the goal, moving at it gives T_G = 1, straight away gives 0."""
    c, g = (2, 2, 2), (5, 5, 5)
    assert tg(c, g, (1, 1, 1)) == pytest.approx(1.0, abs=1e-6)
    assert tg(c, g, (-1, -1, -1)) == pytest.approx(0.0, abs=1e-6)
    # the other sign octant too
    assert tg((4, 1, 3), (0, 5, 0), (-1, 1, -1)) == pytest.approx(1.0, abs=1e-6)
    assert tg((4, 1, 3), (0, 5, 0), (1, -1, 1)) == pytest.approx(0.0, abs=1e-6)


def test_target_guidance_sideways_moves_by_hand():
    """Sideways T_G by hand: δ = C_G − S_G counts axes moved towards (+1) / away (−1)."""
    c, g = (2, 2, 2), (5, 5, 5)  # goal along (+,+,+)
    assert tg(c, g, (1, 1, 0)) == pytest.approx((1 + SQ3 / 2) / 2, abs=1e-6)  # δ = 2
    assert tg(c, g, (1, 0, 0)) == pytest.approx(0.75, abs=1e-6)  # δ = 1
    assert tg(c, g, (1, 1, -1)) == pytest.approx(0.75, abs=1e-6)  # δ = 1
    assert tg(c, g, (1, -1, 0)) == pytest.approx(0.5, abs=1e-6)  # δ = 0
    assert tg(c, g, (0, -1, 0)) == pytest.approx(0.25, abs=1e-6)  # δ = −1
    c, g = (0, 2, 2), (4, 2, 2)  # goal straight along +x, in the current y and z planes
    assert tg(c, g, (1, 0, 0)) == pytest.approx(0.75, abs=1e-6)  # δ = 1: the best move
    assert tg(c, g, (1, 1, 0)) == pytest.approx(0.5, abs=1e-6)  # +1 − 1 = 0
    assert tg(c, g, (0, 1, 0)) == pytest.approx(0.25, abs=1e-6)  # leaves the y plane: −1
    assert tg(c, g, (1, 1, 1)) == pytest.approx(0.25, abs=1e-6)  # +1 − 1 − 1
    assert tg(c, g, (0, 1, 1)) == pytest.approx((1 - SQ3 / 2) / 2, abs=1e-6)  # −2
    assert tg(c, g, (-1, 1, 1)) == pytest.approx(0.0, abs=1e-6)  # −3


@HS
@given(
    cell=st.tuples(*[st.integers(-20, 20)] * 3),
    goal=st.tuples(*[st.integers(-20, 20)] * 3),
)
def test_tg_delta_equals_manhattan_difference(cell, goal):
    """TG_DELTA[sign_pattern(c, g), m] = |g − c|₁ − |g − c − d_m|₁ for every move m."""
    c, g = np.array(cell), np.array(goal)
    pat = int(sign_pattern(jnp.asarray(c, jnp.int32), jnp.asarray(g, jnp.int32)))
    cg = np.abs(g - c).sum()
    want = [cg - np.abs(g - (c + d)).sum() for d in MOVES]
    np.testing.assert_array_equal(TG_DELTA[pat], want)


# --------------------------------------------------------------------------- 2. candidate masks


def test_candidates_in_the_open_are_all_26_moves():
    """An ant in the middle of an empty map, with no previous move, may take all 26 moves."""
    assert mask_of(empty_world(), make_ant((2, 2, 2))) == ALL


def test_candidates_in_a_box_corner_and_on_an_edge_stay_inside():
    """In a corner only the 7 inward moves remain; on an edge the 11 with dx, dy ≥ 0."""
    w = empty_world(goal=(3, 3, 3))
    assert mask_of(w, make_ant((0, 0, 0))) == offsets(lambda d: (d >= 0).all())
    assert len(offsets(lambda d: (d >= 0).all())) == 7
    assert mask_of(w, make_ant((5, 5, 5))) == offsets(lambda d: (d <= 0).all())
    edge = mask_of(w, make_ant((0, 0, 3)))
    assert edge == offsets(lambda d: d[0] >= 0 and d[1] >= 0) and len(edge) == 11


@pytest.mark.parametrize("rule", CORNER_RULES)
def test_candidates_next_to_a_wall_face(rule):
    """A blocked face neighbour (+x) forbids every dx=+1 move under strict/sides, one under none."""
    occ = np.zeros(SHAPE, bool)
    occ[3, 2, 2] = True
    got = mask_of(empty_world(rule=rule, occ=occ), make_ant((2, 2, 2)))
    if rule == "none":
        assert got == ALL - {(1, 0, 0)}
    else:
        assert got == offsets(lambda d: d[0] != 1)


@pytest.mark.parametrize(
    "rule, forbidden",
    [
        ("strict", {(1, 1, 0), (1, 1, 1), (1, 1, -1)}),
        ("sides", {(1, 1, 0)}),
        ("none", {(1, 1, 0)}),
    ],
)
def test_candidates_corner_cut_by_a_blocked_edge_neighbour(rule, forbidden):
    """A blocked edge neighbour (1,1,0): strict also forbids the body diagonals (1,1,±1) past it."""
    occ = np.zeros(SHAPE, bool)
    occ[3, 3, 2] = True
    got = mask_of(empty_world(rule=rule, occ=occ), make_ant((2, 2, 2)))
    assert got == ALL - forbidden


def test_candidates_strict_corner_cut_by_a_blocked_body_corner_neighbour():
    """Under strict a 3D diagonal needs its whole 2×2×2 box: a blocked (0,1,1) forbids (±1,1,1)…

    …only where it lies in the box: (0,1,1) ∈ box of (1,1,1) and of (−1,1,1), and of (0,1,1).
    """
    occ = np.zeros(SHAPE, bool)
    occ[2, 3, 3] = True
    got = mask_of(empty_world(occ=occ), make_ant((2, 2, 2)))
    assert got == ALL - {(0, 1, 1), (1, 1, 1), (-1, 1, 1)}


def test_candidates_exclude_visited_cells():
    """Cells entered earlier in the walk (on the path or dead) are never candidates."""
    vis = [(3, 3, 3), (1, 2, 2), (2, 2, 1)]
    got = mask_of(empty_world(), make_ant((2, 2, 2), visited=vis))
    assert got == ALL - {(1, 1, 1), (-1, 0, 0), (0, 0, -1)}


def test_candidates_turn_limit_45_after_axis_and_face_diagonal_moves():
    """max_turn 45° after (1,0,0): (1,0,0) and its four 45° neighbours; after (1,1,0): five more."""
    w = empty_world()
    got = mask_of(w, make_ant((2, 2, 2), prev=mi((1, 0, 0))), max_turn_deg=45.0)
    assert got == {(1, 0, 0), (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1)}
    got = mask_of(w, make_ant((2, 2, 2), prev=mi((1, 1, 0))), max_turn_deg=45.0)
    # (1,1,±1) are 35.26° off, (1,0,0)/(0,1,0) 45°, (1,0,±1)/(0,1,±1) 60°
    assert got == {(1, 1, 0), (1, 0, 0), (0, 1, 0), (1, 1, 1), (1, 1, -1)}


def test_candidates_turn_limit_90_135_180():
    """90°: every move with a non-negative dot product; 135° and 180° cut only the reversals."""
    w = empty_world()
    ant = make_ant((2, 2, 2), prev=mi((1, 0, 0)))
    assert mask_of(w, ant, max_turn_deg=90.0) == offsets(lambda d: d[0] >= 0)
    assert mask_of(w, ant, max_turn_deg=135.0) == ALL - {(-1, 0, 0)}
    assert mask_of(w, ant, max_turn_deg=180.0) == ALL
    ant = make_ant((2, 2, 2), prev=mi((1, 1, 0)))
    # (−1,−1,0) reverses (180°), (−1,−1,±1) are 144.7° off, (−1,0,0) exactly 135°
    assert mask_of(w, ant, max_turn_deg=135.0) == ALL - {(-1, -1, 0), (-1, -1, 1), (-1, -1, -1)}


def test_candidates_turn_limit_ignores_the_start_cell():
    """At the start (no previous move) the turn limit cuts nothing, even at 0°."""
    assert mask_of(empty_world(), make_ant((2, 2, 2)), max_turn_deg=0.0) == ALL


def test_candidates_pitch_limit():
    """Pitch 0° keeps the 8 level moves; 40° drops the 45° and vertical ones; 45° only vertical."""
    w = empty_world()
    ant = make_ant((2, 2, 2))
    assert mask_of(w, ant, max_pitch_deg=0.0) == offsets(lambda d: d[2] == 0)
    # body diagonals pitch atan(1/√2) = 35.26°
    assert mask_of(w, ant, max_pitch_deg=40.0) == offsets(
        lambda d: d[2] == 0 or (d[0] != 0 and d[1] != 0)
    )
    assert mask_of(w, ant, max_pitch_deg=45.0) == ALL - {(0, 0, 1), (0, 0, -1)}
    assert mask_of(w, ant, max_pitch_deg=90.0) == ALL


def test_candidates_length_limit_keeps_only_moves_that_can_still_make_it():
    """L_max: a move is kept iff dist + step + octile(candidate, goal) ≤ L_max."""
    w = empty_world(goal=(4, 2, 2))
    ant = make_ant((1, 2, 2))  # octile to the goal is 3
    assert mask_of(w, ant, l_max=3.0) == {(1, 0, 0)}
    # one sideways face diagonal costs √2 + (2 + (√2 − 1)) = 1 + 2√2 ≈ 3.83
    five = {(1, 0, 0), (1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1)}
    assert mask_of(w, ant, l_max=3.83) == five
    assert mask_of(w, ant, l_max=1 + 2 * SQ2 - 0.01) == {(1, 0, 0)}
    # the length already flown counts: one axis move so far, L_max 4 is like L_max 3 from zero
    ant1 = make_ant((1, 2, 2), prev=mi((1, 0, 0)), counts=(1, 0, 0))
    assert mask_of(w, ant1, l_max=4.0) == {(1, 0, 0)}
    assert mask_of(w, ant1, l_max=2.5) == set()
    assert mask_of(w, ant, l_max=math.inf) == ALL


@st.composite
def ant_problem(draw):
    """A random 6³ map, a free cell and goal, a random visited set, previous move and limits."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = rng.random(SHAPE) < draw(st.sampled_from([0.0, 0.15, 0.35]))
    free = np.argwhere(~occ)
    if len(free) < 2:
        occ[:] = False
        free = np.argwhere(~occ)
    i, j = rng.choice(len(free), 2, replace=False)
    cell, goal = tuple(int(v) for v in free[i]), tuple(int(v) for v in free[j])
    vis = {tuple(int(v) for v in c) for c in free[rng.random(len(free)) < 0.2]}
    vis -= {goal, cell}
    prev = draw(st.one_of(st.none(), st.integers(0, 25)))
    counts = tuple(draw(st.integers(0, 3)) for _ in range(3))
    lim = {
        "max_turn_deg": float(draw(st.integers(0, 180))),
        "max_pitch_deg": float(draw(st.integers(0, 90))),
        "l_max": draw(st.one_of(st.just(math.inf), st.integers(1, 40).map(lambda k: k / 2))),
    }
    rule = draw(st.sampled_from(CORNER_RULES))
    return occ, rule, cell, goal, vis, prev, counts, lim


@HS
@given(ant_problem())
def test_candidate_mask_matches_numpy_reference(problem):
    """candidate_mask = legal (corner rule) ∧ not visited ∧ turn ∧ pitch ∧ L_max, from scratch."""
    occ, rule, cell, goal, vis, prev, counts, lim = problem
    w = make_world(occ, cell, goal, rule)
    ant = make_ant(cell, prev=prev, counts=counts, visited=vis)
    got = np.asarray(_mask(jnp.asarray(w.legal), jnp.asarray(w.goal), make_params(**lim), ant))
    want = ref_candidates(
        occ,
        rule,
        cell,
        goal,
        vis,
        prev,
        counts,
        lim["max_turn_deg"],
        lim["max_pitch_deg"],
        lim["l_max"],
    )
    np.testing.assert_array_equal(got, want)


# --------------------------------------------------------------------------- 3. Eq. (6) with (8)–(9)


def ref_probabilities(mask, tau, cell, goal, alpha, beta, mu1, mu2):
    """Eq. (6): p_j ∝ τ_j^α·η_j^β over the candidates, η_j = μ1/d_ij + μ2·T_G (float64)."""
    cell, goal = np.asarray(cell), np.asarray(goal)
    logits = np.full(26, -np.inf)
    for m, d in enumerate(MOVES):
        if not mask[m]:
            continue
        t = cell + d
        cg, sg = np.abs(goal - cell).sum(), np.abs(goal - t).sum()
        tgv = (math.sin((cg - sg) * math.pi / 6) + 1) / 2
        eta = max(mu1 / np.linalg.norm(d) + mu2 * tgv, 1e-12)
        logits[m] = alpha * math.log(tau[flat(t)]) + beta * math.log(eta)
    if not mask.any():
        return np.zeros(26)
    w = np.exp(logits - logits.max())
    return w / w.sum()


@HS
@given(
    ant_problem(),
    st.floats(0.0, 3.0),
    st.floats(0.0, 9.0),
    st.floats(0.01, 1.0),
    st.floats(0.0, 1.0),
    st.integers(0, 2**32 - 1),
)
def test_move_probabilities_match_eq6_reference(problem, alpha, beta, mu1, mu2, seed):
    """move_probabilities = τ^α·η^β normalised over the candidates (NumPy reference, rtol 1e-5)."""
    occ, rule, cell, goal, vis, prev, counts, lim = problem
    w = make_world(occ, cell, goal, rule)
    tau = np.random.default_rng(seed).uniform(0.05, 5.0, N_CELLS).astype(np.float32)
    p = make_params(alpha=alpha, beta=beta, mu1=mu1, mu2=mu2, **lim)
    ant = make_ant(cell, prev=prev, counts=counts, visited=vis)
    got = np.asarray(_probs(jnp.asarray(w.legal), jnp.asarray(w.goal), p, ant, jnp.asarray(tau)))
    mask = ref_candidates(
        occ,
        rule,
        cell,
        goal,
        vis,
        prev,
        counts,
        lim["max_turn_deg"],
        lim["max_pitch_deg"],
        lim["l_max"],
    )
    want = ref_probabilities(mask, tau.astype(np.float64), cell, goal, alpha, beta, mu1, mu2)
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-7)
    assert np.all(got[~mask] == 0.0)
    assert got.sum() == pytest.approx(1.0 if mask.any() else 0.0, abs=1e-5)


def test_move_probabilities_eta_floor_keeps_zero_heuristic_candidates():
    """With μ1 = μ2 = 0 every η is floored to the same tiny value: p ∝ τ^α, nothing is lost."""
    w = empty_world()
    tau = np.ones(N_CELLS, np.float32)
    tau[flat((3, 3, 3))] = 3.0
    p = make_params(alpha=1.0, beta=9.0, mu1=0.0, mu2=0.0)
    got = np.asarray(
        _probs(jnp.asarray(w.legal), jnp.asarray(w.goal), p, make_ant((2, 2, 2)), jnp.asarray(tau))
    )
    want = np.ones(26)
    want[mi((1, 1, 1))] = 3.0
    np.testing.assert_allclose(got, want / want.sum(), rtol=1e-5)


# --------------------------------------------------------------------------- one walk step


def test_walk_step_roulette_picks_the_move_whose_interval_holds_u():
    """walk_step with draw u moves to the j with P_{j−1} ≤ u < P_j (cumulative Eq. 6), pushing it."""
    occ = np.zeros(SHAPE, bool)
    occ[3, 2, 2] = True
    w = empty_world(goal=(1, 3, 3), occ=occ)
    tau = jnp.asarray(np.random.default_rng(1).uniform(0.5, 2.0, N_CELLS).astype(np.float32))
    p = make_params(alpha=1.0, beta=2.0, max_turn_deg=180.0)
    ant = make_ant((2, 2, 2), prev=mi((1, 0, 0)), counts=(1, 0, 0))
    legal, goal = jnp.asarray(w.legal), jnp.asarray(w.goal)
    probs = np.asarray(_probs(legal, goal, p, ant, tau), np.float64)
    cum = np.cumsum(probs)
    for j in np.flatnonzero(probs > 1e-4):
        u = cum[j] - probs[j] / 2
        a = _step(legal, goal, p, ant, tau, jnp.float32(u))
        t = np.array([2, 2, 2]) + MOVES[j]
        assert int(a.pos) == flat(t) and tuple(np.asarray(a.xyz)) == tuple(t)
        assert int(a.depth) == 2 and int(a.stack[2]) == flat(t) and int(a.moves[2]) == j
        assert int(a.steps) == 2
        typ = int(np.abs(MOVES[j]).sum()) - 1
        want_counts = np.array([1, 0, 0])
        want_counts[typ] += 1
        np.testing.assert_array_equal(np.asarray(a.counts), want_counts)
        f = flat(t)
        assert (int(np.asarray(a.visited)[f >> 5]) >> (f & 31)) & 1 == 1
        assert int(a.status) == (REACHED if tuple(t) == (1, 3, 3) else WALKING)


@pytest.mark.parametrize(
    "u, want",
    [
        (0.0, 2),  # the first positive weight (zero weights before it are skipped)
        (0.2499999, 2),  # just below the end of move 2's interval [0, 1/4)
        (0.25, 7),  # its end: the next positive weight (zero weights between are skipped)
        (0.6, 7),
        (0.75, 20),  # the last interval [3/4, 1)
        (float(np.nextafter(np.float32(1.0), np.float32(0.0))), 20),  # the largest u < 1
    ],
)
def test_roulette_by_hand(u, want):
    """Weights 1, 2, 1 on moves 2, 7, 20 (cumulative 1/4, 3/4, 1): the move whose interval of
    the wheel holds u, never a zero weight; with no candidate the (unused) move is 25."""
    w = np.zeros(26, np.float32)
    w[[2, 7, 20]] = [1.0, 2.0, 1.0]
    roulette = jax.jit(WC.roulette)
    mask = jnp.asarray(w > 0)
    assert int(roulette(jnp.asarray(w), mask, jnp.float32(u))) == want
    zero = jnp.zeros(26, jnp.float32)
    assert int(roulette(zero, jnp.zeros(26, bool), jnp.float32(u))) == 25


@pytest.mark.parametrize("only", [0, 13, 25])
def test_roulette_with_one_candidate_draws_it(only):
    """One candidate (move 0, the first; 13; 25, the last) is drawn for every u."""
    w = np.zeros(26, np.float32)
    w[only] = 1.0
    roulette = jax.jit(WC.roulette)
    for u in (0.0, 0.5, float(np.nextafter(np.float32(1.0), np.float32(0.0)))):
        assert int(roulette(jnp.asarray(w), jnp.asarray(w > 0), jnp.float32(u))) == only


_FOUND_W = np.zeros(26, np.float32)
_FOUND_W[[0, 3]] = [0.25000015, 1.0]


@settings(max_examples=60, deadline=None)
@example(w=_FOUND_W, best=1, u=float(np.nextafter(np.float32(1.0), np.float32(0.0))))
@given(
    w=hnp.arrays(np.float32, 26, elements=st.floats(0.0, 1.0, width=32)),
    best=st.integers(0, 25),
    u=st.sampled_from([0.0, 0.5, float(np.nextafter(np.float32(1.0), np.float32(0.0)))]),
)
def test_roulette_never_draws_a_zero_weight(w, best, u):
    """Any weights with a best of 1 (as move_weights gives) and any u in [0, 1), the largest
    float32 below 1 included: the move drawn has a positive weight (found by this test: the
    matmul's cumulative sums may step down past the last candidate, and a draw near 1 then
    counted into the zero weights behind it)."""
    w = w.copy()
    w[best] = 1.0
    move = int(jax.jit(WC.roulette)(jnp.asarray(w), jnp.asarray(w > 0), jnp.float32(u)))
    assert w[move] > 0


def test_walk_step_without_candidates_backtracks_and_keeps_the_dead_mark():
    """No candidate at depth 1: pop back to the previous cell, the dead cell stays blocked."""
    # (2,2,2) entered from (1,2,2) by +x, with every neighbour but (1,2,2) blocked
    occ = np.zeros(SHAPE, bool)
    occ[1:4, 1:4, 1:4] = True
    occ[2, 2, 2] = False
    occ[1, 2, 2] = False
    w = empty_world(occ=occ)
    legal, goal = jnp.asarray(w.legal), jnp.asarray(w.goal)
    tau = jnp.ones(N_CELLS, jnp.float32)
    p = make_params()
    ant = make_ant((2, 2, 2), prev=mi((1, 0, 0)), counts=(1, 0, 0), visited=[(1, 2, 2)])
    a = _step(legal, goal, p, ant, tau, jnp.float32(0.5))
    assert int(a.status) == WALKING and int(a.depth) == 0
    assert int(a.pos) == flat((1, 2, 2)) and tuple(np.asarray(a.xyz)) == (1, 2, 2)
    np.testing.assert_array_equal(np.asarray(a.counts), [0, 0, 0])
    assert int(a.steps) == 2
    f = flat((2, 2, 2))
    assert (int(np.asarray(a.visited)[f >> 5]) >> (f & 31)) & 1 == 1  # dead, still blocked
    assert (1, 0, 0) not in mask_of(w, a)  # (1,2,2) → (2,2,2) is no longer a candidate
    # with deadlock="fail" the same ant fails where it stands
    b = _step(legal, goal, p, ant, tau, jnp.float32(0.5), deadlock="fail")
    assert int(b.status) == FAILED and int(b.depth) == 1


def test_walk_step_stuck_at_the_start_fails():
    """An ant with no candidate at the start cannot backtrack: it fails."""
    occ = np.zeros(SHAPE, bool)
    occ[1:4, 1:4, 1:4] = True
    occ[2, 2, 2] = False
    w = make_world(occ, (2, 2, 2), (5, 5, 5))
    a = _step(
        jnp.asarray(w.legal),
        jnp.asarray(w.goal),
        make_params(),
        make_ant((2, 2, 2)),
        jnp.ones(N_CELLS, jnp.float32),
        jnp.float32(0.3),
    )
    assert int(a.status) == FAILED and int(a.depth) == 0


def test_walk_step_budget_exhausted_fails_and_finished_ants_stay_put():
    """An ant on its last budgeted step that does not reach the goal fails; a finished ant is frozen."""
    w = empty_world()
    legal, goal = jnp.asarray(w.legal), jnp.asarray(w.goal)
    tau = jnp.ones(N_CELLS, jnp.float32)
    p = make_params()
    ant = make_ant((2, 2, 2))._replace(steps=jnp.int32(N_STEPS - 1))
    a = _step(legal, goal, p, ant, tau, jnp.float32(0.5))
    assert int(a.status) == EXHAUSTED and int(a.steps) == N_STEPS
    b = _step(legal, goal, p, a, tau, jnp.float32(0.5))
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


# --------------------------------------------------------------------------- 4. pheromone updates

N_PH = 10
TAU0, RHO, Q = 1.0, 0.2, 10.0
# two hand-made successful paths and a failed ant, padded to S+1 = 6 with junk after depth
CELLS = jnp.asarray(
    [
        [0, 1, 2, 5, 7, 7],  # ant 0: 0-1-2-5, f = 4 (the best); 7 is junk past depth
        [0, 3, 5, 9, 8, 8],  # ant 1: 0-3-5-9, f = 5; 8 is junk
        [0, 4, 6, 6, 6, 6],  # ant 2: failed
    ],
    jnp.int32,
)
DEPTH = jnp.asarray([3, 3, 2], jnp.int32)
F = jnp.asarray([4.0, 5.0, jnp.inf], jnp.float32)
OK = jnp.asarray([True, True, False])


def tgaco_update(early, f_best, best_row):
    """One node update as the colony composes it: evaporate, then ants + best-so-far deposit."""
    tau = ph.evaporate(ph.NODE.init(N_PH, jnp.float32(TAU0)), jnp.float32(RHO))
    amt, best = ph.tgaco_amounts(jnp.asarray(early), jnp.float32(Q), F, OK, jnp.float32(f_best))
    cells = jnp.concatenate([CELLS, CELLS[best_row][None]], 0)
    depth = jnp.concatenate([DEPTH, DEPTH[best_row][None]], 0)
    return np.asarray(ph.node_deposit(tau, cells, None, depth, jnp.concatenate([amt, best[None]])))


def test_evaporation_is_one_minus_rho():
    """evaporate: τ ← (1 − ρ)·τ exactly, on every cell (node) and every edge."""
    tau = jnp.asarray(np.random.default_rng(0).uniform(0, 3, (N_PH, 26)).astype(np.float32))
    np.testing.assert_allclose(
        np.asarray(ph.evaporate(tau, jnp.float32(0.3))), 0.7 * np.asarray(tau), rtol=1e-6
    )
    np.testing.assert_array_equal(np.asarray(ph.EDGE.init(4, 2.5)), np.full((4, 26), 2.5))


def test_early_phase_only_best_so_far_deposits_q_over_f_best():
    """Early (Eq. 11): τ' = (1−ρ)τ + Q/f_best on the best-so-far path's cells only."""
    got = tgaco_update(True, 4.0, 0)
    want = np.full(N_PH, (1 - RHO) * TAU0)
    want[[0, 1, 2, 5]] += Q / 4.0
    np.testing.assert_allclose(got, want, rtol=1e-6)


def test_early_phase_without_any_success_only_evaporates():
    """Early with no best path yet (f_best = inf): nothing deposits, τ' = (1−ρ)τ."""
    got = tgaco_update(True, math.inf, 0)
    np.testing.assert_allclose(got, np.full(N_PH, (1 - RHO) * TAU0), rtol=1e-6)


def test_late_phase_every_successful_ant_deposits_q_over_f_k():
    """Late (Eq. 11): every successful ant k adds Q/f_k to each of its cells; failed ants add 0."""
    got = tgaco_update(False, 4.0, 0)
    want = np.full(N_PH, (1 - RHO) * TAU0)
    want[[0, 1, 2, 5]] += Q / 4.0
    want[[0, 3, 5, 9]] += Q / 5.0
    np.testing.assert_allclose(got, want, rtol=1e-6)
    # cells 4 and 6 (failed ant) and 7, 8 (junk past depth) only evaporated
    assert np.all(got[[4, 6, 7, 8]] == np.float32((1 - RHO) * TAU0))


def test_tgaco_amounts_by_phase():
    """tgaco_amounts: early (0 for ants, Q/f_best), late (Q/f_k for successes, 0 for best)."""
    amt, best = ph.tgaco_amounts(jnp.asarray(True), jnp.float32(Q), F, OK, jnp.float32(4.0))
    np.testing.assert_allclose(np.asarray(amt), [0, 0, 0])
    assert float(best) == pytest.approx(Q / 4.0)
    amt, best = ph.tgaco_amounts(jnp.asarray(False), jnp.float32(Q), F, OK, jnp.float32(4.0))
    np.testing.assert_allclose(np.asarray(amt), [Q / 4.0, Q / 5.0, 0.0], rtol=1e-6)
    assert float(best) == 0.0
    assert np.all(np.isfinite(np.asarray(amt)))


def test_edge_deposit_puts_q_over_l_on_cell_move_pairs():
    """edge_deposit adds amount_k to (cells[d], moves[d+1]) for d < depth, nowhere else."""
    m1, m2, m3 = mi((1, 0, 0)), mi((0, 1, 1)), mi((-1, 1, 0))
    cells = jnp.asarray([[0, 1, 2, 9], [0, 4, 4, 4]], jnp.int32)
    moves = jnp.asarray([[NO_MOVE, m1, m2, m3], [NO_MOVE, m3, m1, m1]], jnp.int32)
    depth = jnp.asarray([2, 1], jnp.int32)
    amount = jnp.asarray([Q / 2.5, Q / 4.0], jnp.float32)
    got = np.asarray(
        ph.edge_deposit(jnp.ones((N_PH, 26), jnp.float32), cells, moves, depth, amount)
    )
    want = np.ones((N_PH, 26))
    want[0, m1] += Q / 2.5
    want[1, m2] += Q / 2.5
    want[0, m3] += Q / 4.0
    np.testing.assert_allclose(got, want, rtol=1e-6)
    # a zero amount (failed ant) deposits nothing
    got0 = ph.edge_deposit(jnp.ones((N_PH, 26)), cells, moves, depth, jnp.zeros(2, jnp.float32))
    np.testing.assert_array_equal(np.asarray(got0), np.ones((N_PH, 26)))


def test_clip_tau_bounds():
    """clip_tau keeps τ in [τ_min, τ_max]; 0 and inf leave it unbounded."""
    tau = jnp.asarray([0.0, 0.5, 2.0, 100.0], jnp.float32)
    np.testing.assert_array_equal(np.asarray(ph.clip_tau(tau, 0.0, jnp.inf)), np.asarray(tau))
    np.testing.assert_allclose(
        np.asarray(ph.clip_tau(tau, 0.1, 10.0)), [0.1, 0.5, 2.0, 10.0], rtol=1e-6
    )


# --------------------------------------------------------------------------- 5. backtracking

# A 7×4×1 map (z is one layer). Start (1,1); the goal (6,3) lies up and right. The +x
# corridor y=1 is a closed pocket (x=6 blocked), so a greedy ant (β = 50) runs into it to
# (5,1), backs out to (1,1), then goes −x, up the x=0 shaft and along y=3 to the goal.
POCKET = np.ones((7, 4, 1), bool)
POCKET[0:6, 1, 0] = False  # the pocket row y=1, x=0..5
POCKET[0, 2, 0] = False  # the shaft
POCKET[:, 3, 0] = False  # the row to the goal
P_START, P_GOAL = (1, 1, 0), (6, 3, 0)
P_PATH = [(1, 1, 0), (0, 1, 0), (0, 2, 0), (0, 3, 0)] + [(x, 3, 0) for x in range(1, 7)]
P_STEPS = 4 * sum(POCKET.shape)


@partial(jax.jit, static_argnames=("deadlock",))
def _pocket_walk(key, legal, params, deadlock):
    tab = make_tables(legal, jnp.asarray(P_GOAL, jnp.int32), params[0])
    ch = make_choice(params[1], plugins())
    ant0 = init_ant(jnp.asarray(P_START, jnp.int32), POCKET.shape, P_STEPS)
    ants = jax.tree.map(lambda x: jnp.broadcast_to(x, (8,) + x.shape), ant0)
    tau = ph.init_state(jnp.ones((POCKET.size,), jnp.float32))
    return walk_colony(key, ants, tab, ch, tau, plugins(deadlock), P_STEPS, 8)


def test_backtracking_ant_leaves_the_dead_end_pocket_and_reaches_the_goal():
    """A greedy ant enters the closed pocket, backtracks out (4 backs) and still reaches the goal."""
    w = make_world(POCKET, P_START, P_GOAL)
    ants = _pocket_walk(
        jax.random.key(3), jnp.asarray(w.legal), make_params(beta=50.0), "backtrack"
    )
    want = [flat(c, POCKET.shape) for c in P_PATH]
    for a in range(8):
        assert int(ants.status[a]) == REACHED
        d = int(ants.depth[a])
        assert d == len(P_PATH) - 1
        assert list(np.asarray(ants.stack[a, : d + 1])) == want
        # 4 moves into the pocket, 4 back out, 9 moves to the goal
        assert int(ants.steps[a]) == 4 + 4 + 9 > d
        cells = np.stack(np.unravel_index(np.asarray(ants.stack[a, : d + 1]), POCKET.shape), -1)
        assert check_path(cells, POCKET, P_START, P_GOAL, max_turn_deg=90.0) is None


def test_without_backtracking_the_same_ant_fails_in_the_pocket():
    """deadlock="fail": the greedy ant that enters the pocket is stuck at its end and fails."""
    w = make_world(POCKET, P_START, P_GOAL)
    ants = _pocket_walk(jax.random.key(3), jnp.asarray(w.legal), make_params(beta=50.0), "fail")
    assert np.all(np.asarray(ants.status) == FAILED)
    assert np.all(np.asarray(ants.depth) == 4)  # stuck at (5,1)
    assert np.all(np.asarray(ants.pos) == flat((5, 1, 0), POCKET.shape))


# --------------------------------------------------------------------------- 6. lazy evaporation


def _lazy_step(update, state, idx, amt, rho, tau_min, tau_max):
    """One lazy_update with float32 inputs; the new state and its true τ (float64)."""
    f32 = jnp.float32
    state = update(
        state,
        jnp.asarray(idx, jnp.int32),
        jnp.asarray(amt, f32),
        f32(rho),
        f32(tau_min),
        f32(tau_max),
    )
    return state, np.asarray(ph.true_tau(state, f32(rho), f32(tau_min)), np.float64)


def _eager_reference(tau0, deposits, rho, tau_min, tau_max):
    """Eqs. (10)–(11) eagerly in float64: evaporate every cell, add the deposits, clip."""
    tau = np.full(N_PH, tau0, np.float64)
    out = []
    for idx, amt in deposits:
        tau = tau * (1.0 - rho)
        np.add.at(tau, idx[idx >= 0], amt[idx >= 0])
        tau = np.clip(tau, tau_min, tau_max)
        out.append(tau.copy())
    return out


@pytest.mark.parametrize(
    "rho, tau_min, tau_max",
    [
        (0.2, 0.0, math.inf),
        (0.2, 0.05, 3.0),
        (0.9, 0.01, 50.0),
        (1.0, 0.0, math.inf),
        (0.0, 0.2, 2.0),
    ],
)
def test_lazy_evaporation_equals_the_eager_update(rho, tau_min, tau_max):
    """lazy_update (a clock and a last-update iteration per cell, only deposited cells touched,
    bounds on read and on deposit) gives the eager τ of Eqs. (10)–(11) to float32 rounding
    over 40 iterations, for ρ = 0, 0.2, 0.9 (τ decays below float32) and 1."""
    rng = np.random.default_rng(int(rho * 10))
    deposits = []
    for _ in range(40):
        idx = rng.integers(-1, N_PH, 12)  # -1: no deposit (a failed ant's slot)
        deposits.append((idx, rng.uniform(0.0, 2.0, 12)))
    want = _eager_reference(1.0, deposits, rho, tau_min, tau_max)
    upd = jax.jit(ph.lazy_update)
    state = ph.init_state(ph.NODE.init(N_PH, jnp.float32(1.0)))
    for (idx, amt), w in zip(deposits, want, strict=True):
        state, got = _lazy_step(upd, state, idx, amt, rho, tau_min, tau_max)
        np.testing.assert_allclose(got, w, rtol=2e-5, atol=1e-30)
    assert int(state.t) == 40


def test_reset_clears_exactly_the_bitset_words_a_walk_touched():
    """reset_ants after a walk gives ants equal to fresh ones (bitsets, positions, counts),
    clearing only the words of the cells entered, not the whole bitset."""
    w = make_world(POCKET, P_START, P_GOAL)
    ants = _pocket_walk(
        jax.random.key(3), jnp.asarray(w.legal), make_params(beta=50.0), "backtrack"
    )
    assert int(np.asarray(ants.visited).sum()) > 0 and int(ants.n_entered[0]) == 4 + 9
    fresh = init_ant(jnp.asarray(P_START, jnp.int32), POCKET.shape, P_STEPS)
    back = WA.reset_ants(ants, fresh)
    # a walk's running turn counts are those of its final path (forward moves add the turn
    # into the new cell, backtracks take the popped cell's away)
    np.testing.assert_array_equal(
        np.asarray(ants.turns), np.asarray(WP.path_turns(ants.moves, ants.depth))
    )
    assert int(np.asarray(ants.turns)[:, 1:].sum()) > 0  # the walk did turn
    names = ("pos", "xyz", "depth", "visited", "counts", "turns", "status", "steps", "n_entered")
    for name in names:
        got = np.asarray(getattr(back, name))
        np.testing.assert_array_equal(
            got, np.broadcast_to(np.asarray(getattr(fresh, name)), got.shape)
        )
    assert np.all(np.asarray(back.moves)[:, 0] == NO_MOVE)
    assert np.all(np.asarray(back.stack)[:, 0] == flat(P_START, POCKET.shape))


@pytest.mark.parametrize("layout", ["node", "edge"])
def test_deposit_paths_block_by_block_equals_one_update_of_all_entries(layout):
    """deposit_paths (stack columns a block at a time, up to the deepest paying path) gives the
    τ of one lazy_update of every path's entries, over iterations with repeated cells within
    and across paths, zero amounts and paths of every depth up to the budget."""
    lay = ph.PHEROMONES[layout]
    rng = np.random.default_rng(5)
    n_paths, width, rho, tmin, tmax = 5, 23, 0.25, 0.01, 6.0
    upd = jax.jit(ph.lazy_update)
    blk = jax.jit(partial(ph.deposit_paths, entries=lay.entries, block=4))
    a = b = ph.init_state(lay.init(N_PH, jnp.float32(1.0)))
    for it in range(12):
        cells = jnp.asarray(rng.integers(0, 12, (n_paths, width)), jnp.int32)  # many repeats
        moves = jnp.asarray(rng.integers(0, 26, (n_paths, width)), jnp.int32)
        depth = jnp.asarray(rng.integers(0, width, n_paths), jnp.int32)
        amt = jnp.asarray(rng.uniform(0.0, 2.0, n_paths) * (rng.random(n_paths) < 0.7), jnp.float32)
        cols = jnp.arange(width, dtype=jnp.int32)
        nxt = jnp.concatenate([moves[:, 1:], moves[:, -1:]], 1)
        idx, val = lay.entries(cells, nxt, cols, depth, amt)
        a = upd(a, idx, val, jnp.float32(rho), jnp.float32(tmin), jnp.float32(tmax))
        b = blk(
            b,
            cells=cells,
            moves=moves,
            depth=depth,
            amount=amt,
            rho=jnp.float32(rho),
            tau_min=jnp.float32(tmin),
            tau_max=jnp.float32(tmax),
        )
        assert int(a.t) == int(b.t) == it + 1
        np.testing.assert_array_equal(np.asarray(a.last), np.asarray(b.last))
        np.testing.assert_allclose(
            np.asarray(ph.true_tau(b, rho, tmin)), np.asarray(ph.true_tau(a, rho, tmin)), rtol=1e-6
        )


def test_lazy_edge_evaporation_equals_the_eager_update():
    """The edge layout (a row of 26 per cell, one clock per cell) agrees with an eager update."""
    rng = np.random.default_rng(3)
    rho, tmin, tmax = 0.3, 0.02, 4.0
    tau = np.full((N_PH, 26), 1.0)
    state = ph.init_state(ph.EDGE.init(N_PH, jnp.float32(1.0)))
    for _ in range(25):
        idx = rng.integers(-1, N_PH * 26, 9)
        amt = rng.uniform(0.0, 2.0, 9)
        tau = tau * (1 - rho)
        np.add.at(tau.reshape(-1), idx[idx >= 0], amt[idx >= 0])
        tau = np.clip(tau, tmin, tmax)
        state, got = _lazy_step(ph.lazy_update, state, idx, amt, rho, tmin, tmax)
        np.testing.assert_allclose(got, tau, rtol=2e-5)


def test_batch_loop_bounds_reduce_over_the_batch_and_stay_unbatched():
    """any_in_batch / max_in_batch: plain any / max alone; under vmap one value for the whole
    batch (so a while loop bounded by it selects nothing per run)."""
    from tgaco_jax.engine.loops import any_in_batch, max_in_batch

    x = jnp.array([[0, 3, 1], [7, 2, 0]], jnp.int32)
    assert int(max_in_batch(x[0])) == 3 and bool(any_in_batch(x[1] > 6))
    # vmap's output is the one batch-wide value given to every run
    np.testing.assert_array_equal(jax.vmap(max_in_batch)(x), [7, 7])
    np.testing.assert_array_equal(jax.vmap(any_in_batch)(x > 6), [True, True])
    np.testing.assert_array_equal(jax.vmap(any_in_batch)(x > 7), [False, False])
    # nested: vmap over runs of a vmap over ants
    np.testing.assert_array_equal(
        jax.vmap(jax.vmap(max_in_batch))(x[:, :, None]), np.full((2, 3), 7)
    )

    # a loop bounded by it runs as long as the longest run, with no per-run select
    def count_up(n):
        return jax.lax.while_loop(lambda i: i < max_in_batch(n), lambda i: i + 1, jnp.int32(0))

    jaxpr = str(jax.make_jaxpr(jax.vmap(count_up))(jnp.array([2, 5])))
    assert "select_n" not in jaxpr
    np.testing.assert_array_equal(jax.vmap(count_up)(jnp.array([2, 5])), [5, 5])


def test_slotted_rows_one_per_new_cell_in_order():
    """A slotted store hands each cell one row the first time it receives a deposit, in
    order, whatever the repeats; cells that have a row keep it; -1 entries get none."""
    st = ph.init_tau(ph.EDGE, 10, jnp.float32(1.0), capacity=6)
    st, rows = ph._assign_rows(st, jnp.array([7, 3, 7, -1, 3, 9], jnp.int32))
    # new cells in sorted order get rows 0, 1, 2
    np.testing.assert_array_equal(rows, [1, 0, 1, -1, 0, 2])
    st, rows = ph._assign_rows(st, jnp.array([9, 0, 0, 7], jnp.int32))
    np.testing.assert_array_equal(rows, [2, 3, 3, 1])
    assert int(st.count) == 4
    np.testing.assert_array_equal(st.slot, [3, -1, -1, 0, -1, -1, -1, 1, -1, 2])


def _same_colony_either_way(monkeypatch, algorithm, name, values, switched):
    """The small paper-20 colony (8 ants, 6 iterations, 60 steps) run with ``ph.<name>`` set to
    each of two values: the same run bit for bit. ``switched(world, dev, cfg, value)`` checks
    that the value switches what it should."""
    from tgaco_jax.api import prepare_world
    from tgaco_jax.engine import colony as C
    from tgaco_jax.params import resolve

    _, world = prepare_world("paper-20")
    cfg, p, prob = resolve(algorithm, None, {"n_iters": 6, "n_ants": 8, "max_steps": 60}, None)
    dev = C.device_world(world)
    outs = []
    for value in values:
        monkeypatch.setattr(ph, name, value)
        switched(world, dev, cfg, value)
        run = jax.jit(lambda k, d, pr, pa: C.run(k, d, pr, pa, cfg))  # a fresh trace each
        outs.append(jax.device_get(run(jax.random.key(1), dev, prob.device(), p)))
    a, b = outs
    assert np.isfinite(a.best_objective)
    for key, v in a.history.items():
        np.testing.assert_array_equal(v, b.history[key], err_msg=key)
    np.testing.assert_array_equal(a.best_cells, b.best_cells)


def test_slotted_edge_store_gives_the_dense_colony_bit_for_bit(monkeypatch):
    """ACO with the edge pheromone in a slotted store (rows only for cells that received a
    deposit) runs the same colony as with the dense [N, 26] store, bit for bit."""

    def switched(world, dev, cfg, share):
        cap = ph.store_capacity(ph.EDGE, world.occupancy.size, 6, 8, 60)
        assert (cap > 0) == (share > 0)

    _same_colony_either_way(monkeypatch, "aco", "SLOTTED_SHARE", (ph.SLOTTED_SHARE, 0.0), switched)


@pytest.mark.parametrize("algorithm", ["tgaco", "aco"])
def test_the_log_table_gives_the_colony_of_the_store_bit_for_bit(monkeypatch, algorithm):
    """Walks that read log τ from the table computed once an iteration (node store; the
    slotted edge store of ACO) run the same colony as walks that read the store, bit for bit."""
    from tgaco_jax.engine import colony as C

    def switched(world, dev, cfg, reads):
        assert C.uses_log_table(dev, cfg) == (reads > 0)

    _same_colony_either_way(monkeypatch, algorithm, "LOG_TABLE_READS", (10**6, 0), switched)


def _log_shapes(jaxpr) -> set:
    """The output shapes of every ``log`` in a jaxpr and the jaxprs inside it."""
    out = set()
    for eqn in jaxpr.eqns:
        if eqn.primitive.name == "log":
            out.add(tuple(eqn.outvars[0].aval.shape))
        for v in eqn.params.values():
            for sub in v if isinstance(v, list | tuple) else [v]:
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    out |= _log_shapes(inner)
    return out


def test_the_colony_reads_the_log_table_where_the_rule_says(monkeypatch):
    """paper-20 with 50 ants takes the table: an iteration logs the 9,408 stored τ of its size
    class once and the walk's step takes no log of τ ([50, 26]); with the table ruled out,
    the step does."""
    from tgaco_jax.api import prepare_world
    from tgaco_jax.engine import colony as C
    from tgaco_jax.params import resolve

    _, world = prepare_world("paper-20")
    cfg, p, prob = resolve("tgaco", None, {"n_iters": 2}, None)
    dev = C.device_world(world)
    state = C.init(jax.random.key(0), dev, prob.device(), p, cfg)
    shapes = []
    for reads in (1, 0):
        monkeypatch.setattr(ph, "LOG_TABLE_READS", reads)
        step = C.colony_step(dev, prob.device(), p, cfg)
        shapes.append(_log_shapes(jax.make_jaxpr(step)(state).jaxpr))
    on, off = shapes
    assert (9408,) in on and (50, 26) not in on
    assert (9408,) not in off and (50, 26) in off


def test_a_slotted_store_is_counted_by_its_rows_for_the_log_table(monkeypatch):
    """ACO on paper-20 with 8 ants, 6 iterations and 60 steps keeps 6·9·61 = 3,294 rows plus
    the spare τ0 row: 3,295·26 = 85,670 table entries (not the class's 9,408 cells'
    244,608). The bound is 8 ants·26·21 = 4,368 per unit of LOG_TABLE_READS (21: the side of
    the class's cube): 85,660 / 4,368 puts it 10 below the entries (no table; without the
    spare row it would be), 30 puts it between the rows' and the cells' count (a table;
    counting cells there would say no)."""
    from tgaco_jax.api import prepare_world
    from tgaco_jax.engine import colony as C
    from tgaco_jax.params import resolve

    _, world = prepare_world("paper-20")
    cfg, _, _ = resolve("aco", None, {"n_iters": 6, "n_ants": 8, "max_steps": 60}, None)
    dev = C.device_world(world)
    assert ph.store_capacity(ph.EDGE, 9408, 6, 8, 60) == 6 * 9 * 61
    monkeypatch.setattr(ph, "LOG_TABLE_READS", 85_660 / 4_368)
    assert not C.uses_log_table(dev, cfg)
    monkeypatch.setattr(ph, "LOG_TABLE_READS", 30)
    assert C.uses_log_table(dev, cfg)


def test_memory_estimate_of_aco_on_a_62m_map_uses_the_slotted_store():
    """On a 62 M-cell map the edge pheromone is slotted: its estimate is a fraction of the
    dense 26 values a cell (6.5 GB) and the run fits in 3 GB."""
    from tgaco_jax.memory import run_bytes
    from tgaco_jax.params import resolve

    shape = (389, 313, 511)
    cfg, _, _ = resolve("aco", None, None, None)
    n = int(np.prod(shape))
    cap = ph.store_capacity(ph.EDGE, n, cfg.n_iters, cfg.n_ants, cfg.steps_for(shape))
    assert cap == cfg.n_iters * (cfg.n_ants + 1) * (cfg.steps_for(shape) + 1)
    assert ph.tau_bytes(ph.EDGE, n, cap) < 0.3 * ph.tau_bytes(ph.EDGE, n, 0)
    assert run_bytes(shape, cfg) < ph.tau_bytes(ph.EDGE, n, 0)
