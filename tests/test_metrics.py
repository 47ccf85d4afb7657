"""Tests of tgaco_jax.metrics: hand-checked figures of Eqs. (1)–(4) and the validity check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tgaco_jax.metrics import (
    attitude_changes,
    check_path,
    distance,
    is_valid_path,
    move_indices,
    objective,
    path_metrics,
    pitch_angles_deg,
    segment_lengths,
    total_angle_deg,
    turn_angles_deg,
)
from tgaco_jax.world import MOVES

S2, S3 = math.sqrt(2.0), math.sqrt(3.0)
ANG_111_110 = math.degrees(math.acos(2.0 / math.sqrt(6.0)))  # 35.26°
ANG_100_111 = math.degrees(math.acos(1.0 / S3))  # 54.74°


def walk(*moves, start=(0, 0, 0)) -> np.ndarray:
    """The path from ``start`` taking ``moves`` in turn."""
    cells = [np.array(start)]
    for m in moves:
        cells.append(cells[-1] + np.array(m))
    return np.array(cells)


# --------------------------------------------------------------------------- figures


def test_straight_line_has_length_and_no_turn():
    """Three axis moves: Σl = 3, every θ = 0, no attitude change."""
    p = walk((1, 0, 0), (1, 0, 0), (1, 0, 0))
    assert distance(p) == 3.0
    assert turn_angles_deg(p).tolist() == [0.0, 0.0]
    assert total_angle_deg(p) == 0.0
    assert attitude_changes(p) == 0
    assert objective(p) == pytest.approx(0.8 * 3.0)


def test_segment_lengths_are_one_sqrt2_sqrt3():
    """Axis, face-diagonal and space-diagonal steps have lengths 1, √2, √3."""
    p = walk((0, 0, -1), (1, -1, 0), (-1, 1, 1))
    assert segment_lengths(p) == pytest.approx([1.0, S2, S3], abs=1e-15)
    assert distance(p) == pytest.approx(1 + S2 + S3, abs=1e-12)


@pytest.mark.parametrize(
    "a, b, deg",
    [
        ((1, 0, 0), (1, 0, 0), 0.0),
        ((1, 0, 0), (1, 1, 0), 45.0),
        ((1, 0, 0), (0, 1, 0), 90.0),
        ((1, 0, 0), (-1, 1, 0), 135.0),
        ((1, 0, 0), (-1, 0, 0), 180.0),
        ((1, 1, 1), (1, 1, 0), ANG_111_110),
        ((1, 0, 0), (1, 1, 1), ANG_100_111),
        ((1, 1, 0), (0, 1, 1), 60.0),
        ((1, 1, 0), (-1, 0, 1), 120.0),
        ((1, 1, 1), (-1, -1, -1), 180.0),
    ],
)
def test_turn_angle_of_two_moves(a, b, deg):
    """θ between two moves, hand-computed, in degrees; exact 0 and 180 from the vectors."""
    theta = turn_angles_deg(walk(a, b))
    assert theta.shape == (1,)
    assert theta[0] == pytest.approx(deg, abs=1e-9)
    if deg in (0.0, 180.0):
        assert theta[0] == deg


def test_attitude_changes_count_differing_moves_only():
    """a, a, b, b, a has two turns; the angle sum is 45 + 45."""
    p = walk((1, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 0), (1, 0, 0))
    assert turn_angles_deg(p) == pytest.approx([0.0, 45.0, 0.0, 45.0])
    assert attitude_changes(p) == 2
    assert total_angle_deg(p) == pytest.approx(90.0)


def test_pitch_is_the_geometric_angle():
    """Pitch atan2(|dz|, hypot(dx, dy)): 0, 90, 45, 35.26 (space diagonal), 45 (down)."""
    p = walk((1, 0, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, -1), (1, 1, 0))
    expect = [0.0, 90.0, 45.0, math.degrees(math.atan(1 / S2)), 45.0, 0.0]
    assert pitch_angles_deg(p) == pytest.approx(expect, abs=1e-12)


def test_objective_is_eq1():
    """f = λ1·Σl + λ2·Σθ with θ in degrees: one 90° turn after two unit moves."""
    p = walk((1, 0, 0), (0, 1, 0))
    assert objective(p) == pytest.approx(0.8 * 2 + 0.2 * 90)
    assert objective(p, 1.0, 0.0) == pytest.approx(2.0)
    assert objective(p, 0.5, 1.0) == pytest.approx(1.0 + 90.0)


def test_path_metrics_agree_with_single_functions():
    """path_metrics bundles the same figures, with the largest turn and pitch."""
    p = walk((1, 1, 1), (1, 1, 0), (0, 0, 1), (0, 0, 1))
    m = path_metrics(p, 0.7, 0.3)
    assert m.distance == pytest.approx(distance(p))
    assert m.total_angle_deg == pytest.approx(total_angle_deg(p))
    assert m.turns == attitude_changes(p) == 2
    assert m.objective == pytest.approx(objective(p, 0.7, 0.3))
    assert m.max_turn_deg == pytest.approx(90.0)
    assert m.max_pitch_deg == pytest.approx(90.0)
    assert m.n_cells == 5


def test_single_cell_and_one_step_paths():
    """One cell: nothing travelled; one step: its length, no angle."""
    one = np.array([[2, 3, 4]])
    assert distance(one) == 0.0 and total_angle_deg(one) == 0.0 and attitude_changes(one) == 0
    m = path_metrics(one)
    assert (m.max_turn_deg, m.max_pitch_deg, m.n_cells) == (0.0, 0.0, 1)
    step = walk((1, 1, 0))
    assert distance(step) == pytest.approx(S2)
    assert turn_angles_deg(step).shape == (0,) and attitude_changes(step) == 0


def test_move_indices_follow_the_moves_table():
    """Each step maps to its row of MOVES."""
    p = walk(*[tuple(m) for m in MOVES])
    idx = move_indices(p)
    assert idx.tolist() == list(range(26))


@pytest.mark.parametrize(
    "path, match",
    [
        ([[0, 0, 0], [2, 0, 0]], "not one of the 26 moves"),
        ([[0, 0, 0], [0, 0, 0]], "not one of the 26 moves"),
        ([[0, 0], [1, 0]], "shape"),
        (np.zeros((0, 3), int), "at least one cell"),
        ([[0, 0, 0], [0.5, 0, 0]], "integer"),
    ],
)
def test_malformed_paths_raise(path, match):
    """Metrics refuse what is not a path of the 26 moves."""
    with pytest.raises(ValueError, match=match):
        distance(path)


# --------------------------------------------------------------------------- validity check

OPEN = np.zeros((4, 4, 4), bool)


def test_valid_path_passes():
    """A straight diagonal on an empty map is valid under every rule and default limits."""
    p = walk((1, 1, 1), (1, 1, 1))
    for rule in ("strict", "sides", "none"):
        assert check_path(p, OPEN, (0, 0, 0), (2, 2, 2), rule=rule) is None
    assert is_valid_path(p, OPEN, (0, 0, 0), (2, 2, 2))


def test_check_catches_a_step_that_is_not_a_move():
    """A jump of two cells is named as the offending step."""
    msg = check_path([[0, 0, 0], [1, 0, 0], [3, 0, 0]], OPEN)
    assert msg is not None and "step 1" in msg and "not one of the 26 moves" in msg


def test_check_catches_a_repeated_cell():
    """Standing still is not one of the 26 moves."""
    msg = check_path([[0, 0, 0], [0, 0, 0], [1, 0, 0]], OPEN)
    assert msg is not None and "not one of the 26 moves" in msg


def test_check_catches_a_blocked_cell():
    """A cell of the path on an obstacle."""
    occ = OPEN.copy()
    occ[1, 0, 0] = True
    msg = check_path(walk((1, 0, 0), (1, 0, 0)), occ)
    assert msg is not None and "cell 1 (1, 0, 0) is blocked" in msg


def test_check_catches_a_cell_outside_the_map():
    """A cell beyond the box (outside is blocked)."""
    msg = check_path(walk((1, 0, 0), (1, 0, 0), (1, 0, 0), (1, 0, 0)), OPEN)
    assert msg is not None and "outside the map" in msg and "(4, 0, 0)" in msg
    msg = check_path(walk((0, -1, 0)), OPEN)
    assert msg is not None and "outside the map" in msg


def test_corner_cut_of_a_face_diagonal():
    """(0,0,0) → (1,1,0) beside a blocked (1,0,0): cut under strict and sides, fine under none."""
    occ = OPEN.copy()
    occ[1, 0, 0] = True
    p = walk((1, 1, 0))
    for rule in ("strict", "sides"):
        msg = check_path(p, occ, rule=rule)
        assert msg is not None and "cuts the corner at (1, 0, 0)" in msg and repr(rule) in msg
    assert check_path(p, occ, rule="none") is None


def test_corner_cut_of_a_space_diagonal_edge_cell():
    """(0,0,0) → (1,1,1) with only the edge cell (1,1,0) blocked: only strict objects."""
    occ = OPEN.copy()
    occ[1, 1, 0] = True
    p = walk((1, 1, 1))
    msg = check_path(p, occ, rule="strict")
    assert msg is not None and "cuts the corner at (1, 1, 0)" in msg
    assert check_path(p, occ, rule="sides") is None
    assert check_path(p, occ, rule="none") is None


def test_corner_cut_of_a_space_diagonal_face_cell():
    """(0,0,0) → (1,1,1) with the face cell (0,0,1) blocked: strict and sides object."""
    occ = OPEN.copy()
    occ[0, 0, 1] = True
    p = walk((1, 1, 1))
    for rule in ("strict", "sides"):
        msg = check_path(p, occ, rule=rule)
        assert msg is not None and "cuts the corner at (0, 0, 1)" in msg
    assert check_path(p, occ, rule="none") is None


def test_corner_cut_at_the_map_border_counts_outside_as_blocked():
    """A diagonal along the border never needs outside cells; a rule only checks the box."""
    p = walk((1, 1, 0), start=(0, 0, 3))
    assert check_path(p, OPEN, rule="strict") is None


def test_check_catches_the_turn_limit():
    """A 90° turn breaks max_turn_deg = 45 (Eq. 2) and passes at exactly 90."""
    p = walk((1, 0, 0), (0, 1, 0))
    msg = check_path(p, OPEN, max_turn_deg=45.0)
    assert msg is not None and "turn 0 at cell (1, 0, 0)" in msg and "max_turn_deg 45" in msg
    assert check_path(p, OPEN, max_turn_deg=90.0) is None
    sharp = walk((1, 0, 0), (-1, 1, 0))  # a 135° turn
    assert check_path(sharp, OPEN) is None  # the check's own default allows up to 180°
    assert "is 135.00 deg > max_turn_deg 90" in check_path(sharp, OPEN, max_turn_deg=90.0)
    back = walk((1, 0, 0), (-1, 0, 0))  # a 180° reversal steps back onto the start
    assert "revisits cell 0" in check_path(back, OPEN)


def test_check_catches_the_pitch_limit():
    """A vertical step breaks max_pitch_deg = 45 (Eq. 3); a 45° climb passes it."""
    msg = check_path(walk((1, 0, 1), (0, 0, 1)), OPEN, max_pitch_deg=45.0)
    assert msg is not None and "step 1" in msg and "pitches 90.00 deg" in msg
    assert check_path(walk((1, 0, 1)), OPEN, max_pitch_deg=45.0) is None
    assert check_path(walk((1, 1, 1)), OPEN, max_pitch_deg=30.0) is not None


def test_check_catches_the_length_limit():
    """Σl = 2 breaks l_max = 1.5 (Eq. 4) and passes l_max = 2."""
    p = walk((1, 0, 0), (1, 0, 0))
    msg = check_path(p, OPEN, l_max=1.5)
    assert msg is not None and "path length 2.0000 > l_max 1.5" in msg
    assert check_path(p, OPEN, l_max=2.0) is None


def test_check_catches_wrong_start_and_goal():
    """The path must begin at the start and end at the goal."""
    p = walk((1, 0, 0), (1, 0, 0))
    msg = check_path(p, OPEN, (0, 1, 0), (2, 0, 0))
    assert msg is not None and "not at the start (0, 1, 0)" in msg
    msg = check_path(p, OPEN, (0, 0, 0), (3, 0, 0))
    assert msg is not None and "ends at (2, 0, 0), not at the goal (3, 0, 0)" in msg
    assert check_path(p, OPEN, (0, 0, 0), (2, 0, 0)) is None


def test_check_reports_malformed_paths_instead_of_raising():
    """A wrong shape is a violation message, not an exception."""
    msg = check_path(np.zeros((3, 2), int), OPEN)
    assert msg is not None and "shape" in msg
    assert not is_valid_path(np.zeros((0, 3), int), OPEN)


def test_a_path_that_revisits_a_cell_is_rejected_naming_the_step():
    """check_path: each cell at most once; the first step back onto a visited cell is named."""
    msg = check_path([[0, 0, 0], [1, 0, 0], [0, 0, 0], [1, 1, 0]], OPEN)
    assert msg == (
        "step 1 from (1, 0, 0) to (0, 0, 0) revisits cell 0; a path visits each cell at most once"
    )
    loop = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0]]
    assert "step 5 from (1, 0, 1) to (1, 0, 0) revisits cell 1" in check_path(loop, OPEN)
    assert check_path([[0, 0, 0], [1, 0, 0], [1, 1, 0]], OPEN) is None
