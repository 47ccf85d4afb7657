"""Path metrics at their edges, by hand: one cell, one move, two moves, float input, messages.

Each test pins a value a slip would change (found by mutation testing of ``metrics.py``,
TESTING.md): the short paths where a ``len(m) > 1`` guard matters, the default weights of
Eq. (1), integer-valued float paths, and which cells an error message names.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tgaco_jax.metrics import attitude_changes, move_indices, path_metrics


def test_one_cell_and_one_move_have_no_turn():
    one = path_metrics(np.array([[2, 2, 2]]))
    assert (one.distance, one.total_angle_deg, one.turns, one.max_turn_deg) == (0, 0, 0, 0)
    assert one.n_cells == 1 and one.objective == 0
    step = path_metrics(np.array([[0, 0, 0], [1, 1, 1]]))
    assert step.distance == pytest.approx(math.sqrt(3)) and step.turns == 0
    assert step.total_angle_deg == 0 and step.max_turn_deg == 0
    assert step.objective == pytest.approx(0.8 * math.sqrt(3))  # the default λ1 = 0.8
    assert step.max_pitch_deg == pytest.approx(math.degrees(math.atan2(1, math.sqrt(2))))


def test_two_moves_one_turn_every_count_and_the_default_weights():
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 1]])  # (1,0,0) then (1,1,1): 54.74°
    m = path_metrics(p)
    theta = math.degrees(math.acos(1 / math.sqrt(3)))
    assert m.turns == 1 and m.total_angle_deg == pytest.approx(theta)
    assert m.objective == pytest.approx(0.8 * (1 + math.sqrt(3)) + 0.2 * theta)
    assert [attitude_changes(p, c) for c in ("moves", "axes", "heading_climb")] == [1, 2, 2]
    assert m.axis_changes == 2 and m.heading_climb_changes == 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.turns = 0  # type: ignore[misc]


def test_an_integer_valued_float_path_is_a_path_and_others_are_not():
    p = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]])
    np.testing.assert_array_equal(move_indices(p), move_indices(p.astype(int)))
    with pytest.raises(ValueError, match="integer cell coordinates"):
        move_indices(np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="integer cell coordinates"):
        move_indices(np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]))


def test_a_bad_step_names_both_of_its_cells():
    p = np.array([[0, 0, 0], [1, 0, 0], [3, 0, 0], [4, 0, 0]])
    with pytest.raises(ValueError, match=r"step 1 from \(1, 0, 0\) to \(3, 0, 0\) is not one"):
        move_indices(p)


def test_check_path_with_a_world_refuses_a_start_alone():
    from tgaco_jax.metrics import check_path
    from tgaco_jax.world import make_world

    occ = np.zeros((3, 3, 1), bool)
    w = make_world(occ, (0, 0, 0), (2, 0, 0))
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert check_path(p, w) is None
    for kw in ({"start": (0, 0, 0)}, {"goal": (2, 0, 0)}, {"rule": "none"}):
        with pytest.raises(ValueError, match="a World carries its start, goal and rule"):
            check_path(p, w, **kw)


def test_check_path_takes_a_problem_dict_and_checks_every_turn_against_its_own_move():
    from tgaco_jax.metrics import check_path

    occ = np.zeros((3, 3, 1), bool)
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0], [2, 2, 0]])  # 45° then 45° (never 90°)
    assert check_path(p, occ, problem={"max_turn_deg": 50.0}) is None
    msg = check_path(p, occ, problem={"max_turn_deg": 40.0})
    assert msg is not None and msg.startswith("turn 0 at cell (1, 0, 0) is 45.00 deg")


def test_check_path_messages_name_the_right_cells():
    from tgaco_jax.metrics import check_path

    occ = np.zeros((3, 3, 1), bool)
    p = np.array([[1, 0, 0], [2, 0, 0]])
    assert (
        check_path(p, occ, start=(0, 0, 0))
        == "path starts at (1, 0, 0), not at the start (0, 0, 0)"
    )
    occ[1, 0, 0] = True  # the diagonal (0,0)->(1,1) cuts the corner at (1,0) under strict
    q = np.array([[0, 0, 0], [1, 1, 0], [2, 2, 0]])
    msg = check_path(q, occ)
    assert (
        msg == "step 0 from (0, 0, 0) to (1, 1, 0) cuts the corner at (1, 0, 0) under rule 'strict'"
    )
    # a map one cell thick: a cell outside it is named, never an index error
    flat = np.zeros((2, 2, 1), bool)
    out = check_path(np.array([[0, 0, 0], [0, 0, 1]]), flat)
    assert out == "cell 1 (0, 0, 1) is outside the map of shape (2, 2, 1)"
