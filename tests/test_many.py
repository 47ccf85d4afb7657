"""plan_many and scenario runs: many queries on one prepared map, results equal to plan()."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.cli import main
from tgaco_jax.maps import Scenario, save_3dmap, save_3dscen

SMALL = {"n_ants": 6, "n_iters": 3}
PAIRS = (  # free cells of paper-20
    np.array([[0, 0, 0], [14, 0, 13], [16, 19, 9]]),
    np.array([[19, 19, 19], [0, 6, 19], [16, 18, 10]]),
)


@pytest.mark.parametrize("algorithm", ["tgaco", "tgaco-plus", "astar"])
def test_plan_many_result_i_equals_plan_for_pair_i(algorithm):
    """Every query of plan_many is bit for bit plan() of that pair (path, f, history)."""
    cfg = None if algorithm == "astar" else SMALL
    starts, goals = PAIRS
    many = tj.plan_many("paper-20", starts, goals, algorithm=algorithm, config=cfg, seeds=[0, 1, 2])
    for i, r in enumerate(many):
        one = tj.plan("paper-20", starts[i], goals[i], algorithm=algorithm, config=cfg, seed=i)
        assert r.success == one.success and r.objective == one.objective
        np.testing.assert_array_equal(r.path, one.path)
        for k, v in (one.history or {}).items():
            np.testing.assert_array_equal(r.history[k], v)
        assert tj.check_path(r.path, tj.load_map("paper-20").occupancy, starts[i], goals[i]) is None


def test_plan_many_tgaco_plus_queries_sharing_a_goal_equal_plan():
    """Two queries with one goal and starts near and far: each gets the geodesic field plan()
    makes for it alone (the near one's stops short of the far start), so each result is
    plan()'s bit for bit."""
    from tgaco_jax.engine.geodesic import geodesic_field, unreachable_value
    from tgaco_jax.world import legal_move_mask

    occ = np.zeros((36, 5, 4), bool)
    occ[32, :4, :] = True  # a wall with a gap between the near start and the goal: a detour
    starts, goals = np.array([[30, 1, 1], [2, 1, 1]]), np.array([[34, 1, 1], [34, 1, 1]])
    near = np.asarray(geodesic_field(legal_move_mask(occ), goals[0], starts[:1])).reshape(occ.shape)
    assert near[tuple(starts[1])] == np.float32(unreachable_value(occ.shape))
    kw = dict(algorithm="tgaco-plus", config=SMALL, params={"geodesic": 0.05})  # a weak pull:
    many = tj.plan_many(occ, starts, goals, seeds=[3, 4], **kw)  # the ants reach the far cells
    for i, r in enumerate(many):
        one = tj.plan(occ, starts[i], goals[i], seed=3 + i, **kw)
        assert r.objective == one.objective
        np.testing.assert_array_equal(r.path, one.path)
        for k in ("best_objective", "ant_steps"):
            np.testing.assert_array_equal(r.history[k], one.history[k], err_msg=k)


def test_plan_many_compiles_once_for_all_queries():
    """The colony queries are one batched program: one trace for the first, none after."""
    starts, goals = PAIRS
    many = tj.plan_many("paper-20", starts, goals, config={"n_ants": 5, "n_iters": 2})
    assert [r.extras["traces"] for r in many] == [1, 0, 0]
    again = tj.plan_many("paper-20", goals, starts, config={"n_ants": 5, "n_iters": 2})
    assert all(r.extras["traces"] == 0 for r in again)


def test_plan_many_checks_its_queries():
    """A blocked or outside cell names the query; unequal lists are refused."""
    occ = tj.load_map("paper-20").occupancy
    blocked = tuple(int(v) for v in np.argwhere(occ)[0])
    with pytest.raises(ValueError, match=r"goals\[1\]"):
        tj.plan_many("paper-20", [[0, 0, 0], [0, 0, 0]], [[19, 19, 19], blocked], algorithm="astar")
    with pytest.raises(ValueError, match="equally long"):
        tj.plan_many("paper-20", [[0, 0, 0]], [[19, 19, 19], [0, 6, 19]], algorithm="astar")


@pytest.fixture()
def scen_file(tmp_path):
    """A 12×12×6 map with a wall, its .3dmap and a .3dscen of four problems (A*'s costs)."""
    occ = np.zeros((12, 12, 6), bool)
    occ[6, 1:12, :4] = True
    save_3dmap(tmp_path / "tiny.3dmap", occ)
    pairs = [
        ((0, 0, 0), (11, 11, 5)),
        ((1, 10, 0), (10, 10, 0)),
        ((0, 5, 2), (11, 5, 2)),
        ((3, 3, 3), (9, 2, 1)),
    ]
    scen = []
    for s, g in pairs:
        r = tj.plan(occ, s, g, algorithm="astar")
        scen.append(Scenario(np.array(s), np.array(g), r.distance, 1.0))
    save_3dscen(tmp_path / "tiny.3dmap.3dscen", "tiny.3dmap", scen)
    return tmp_path / "tiny.3dmap.3dscen"


def test_tgaco_scen_reports_every_scenario_and_a_summary(scen_file, tmp_path, capsys):
    """tgaco scen: per scenario success, validity, distance/optimal; A* is exactly 1.000."""
    out = tmp_path / "r.json"
    rc = main(["scen", str(scen_file), "--algorithm", "astar", "--json", str(out), "--no-progress"])
    assert rc == 0
    d = json.loads(out.read_text())
    assert d["summary"]["scenarios"] == 4 and d["summary"]["success_rate"] == 1.0
    assert d["summary"]["ratio_worst"] == pytest.approx(1.0)
    assert all(r["valid"] for r in d["scenarios"])
    rc = main(
        [
            "scen",
            str(scen_file),
            "--index",
            "1,3",
            "--set",
            "n_ants=6",
            "--set",
            "n_iters=3",
            "--json",
            str(out),
            "--no-progress",
        ]
    )
    d = json.loads(out.read_text())
    assert rc in (0, 1) and [r["index"] for r in d["scenarios"]] == [1, 3]
    assert all(r["ratio"] >= 1.0 - 1e-9 for r in d["scenarios"] if r["success"])
    assert "tgaco on tiny.3dmap: 2 scenarios" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, words",
    [(["--index", "9"], "--index 9 is out of range"), (["--sample", "0"], "positive number")],
)
def test_tgaco_scen_bad_choices_are_one_line(scen_file, capsys, args, words):
    """A bad --index or --sample: exit 2, one line naming it."""
    assert main(["scen", str(scen_file), "--algorithm", "astar", *args]) == 2
    assert words in capsys.readouterr().err


def test_tgaco_scen_needs_its_map_beside_it(scen_file, capsys):
    """The map a scenario file names must lie beside it: else exit 2, naming both."""
    (scen_file.parent / "tiny.3dmap").unlink()
    assert main(["scen", str(scen_file), "--algorithm", "astar"]) == 2
    assert "is not beside the file" in capsys.readouterr().err
