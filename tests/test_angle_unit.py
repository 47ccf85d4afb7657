"""angle_unit: θ weighed in degrees (default) or radians in Eq. (1), everywhere it is used."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.cli import main
from tgaco_jax.metrics import path_metrics
from tgaco_jax.problem import Problem, make_problem

# a 4-move path: straight, a 45° turn, straight, a 90° turn
PATH = np.array([[0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 2, 0], [3, 3, 0]])
DIST = 1 + 2 * math.sqrt(2) + 1
ANGLE_DEG = 45.0 + 45.0  # (1,0,0)->(1,1,0): 45°, (1,1,0)->(0,1,0): 45°


def test_objective_by_hand_in_both_units():
    m_deg = path_metrics(PATH, problem=Problem())
    assert m_deg.distance == pytest.approx(DIST) and m_deg.total_angle_deg == pytest.approx(
        ANGLE_DEG
    )
    assert m_deg.objective == pytest.approx(0.8 * DIST + 0.2 * 90.0)
    m_rad = path_metrics(PATH, problem=Problem(angle_unit="rad"))
    assert m_rad.total_angle_deg == pytest.approx(ANGLE_DEG)  # angles still reported in degrees
    assert m_rad.objective == pytest.approx(0.8 * DIST + 0.2 * math.pi / 2)
    assert Problem(angle_unit="rad").lambda2_per_deg == pytest.approx(0.2 * math.pi / 180)
    assert Problem(angle_unit="rad").device().lambda2 == pytest.approx(0.2 * math.pi / 180)


@pytest.mark.parametrize("algorithm", ["tgaco", "optimal"])
def test_planners_optimise_and_report_f_in_the_unit_asked(algorithm):
    """The colony's own best f (float32, engine) and the exact optimum follow the unit."""
    cfg = {"n_ants": 16, "n_iters": 8} if algorithm == "tgaco" else None
    rad = tj.plan("paper-20", algorithm=algorithm, problem={"angle_unit": "rad"}, config=cfg)
    deg = tj.plan("paper-20", algorithm=algorithm, config=cfg)
    for res, unit in ((rad, "rad"), (deg, "deg")):
        m = path_metrics(res.path, problem=Problem(angle_unit=unit))
        assert res.objective == pytest.approx(m.objective, rel=1e-12)
        if algorithm == "tgaco":
            assert res.history["best_objective"][-1] == pytest.approx(res.objective, rel=1e-5)
    if algorithm == "optimal":
        # radians make turns nearly free: the optimum is (about) a shortest path, the degree
        # optimum turns less and is at least as long
        shortest = tj.plan("paper-20", algorithm="astar").distance
        assert rad.distance <= deg.distance + 1e-9
        assert rad.distance == pytest.approx(shortest, rel=0.02)
        assert rad.total_angle_deg >= deg.total_angle_deg
        assert "per rad" in rad.message


def test_params_set_and_toml_take_the_unit_and_refuse_others(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = main(["plan", "--algorithm", "astar", "--set", "angle_unit=rad", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "per rad" in text
    d = json.loads(out.read_text())
    assert d["problem"]["angle_unit"] == "rad"
    assert d["objective"] == pytest.approx(
        0.8 * d["distance"] + 0.2 * math.radians(d["total_angle_deg"])
    )
    rc = main(["plan", "--set", "angle_unit=grad"])
    assert (
        rc == 2
        and "angle_unit = 'grad' is not allowed; allowed: deg, rad" in capsys.readouterr().err
    )
    with pytest.raises(ValueError, match="allowed: deg, rad"):
        make_problem(angle_unit="turns")
    assert make_problem({"angle_unit": "rad"}).angle_unit == "rad"


def test_a_sweep_can_compare_the_units():
    """angle_unit may differ between the parameter sets of one sweep (one compiled call)."""
    occ = np.zeros((6, 6, 4), bool)
    res = tj.sweep(
        occ,
        (0, 0, 0),
        (5, 5, 3),
        [{"angle_unit": "deg"}, {"angle_unit": "rad"}],
        seeds=[0],
        config=tj.Config(n_ants=8, n_iters=4),
        progress=False,
    )
    deg, rad = res.results
    assert deg.objective == pytest.approx(path_metrics(deg.path, problem=Problem()).objective)
    assert rad.objective == pytest.approx(
        path_metrics(rad.path, problem=Problem(angle_unit="rad")).objective
    )
