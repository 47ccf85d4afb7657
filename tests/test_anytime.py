"""Anytime colonies: time_limit= / --time-limit run blocks of iterations and stop after the limit."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.cli import main
from tgaco_jax.planners import colony as colony_mod

CFG = {"n_ants": 8, "n_iters": 20}


@pytest.fixture(scope="module")
def full():
    return tj.plan("paper-20", seed=3, config=CFG)


def test_no_limit_reached_gives_the_full_run_bit_for_bit(full):
    res = tj.plan("paper-20", seed=3, config=CFG, time_limit=float("inf"))
    assert res.extras["iterations_run"] == 20 and res.extras["block_iterations"] == 2
    np.testing.assert_array_equal(res.path, full.path)
    assert res.objective == full.objective
    for k, v in full.history.items():
        np.testing.assert_array_equal(res.history[k], v)
    assert "stopped by the time limit" not in res.message
    # another limit is a dynamic value: the programs are reused
    again = tj.plan("paper-20", seed=3, config=CFG, time_limit=1e9)
    assert again.extras["traces"] == 0


def test_the_limit_stops_within_one_block_after_it_has_passed(monkeypatch, full):
    """With a clock that ticks 1 s per reading, a 2.5 s limit lets blocks run until the
    reading after a block passes it: 3 blocks of 2 iterations; the result is the full run's
    best after those 6 iterations."""
    ticks = itertools.count()
    monkeypatch.setattr(colony_mod, "_clock", lambda: float(next(ticks)))
    res = tj.plan("paper-20", seed=3, config=CFG, time_limit=2.5)
    assert res.extras["iterations_run"] == 6
    assert len(res.history["best_objective"]) == 6
    np.testing.assert_array_equal(res.history["best_objective"], full.history["best_objective"][:6])
    assert "after 6 of 20 iterations" in res.message and "best of 6 iterations" in res.message
    if res.success:
        assert res.objective == pytest.approx(full.history["best_objective"][5], rel=1e-6)
        assert tj.is_valid_path(res.path, tj.load_map("paper-20").occupancy)


@pytest.mark.parametrize(
    "limit, err",
    [(0, "> 0"), (-1.0, "> 0"), ("1", "number of seconds"), (True, "number of seconds")],
)
def test_bad_time_limits_are_refused(limit, err):
    with pytest.raises(ValueError, match=err):
        tj.plan("paper-20", config=CFG, time_limit=limit)


def test_exact_planners_refuse_a_time_limit():
    with pytest.raises(ValueError, match="astar is exact"):
        tj.plan("paper-20", algorithm="astar", time_limit=1.0)


def test_cli_time_limit_reports_the_iterations_run(capsys):
    rc = main(["plan", "--set", "n_ants=8", "--set", "n_iters=20", "--time-limit", "1e9"])
    out = capsys.readouterr().out
    assert rc == 0 and "iterations run" in out and "20 (time limit 1e+09 s)" in out
