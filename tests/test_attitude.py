"""Attitude changes counted three ways (metrics.attitude_changes), by hand and by property."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tgaco_jax.metrics import ATTITUDE_COUNTS, attitude_changes, path_metrics
from tgaco_jax.world import MOVES


def path_of(*moves):
    cells = [np.zeros(3, np.int64)]
    for m in moves:
        cells.append(cells[-1] + np.asarray(m))
    return np.asarray(cells)


@pytest.mark.parametrize(
    "turn, want",
    [
        (((1, 0, 0), (1, 1, 0)), (1, 1, 1)),  # a level 45° turn: one of each
        (((1, 0, 0), (0, 1, 0)), (1, 2, 1)),  # level 90°: two components, one heading change
        (((1, 0, 0), (1, 1, 1)), (1, 2, 2)),  # heading and climb both change
        (((1, 1, 1), (1, 1, 0)), (1, 1, 1)),  # levelling off: climb only
        (((0, 0, 1), (1, 0, 0)), (1, 2, 1)),  # vertical to level: climb only (no heading before)
        (((1, 0, 1), (1, 0, -1)), (1, 1, 1)),  # climb to dive
        (((1, 1, 1), (-1, -1, -1)), (1, 3, 2)),  # reversal: all three components
        (((1, 0, 0), (1, 0, 0)), (0, 0, 0)),  # straight
    ],
)
def test_counts_by_hand(turn, want):
    p = path_of(*turn, turn[1])  # the second move repeated: no further change
    assert tuple(attitude_changes(p, c) for c in ATTITUDE_COUNTS) == want
    m = path_metrics(p)
    assert (m.turns, m.axis_changes, m.heading_climb_changes) == want


@settings(max_examples=60)
@given(st.lists(st.integers(0, 25), min_size=1, max_size=30))
def test_each_turn_counts_one_to_three_axes_and_one_or_two_heading_climb(ms):
    p = path_of(*[MOVES[i] for i in ms])
    moves = attitude_changes(p, "moves")
    assert moves <= attitude_changes(p, "axes") <= 3 * moves
    assert moves <= attitude_changes(p, "heading_climb") <= 2 * moves


def test_unknown_count_is_refused():
    with pytest.raises(ValueError, match="unknown attitude count 'yaw'; allowed: moves, axes"):
        attitude_changes(path_of((1, 0, 0)), "yaw")
