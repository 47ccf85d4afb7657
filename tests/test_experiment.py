"""`tgaco experiment`: a private experiment runs, and its report says what its runs say.

A built-in map and a MovingAI level (written here, sampled from its ``.3dscen``), three
planners, two seeds: every mean of ``report.md`` equals the mean recomputed from ``runs.csv``,
every path of ``results.json`` is valid under an independent check and its length
re-derived from its cells; resume keeps the finished units and re-validates them; bad
input is one line naming the file, the table and the key.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
from pathlib import Path

import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.experiment import experiment_from_dict, load_experiment, run_experiment
from tgaco_jax.experiment.report import holm, summarise, tables, wilcoxon_p
from tgaco_jax.maps.movingai import Scenario, save_3dmap, save_3dscen

ROOT = Path(__file__).resolve().parents[1]


def _level(tmp: Path) -> Path:
    """A 12³ level with five scenarios whose optimal costs are A*'s distances."""
    rng = np.random.default_rng(3)
    occ = rng.random((12, 12, 12)) < 0.12
    free = np.argwhere(~occ)
    save_3dmap(tmp / "lvl.3dmap", occ)
    scen = []
    while len(scen) < 5:
        a, b = free[rng.choice(len(free), 2, replace=False)]
        r = tj.plan(occ, a, b, algorithm="astar")
        if r.success and r.distance > 4:
            scen.append(Scenario(a, b, r.distance, 1.0))
    save_3dscen(tmp / "lvl.3dmap.3dscen", "lvl.3dmap", scen)
    return tmp / "lvl.3dmap.3dscen"


TOML = """
name = "mine"
description = "a private experiment"
seeds = 2
reference = "tgaco"
[problem]
lambda1 = 0.8
lambda2 = 0.2
max_turn_deg = 90.0
[maps.open20]
map = "paper-open-20"
[maps.level]
scen = "lvl.3dmap.3dscen"
sample = 3
seed = 1
[rows.tgaco]
algorithm = "tgaco"
config = { n_ants = 6, n_iters = 4 }
[rows.aco]
algorithm = "aco"
config = { n_ants = 6, n_iters = 4 }
[rows.astar]
algorithm = "astar"
[rows.optimal]
algorithm = "optimal"
"""


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("exp")
    _level(tmp)
    (tmp / "mine.toml").write_text(TOML)
    spec = load_experiment(tmp / "mine.toml")
    units: list[tuple[str, str]] = []
    res = run_experiment(
        spec,
        tmp / "out",
        progress=False,
        fingerprint=False,
        on_unit=lambda m, r: units.append((m, r)),
    )
    return tmp, spec, res, units


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _md_tables(text: str) -> dict[str, list[dict[str, str]]]:
    """Every table of report.md under a '## KEY' heading, as dicts (header -> cell)."""
    out: dict[str, list[dict[str, str]]] = {}
    key, lines = None, text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("## "):
            key = line[3:].strip()
        if key and line.startswith("| ") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            head = [c.strip() for c in line.strip("|").split(" | ")]
            rows = []
            for body in lines[i + 2 :]:
                if not body.startswith("| "):
                    break
                rows.append(
                    dict(zip(head, [c.strip() for c in body.strip("|").split(" | ")], strict=True))
                )
            out.setdefault(key, rows)
    return out


def check_report(folder: Path) -> int:
    """Every mean, median and time of ``folder/report.md`` recomputed from ``folder/runs.csv``;
    the number of table lines checked."""
    runs = _csv(folder / "runs.csv")
    report = _md_tables((folder / "report.md").read_text())
    doc = json.loads((folder / "results.json").read_text())
    label = {r["key"]: r["label"] for r in doc["experiment"]["rows"]}
    key = {v: k for k, v in label.items()}
    n = 0
    for m in doc["experiment"]["maps"]:
        mk = m["key"]
        for line in report[mk]:
            rs = [r for r in runs if r["map"] == mk and r["row"] == key[line["row"]]]
            ok = [r for r in rs if r["success"] == "True"]
            assert line["runs"] == str(len(rs))
            for col, k, nd in (
                ("distance", "distance", 3),
                ("total angle (°)", "total_angle_deg", 1),
                ("attitude changes", "turns", 2),
                ("f", "objective", 3),
                ("own objective", "own_objective", 3),
            ):
                if not ok:
                    assert line[col] == "—"
                    continue
                mean = statistics.fmean(float(r[k]) for r in ok)
                assert line[col].split(" ± ")[0] == f"{mean:.{nd}f}", (mk, line["row"], col)
            if ok:
                med = statistics.median(float(r["objective"]) for r in ok)
                assert line["f median"] == f"{med:.3f}"
            t = statistics.fmean(float(r["runtime_s"]) for r in rs)
            assert line["time (s)"].split(" ± ")[0] == f"{t:.4f}"
            n += 1
    return n


def test_every_mean_of_the_report_is_the_mean_of_runs_csv(done):
    tmp, spec, res, _ = done
    runs = _csv(tmp / "out" / "runs.csv")
    # colonies: queries x seeds; exact planners: one run a query
    assert len(runs) == (1 + 3) * (2 + 2 + 1 + 1)
    assert set(_md_tables((tmp / "out" / "report.md").read_text())) >= {"open20", "level"}
    assert check_report(tmp / "out") == 2 * 4


SHIPPED = sorted((ROOT / "experiments" / "results").glob("*/results.json"))


@pytest.mark.parametrize("results", SHIPPED, ids=[p.parent.name for p in SHIPPED])
def test_every_shipped_report_is_its_runs(results):
    """Every table line of every shipped report (the own-objective column included) is what
    its runs say."""
    assert check_report(results.parent) > 0


def test_aco_own_objective_is_its_length(done):
    """ACO minimises the length (Eq. 7): its own objective is its distance, never f."""
    _, _, res, _ = done
    for s in summarise(res.doc):
        if s["row"] in ("aco", "astar"):
            assert s["own_objective_mean"] == pytest.approx(s["distance_mean"])
        if s["row"] in ("tgaco", "optimal"):
            assert s["own_objective_mean"] == pytest.approx(s["objective_mean"])


def test_gap_and_optimum(done):
    """The optimal row's gap is 0; no run of any row beats it on its query."""
    _, _, res, _ = done
    by = {(s["map"], s["row"]): s for s in summarise(res.doc)}
    assert by[("level", "optimal")]["gap_mean"] == 0.0
    f_star = {(r["map"], r["query"]): r["objective"] for r in res.runs if r["row"] == "optimal"}
    for r in res.runs:
        if r["success"]:
            assert r["objective"] >= f_star[(r["map"], r["query"])] - 1e-9
    # the scenario file's optimal cost is A*'s distance: A* is at ratio 1
    assert by[("level", "astar")]["distance_ratio_mean"] == pytest.approx(1.0)


def test_every_path_is_valid_and_its_length_rederived(done):
    tmp, spec, _, _ = done
    doc = json.loads((tmp / "out" / "results.json").read_text())
    assert doc["experiment"]["name"] == "mine" and "commit" in doc["environment"]
    occ = {"open20": tj.load_map("paper-open-20").occupancy}
    occ["level"] = tj.load_map(tmp / "lvl.3dmap").occupancy
    for r in doc["runs"]:
        assert {"map", "row", "seed", "success", "distance", "objective", "path"} <= set(r)
        if not r["success"]:
            continue
        p = np.asarray(r["path"])
        steps = np.diff(p, axis=0)
        assert np.all(np.abs(steps).max(axis=1) == 1)  # one of the 26 moves
        assert not occ[r["map"]][tuple(p.T)].any()  # every cell free
        assert len({tuple(c) for c in p.tolist()}) == len(p)
        assert float(r["distance"]) == pytest.approx(float(np.linalg.norm(steps, axis=1).sum()))
        assert r["valid"]


def test_resume_keeps_units_and_revalidates(done, tmp_path):
    tmp, spec, res, units = done
    assert len(units) == 2 * 4
    again: list = []
    res2 = run_experiment(
        spec,
        tmp / "out",
        resume=True,
        progress=False,
        fingerprint=False,
        on_unit=lambda m, r: again.append(m),
    )
    assert again == [] and res2.runs == res.runs
    # a tampered stored path is refused, never reported
    unit = sorted((tmp / "out" / "units").glob("*.json"))[0]
    d = json.loads(unit.read_text())
    ok = next(r for r in d["runs"] if r["success"])
    ok["objective"] = float(ok["objective"]) - 1.0
    unit.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="does not match its path"):
        run_experiment(spec, tmp / "out", resume=True, progress=False, fingerprint=False)


def test_tables_are_the_markdown(done):
    """report.md prints exactly tables(): a test reading one reads the other."""
    tmp, _, res, _ = done
    text = (tmp / "out" / "report.md").read_text()
    for mk, (head, rows) in tables(res.doc).items():
        md = _md_tables(text)[mk]
        assert [list(r.values()) for r in md] == rows and list(md[0]) == head


def test_holm_by_hand():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([None, 0.5]) == [None, 0.5]
    assert holm([0.4, 0.5]) == pytest.approx([0.8, 0.8])


def test_wilcoxon_is_scipys():
    from scipy.stats import wilcoxon

    x = np.array([1.0, 2.5, 3.1, 4.2, 5.0, 6.3, 7.7])
    y = np.array([1.2, 2.0, 3.0, 3.9, 5.6, 6.0, 7.0])
    assert wilcoxon_p(x, y) == pytest.approx(wilcoxon(x, y, method="exact").pvalue)
    assert wilcoxon_p(x, x) == 1.0 and wilcoxon_p(x[:0], y[:0]) is None


def test_axes_expand_rows():
    spec = experiment_from_dict(
        {
            "maps": {"m": {"map": "paper-20"}},
            "rows": {
                "t": {"algorithm": "tgaco", "params": {"beta": 9.0}, "axes": {"alpha": [1, 2]}},
                "d": {"algorithm": "tgaco", "params": {"lambda1": 1.0, "lambda2": 0.0}},
            },
            "paper": {"t[alpha=2]": {"m": {"distance": 30.0}}},
        }
    )
    assert [r.key for r in spec.rows] == ["t[alpha=1]", "t[alpha=2]", "d"]
    assert spec.rows[1].params == {"beta": 9.0, "alpha": 2.0}
    assert spec.rows[2].problem == {"lambda1": 1.0, "lambda2": 0.0} and spec.rows[2].params == {}
    assert spec.reference == "t[alpha=1]"


BAD = [
    ("rows.x]\nalgorithm = 'nope'", "[rows.x]: algorithm 'nope' is not allowed"),
    ("maps.m]\nmap = 'paper-20'\nsize = 3", "[maps.m]: unknown key 'size'"),
    ("maps.m]\nmap = 'missing.npy'", "[maps.m]: map: no such file 'missing.npy'"),
    ("maps.m]\nscen = 'lvl.3dmap.3dscen'\nsample = 0", "[maps.m]: sample must be an integer >= 1"),
    ("rows.x]\nalgorithm = 'astar'\nparams = { beta = 2.0 }", "[rows.x]: params beta are colony"),
    ("rows.x]\nalgorithm = 'tgaco'\nconfig = { n_ant = 2 }", "[rows.x]: config"),
]


@pytest.mark.parametrize("extra, want", BAD)
def test_bad_input_is_one_line(tmp_path, capsys, extra, want):
    _level(tmp_path)
    body = "[maps.ok]\nmap = 'paper-20'\n[rows.ok]\nalgorithm = 'astar'\n[" + extra + "\n"
    f = tmp_path / "bad.toml"
    f.write_text(body)
    from tgaco_jax.cli import main

    assert main(["experiment", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert str(f) in lines[0] and want in lines[0], lines[0]


def test_shipped_experiments_load():
    """Every shipped experiment file reads (`tgaco config list` shows them)."""
    from tgaco_jax import configs

    names = [n for n in configs.names() if n.startswith("exp-")]
    assert len(names) >= 8
    data = Path("../shared/data/warframe/Simple.3dmap.3dscen").is_file()
    for n in names:
        if "../shared/data" in configs.text(n) and not data:
            continue  # it reads ../shared/data (the MovingAI level), absent here
        spec = load_experiment(n)
        assert spec.rows and spec.maps
        assert math.isfinite(len(spec.seeds))


def test_the_command_line_runs_an_experiment(tmp_path, capsys):
    """`tgaco experiment FILE --out DIR`: the report on stdout, the three outputs written, exit 0
    (a run without a path is a result, said on stderr)."""
    from tgaco_jax.cli import main

    f = tmp_path / "e.toml"
    f.write_text(
        "seeds = 1\n[maps.w]\nmap = 'walls-20'\n[rows.t]\nalgorithm = 'tgaco'\n"
        "config = { n_ants = 6, n_iters = 4 }\n[rows.a]\nalgorithm = 'astar'\n"
    )
    rc = main(
        ["experiment", str(f), "--out", str(tmp_path / "o"), "--no-fingerprint", "--no-progress"]
    )
    out, err = capsys.readouterr()
    assert rc == 0 and out.startswith("# Experiment e")
    assert {p.name for p in (tmp_path / "o").iterdir()} >= {"runs.csv", "results.json", "report.md"}
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    assert doc["behaviour"] is None and len(doc["runs"]) == 2
    if not all(r["success"] for r in doc["runs"]):
        assert "found no path" in err
