"""Tests of tgaco_jax.world: the MOVES table, turn angles, corner rules, legal masks, cells."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tgaco_jax.world import (
    CORNER_RULES,
    MOVE_LENGTHS,
    MOVE_PITCH_DEG,
    MOVES,
    N_MOVES,
    TURN_DEG,
    as_occupancy,
    check_cell,
    check_rule,
    corner_offsets,
    flat_index,
    legal_move_mask,
    make_world,
    parse_cell,
)

# --------------------------------------------------------------------------- a naive reference


def naive_required(d, rule: str) -> set[tuple[int, int, int]]:
    """The offsets that must be free for move ``d`` under ``rule``, from DESIGN §1 directly."""
    d = tuple(int(v) for v in d)
    if rule == "none":
        return {d}
    if rule == "sides":
        faces = {tuple(d[i] if j == i else 0 for j in range(3)) for i in range(3) if d[i]}
        return {d} | faces
    box = itertools.product(*[(0, v) if v else (0,) for v in d])
    return {e for e in box if e != (0, 0, 0)}


def naive_legal(occ: np.ndarray, cell, d, rule: str) -> bool:
    """Whether move ``d`` from ``cell`` is legal: the cell and every required cell free and inside."""
    shape = occ.shape

    def free(c) -> bool:
        return all(0 <= c[i] < shape[i] for i in range(3)) and not occ[tuple(c)]

    if not free(cell):
        return False
    return all(free(tuple(cell[i] + e[i] for i in range(3))) for e in naive_required(d, rule))


def move_index(d) -> int:
    return int(np.flatnonzero((MOVES == np.array(d)).all(axis=1))[0])


def is_legal(occ, cell, d, rule) -> bool:
    return bool((int(legal_move_mask(occ, rule)[tuple(cell)]) >> move_index(d)) & 1)


# --------------------------------------------------------------------------- MOVES


def test_moves_are_the_26_neighbours_in_lexicographic_order():
    """MOVES is every non-zero offset in {-1,0,1}³, in product order, as int32[26, 3]."""
    expected = [m for m in itertools.product((-1, 0, 1), repeat=3) if m != (0, 0, 0)]
    assert MOVES.shape == (26, 3) and N_MOVES == 26
    assert MOVES.dtype == np.int32
    assert [tuple(int(v) for v in m) for m in MOVES] == expected
    assert tuple(MOVES[0]) == (-1, -1, -1) and tuple(MOVES[25]) == (1, 1, 1)
    assert tuple(MOVES[12]) == (0, 0, -1) and tuple(MOVES[13]) == (0, 0, 1)


def test_move_k_and_25_minus_k_are_opposite():
    """The order is symmetric: MOVES[25 - k] == -MOVES[k]."""
    np.testing.assert_array_equal(MOVES[::-1], -MOVES)


def test_move_lengths_are_1_sqrt2_sqrt3():
    """6 face moves of length 1, 12 edge moves of √2, 8 corner moves of √3."""
    nonzero = np.count_nonzero(MOVES, axis=1)
    np.testing.assert_allclose(MOVE_LENGTHS, np.sqrt(nonzero), rtol=0, atol=1e-15)
    assert [int((nonzero == k).sum()) for k in (1, 2, 3)] == [6, 12, 8]


def test_move_pitch_is_the_geometric_angle():
    """Pitch: 0° for level moves, 90° straight up/down, 45° and atan(1/√2) for the diagonals."""
    pitch = dict(zip(map(tuple, MOVES.tolist()), MOVE_PITCH_DEG, strict=True))
    assert pitch[(1, 0, 0)] == 0.0 and pitch[(1, 1, 0)] == 0.0
    assert pitch[(0, 0, 1)] == 90.0 and pitch[(0, 0, -1)] == 90.0
    assert pitch[(1, 0, 1)] == pytest.approx(45.0, abs=1e-12)
    assert pitch[(1, 1, -1)] == pytest.approx(math.degrees(math.atan(1 / math.sqrt(2))), abs=1e-12)


# --------------------------------------------------------------------------- TURN_DEG


def test_turn_table_is_exact_for_equal_and_opposite_moves():
    """TURN_DEG is exactly 0 on the diagonal and exactly 180 for opposite moves (no acos noise)."""
    assert TURN_DEG.shape == (26, 26)
    assert np.all(np.diag(TURN_DEG) == 0.0)
    assert np.all(TURN_DEG[np.arange(26), 25 - np.arange(26)] == 180.0)


def test_turn_table_is_symmetric_and_positive_off_the_diagonal():
    """θ(a, b) = θ(b, a), and different moves always turn (θ > 0), so no phantom zero turns."""
    np.testing.assert_array_equal(TURN_DEG, TURN_DEG.T)
    off = ~np.eye(26, dtype=bool)
    assert TURN_DEG[off].min() > 1.0 and TURN_DEG.max() == 180.0


@pytest.mark.parametrize(
    ("a", "b", "deg"),
    [
        ((1, 0, 0), (0, 1, 0), 90.0),
        ((1, 0, 0), (1, 1, 0), 45.0),
        ((1, 1, 0), (0, 1, 1), 60.0),
        ((1, 1, 0), (-1, 1, 0), 90.0),
        ((1, 0, 0), (1, 1, 1), math.degrees(math.acos(1 / math.sqrt(3)))),
        ((1, 1, 1), (1, 1, -1), math.degrees(math.acos(1 / 3))),
        ((1, 0, 0), (-1, 1, 0), 135.0),
    ],
)
def test_turn_angle_values(a, b, deg):
    """Hand-checked angles between move vectors, in degrees."""
    assert TURN_DEG[move_index(a), move_index(b)] == pytest.approx(deg, abs=1e-9)


# --------------------------------------------------------------------------- corner rules


def box2(*blocked) -> np.ndarray:
    occ = np.zeros((2, 2, 2), dtype=bool)
    for c in blocked:
        occ[c] = True
    return occ


@pytest.mark.parametrize("rule", CORNER_RULES)
def test_every_move_into_an_empty_2x2x2_box_is_legal(rule):
    """All 7 moves from (0,0,0) into a free 2×2×2 map are legal; the 19 leaving the map are not."""
    mask = int(legal_move_mask(box2(), rule)[0, 0, 0])
    inside = [k for k, d in enumerate(MOVES) if (d >= 0).all()]
    assert [k for k in range(26) if mask >> k & 1] == inside


@pytest.mark.parametrize(
    ("blocked", "move", "expected"),
    [
        # a face neighbour blocked: strict and sides forbid the 3D diagonal, none allows it
        ((1, 0, 0), (1, 1, 1), {"strict": False, "sides": False, "none": True}),
        # an edge neighbour blocked: only strict forbids the 3D diagonal
        ((1, 1, 0), (1, 1, 1), {"strict": False, "sides": True, "none": True}),
        ((0, 1, 1), (1, 1, 1), {"strict": False, "sides": True, "none": True}),
        # 2D diagonal past a blocked side cell
        ((1, 0, 0), (1, 1, 0), {"strict": False, "sides": False, "none": True}),
        # a blocked cell outside the move's box does not matter
        ((1, 0, 0), (0, 1, 1), {"strict": True, "sides": True, "none": True}),
        ((0, 0, 1), (1, 1, 0), {"strict": True, "sides": True, "none": True}),
        # a blocked target is illegal under every rule
        ((1, 1, 1), (1, 1, 1), {"strict": False, "sides": False, "none": False}),
        ((0, 1, 0), (0, 1, 0), {"strict": False, "sides": False, "none": False}),
    ],
)
def test_corner_rules_on_hand_made_2x2x2_maps(blocked, move, expected):
    """The legality of one move from (0,0,0) with one blocked cell, for each corner rule."""
    occ = box2(blocked)
    assert {r: is_legal(occ, (0, 0, 0), move, r) for r in CORNER_RULES} == expected


def test_sides_rule_is_not_symmetric_for_3d_diagonals():
    """With (0,1,1) blocked, sides allows (0,0,0)→(1,1,1) but not the way back."""
    occ = box2((0, 1, 1))
    assert is_legal(occ, (0, 0, 0), (1, 1, 1), "sides")
    assert not is_legal(occ, (1, 1, 1), (-1, -1, -1), "sides")
    assert not is_legal(occ, (0, 0, 0), (1, 1, 1), "strict")
    assert not is_legal(occ, (1, 1, 1), (-1, -1, -1), "strict")


@pytest.mark.parametrize("rule", CORNER_RULES)
def test_corner_rules_in_a_flat_2x2_map(rule):
    """In a 2×2×1 map the strict box is the 2×2 square: a blocked side cell stops the diagonal."""
    occ = np.zeros((2, 2, 1), dtype=bool)
    occ[0, 1, 0] = True
    assert is_legal(occ, (0, 0, 0), (1, 1, 0), rule) == (rule == "none")
    assert is_legal(occ, (0, 0, 0), (1, 0, 0), rule)


def test_blocked_cells_have_an_empty_mask():
    """A blocked cell has no legal move under any rule."""
    occ = box2((0, 0, 0))
    for rule in CORNER_RULES:
        assert legal_move_mask(occ, rule)[0, 0, 0] == 0


@pytest.mark.parametrize("rule", CORNER_RULES)
def test_corner_offsets_match_the_naive_definition(rule):
    """corner_offsets(d, rule) is exactly the set of cells DESIGN §1 names, target included."""
    for d in MOVES:
        got = corner_offsets(d, rule)
        assert len(got) == len(set(got))
        assert set(got) == naive_required(d, rule)


@settings(max_examples=25)
@given(occ=hnp.arrays(np.bool_, (4, 3, 3)), rule=st.sampled_from(CORNER_RULES))
def test_legal_mask_matches_a_naive_per_cell_reference(occ, rule):
    """Every bit of legal_move_mask equals the naive per-cell, per-move check."""
    mask = legal_move_mask(occ, rule)
    assert mask.dtype == np.uint32 and mask.shape == occ.shape
    for cell in itertools.product(*map(range, occ.shape)):
        bits = int(mask[cell])
        for k, d in enumerate(MOVES):
            assert bool(bits >> k & 1) == naive_legal(occ, cell, d, rule), (cell, tuple(d))


@settings(max_examples=25)
@given(occ=hnp.arrays(np.bool_, (4, 3, 3)), rule=st.sampled_from(CORNER_RULES))
def test_symmetric_rules_are_exactly_the_reversible_ones(occ, rule):
    """Under SYMMETRIC_RULES every legal move can be undone (the geodesic search relies on it);
    under the others some map has a move that cannot (the 2x2x2 case above for ``sides``)."""
    from tgaco_jax.grid import SYMMETRIC_RULES

    mask = legal_move_mask(occ, rule)
    for cell in itertools.product(*map(range, occ.shape)):
        for k, d in enumerate(MOVES):
            if int(mask[cell]) >> k & 1:
                back = tuple(int(c + e) for c, e in zip(cell, d, strict=True))
                reversible = bool(int(mask[back]) >> (25 - k) & 1)
                assert reversible or rule not in SYMMETRIC_RULES, (cell, tuple(d))
    assert set(SYMMETRIC_RULES) == {"strict", "none"}


def test_flat_index_is_row_major():
    """flat_index agrees with np.ravel_multi_index."""
    shape = (3, 4, 5)
    cells = np.argwhere(np.ones(shape, bool))
    np.testing.assert_array_equal(flat_index(cells, shape), np.ravel_multi_index(cells.T, shape))


# --------------------------------------------------------------------------- validation


def test_unknown_corner_rule_lists_the_allowed_ones():
    """check_rule names the bad rule and every allowed one."""
    with pytest.raises(ValueError, match=r"'diagonal'.*strict, sides, none"):
        check_rule("diagonal")
    with pytest.raises(ValueError, match="allowed"):
        legal_move_mask(box2(), "diagonal")


def test_as_occupancy_accepts_bool_and_0_1_and_flips_the_paper_convention():
    """bool and 0/1 numeric arrays are accepted; free_is_one flips 0 = obstacle, 1 = free."""
    a = np.array([[[0, 1], [1, 0]]], dtype=np.uint8)
    np.testing.assert_array_equal(as_occupancy(a), a.astype(bool))
    np.testing.assert_array_equal(as_occupancy(a.astype(float), free_is_one=True), ~a.astype(bool))
    assert as_occupancy(a).dtype == np.bool_


@pytest.mark.parametrize(
    ("array", "error", "pattern"),
    [
        (np.zeros((3, 3), bool), ValueError, "3D array"),
        (np.zeros((2, 0, 2), bool), ValueError, "at least one cell"),
        (np.full((2, 2, 2), 2), ValueError, r"boolean-like.*\(0, 0, 0\)"),
        (np.full((2, 2, 2), "a"), TypeError, "dtype"),
    ],
)
def test_as_occupancy_rejects_bad_arrays_with_the_map_name(array, error, pattern):
    """Errors say what is wrong and name the map."""
    with pytest.raises(error, match=pattern) as e:
        as_occupancy(array, name="mymap.npy")
    assert str(e.value).startswith("mymap.npy:")


def test_parse_cell_accepts_strings_and_sequences():
    """'x,y,z' and 3-sequences of integers become int32[3]."""
    for v in ("1,2,3", " 1, 2 ,3", (1, 2, 3), np.array([1, 2, 3]), [1.0, 2.0, 3.0]):
        c = parse_cell(v)
        assert c.dtype == np.int32 and tuple(c) == (1, 2, 3)


@pytest.mark.parametrize("value", ["1,2", "1,2,3,4", "a,b,c", (1, 2), (1.5, 0, 0), [[1, 2, 3]]])
def test_parse_cell_rejects_bad_cells(value):
    """Anything but three integers is refused, naming what was expected."""
    with pytest.raises(ValueError, match="start"):
        parse_cell(value, what="start")


def test_check_cell_rejects_cells_outside_or_blocked():
    """check_cell says outside (with the allowed ranges) or blocked, naming the cell."""
    occ = box2((1, 1, 1))
    assert tuple(check_cell(occ, (0, 1, 0))) == (0, 1, 0)
    with pytest.raises(ValueError, match=r"goal \(2, 0, 0\) is outside.*0 <= x < 2"):
        check_cell(occ, (2, 0, 0), what="goal")
    with pytest.raises(ValueError, match=r"outside"):
        check_cell(occ, (0, -1, 0))
    with pytest.raises(ValueError, match=r"start \(1, 1, 1\) is on a blocked cell"):
        check_cell(occ, "1,1,1", what="start")


def test_make_world_validates_and_precomputes_the_mask():
    """make_world checks start and goal, refuses equal ones, and stores the legal mask."""
    occ = box2((1, 0, 0))
    w = make_world(occ, (0, 0, 0), (1, 1, 1), rule="sides")
    np.testing.assert_array_equal(w.legal, legal_move_mask(occ, "sides"))
    assert w.start.dtype == np.int32 and tuple(w.goal) == (1, 1, 1)
    with pytest.raises(ValueError, match="same cell"):
        make_world(occ, (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="goal"):
        make_world(occ, (0, 0, 0), (1, 0, 0))


def test_cells_reject_booleans_and_huge_coordinates():
    """A start/goal of booleans or beyond int32 is one ValueError, never an OverflowError."""
    from tgaco_jax.world import parse_cell

    with pytest.raises(ValueError, match="booleans"):
        parse_cell((True, 0, 0))
    with pytest.raises(ValueError, match="too large"):
        parse_cell("1,2,99999999999")
