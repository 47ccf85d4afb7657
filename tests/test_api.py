"""plan(): inputs it accepts, limits every planner's answer respects, errors it gives."""

from __future__ import annotations

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.metrics import check_path, pitch_angles_deg, turn_angles_deg

OCC = tj.load_map("paper-20").occupancy


def test_astar_searches_under_the_pitch_limit():
    """A* with max_pitch_deg: the shortest path among moves of allowed pitch (never steeper)."""
    free = np.zeros((8, 8, 4), bool)
    res = tj.plan(free, (0, 0, 0), (7, 7, 3), algorithm="astar", params={"max_pitch_deg": 45.0})
    assert res.success and pitch_angles_deg(res.path).max() <= 45.0 + 1e-9
    flat = tj.plan(free, (0, 0, 0), (7, 7, 3), algorithm="astar", params={"max_pitch_deg": 0.0})
    assert not flat.success and "pitch <= 0" in flat.message


def test_exact_planners_never_return_a_path_that_breaks_a_limit():
    """A* under a turn limit it cannot search under, optimal under L_max: failure with a reason."""
    a = tj.plan("paper-20", algorithm="astar", params={"max_turn_deg": 30.0})
    if a.success:
        assert turn_angles_deg(a.path).max() <= 30.0 + 1e-9
    else:
        assert "turn" in a.message and "optimal" in a.message
    o = tj.plan("paper-20", algorithm="optimal", params={"l_max": 40.0})
    assert not o.success and "l_max" in o.message
    short = tj.plan("paper-20", algorithm="astar", params={"l_max": 30.0})
    assert not short.success and "no path fits" in short.message
    ok = tj.plan("paper-20", algorithm="optimal", params={"l_max": 60.0})
    assert ok.success and check_path(ok.path, OCC, l_max=60.0, max_turn_deg=90.0) is None


def test_plan_takes_a_world_and_scores_with_exact_weights():
    """plan(make_world(...)) works; the objective uses the caller's float64 weights."""
    w = tj.make_world(OCC, (0, 0, 0), (19, 19, 19))
    res = tj.plan(w, algorithm="tgaco", config={"n_ants": 8, "n_iters": 3})
    assert res.success
    assert res.objective == pytest.approx(0.8 * res.distance + 0.2 * res.total_angle_deg, rel=1e-15)


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"params": {"alpha": [1.0, 2.0]}}, "one number"),
        ({"seed": 2**32}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"algorithm": "dijkstra"}, "unknown algorithm"),
    ],
)
def test_bad_plan_arguments_are_one_value_error(kw, msg):
    """Lists for scalars, seeds beyond 32 bits or fractional, unknown algorithms: ValueError."""
    with pytest.raises(ValueError, match=msg):
        tj.plan("paper-20", **kw)


def test_extreme_deposits_never_overflow_the_pheromone():
    """Q at the top of its range with ρ = 0: τ is capped below inf, ants keep succeeding."""
    res = tj.plan(
        "paper-20",
        params=dict(q=3e38, rho=0.0, lambda1=1e-6, lambda2=0.0),
        config={"n_ants": 8, "n_iters": 5},
    )
    assert res.success and np.all(res.history["success_rate"] == 1.0)


def test_results_record_the_source_commit():
    """environment() (written beside every experiment's numbers) names the git commit of the
    package's source, with +dirty when the checkout has uncommitted changes."""
    import shutil
    import subprocess
    from pathlib import Path

    import pytest

    from tgaco_jax.provenance import environment

    root = Path(__file__).resolve().parents[1]
    if shutil.which("git") is None or not (root / ".git").exists():
        pytest.skip("not a git checkout: there is no commit to record")
    head = subprocess.run(
        ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert environment()["commit"].split("+")[0] == head
