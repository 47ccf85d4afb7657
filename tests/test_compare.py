"""End-to-end test of ``experiments/compare.py --quick``: it runs like a user would run it and
writes the paper-style tables, the JSON record and the figures."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "experiments" / "compare.py"


def test_compare_quick_writes_tables_json_and_figures(tmp_path):
    """--quick writes compare.md (paper-style table, paper rows, improvements, disagreements),
    compare.json (environment, configs, seeds, runs) and the three PNGs of the 20³ map."""
    out = tmp_path / "results"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]

    md = (out / "compare.md").read_text()
    assert md.startswith("# TGACO vs classic ACO")
    assert "Made by: `python experiments/compare.py --quick --out" in md
    assert "**Quick mode**" in md
    header = "| Algorithm | Total Distance | Total Angle (°) | Attitude Change Times | Objective f"
    assert header in md
    for col in ("Running Time (s)", "Success rate", "Gap to optimum"):
        assert col in md
    for row in (
        "| TGACO (ours",
        "| ACO (goal heuristic) (ours",
        "| ACO (step heuristic, Eq. 5)",
        "| A* (ours)",
        "| Optimal f (ours)",
        "| TGACO (paper) | 33.7 | 135 | 4 |",
        "| ACO (paper) | 41.0 | 625 | 8 |",
        "| A* (paper) | 33.7 | 190 | 6 |",
    ):
        assert row in md, row
    assert "| ACO (paper, quoted) | 17.8 % | 78.4 % | 50.0 % | 95.3 % |" in md
    assert "| A* (paper, quoted) | — | 28.9 % | 33.3 % | 37.9 % |" in md
    assert "## Where we disagree with the paper, and why" in md
    assert "| Optimal f (ours) | " in md and "+0.0 %" in md

    doc = json.loads((out / "compare.json").read_text())
    assert doc["meta"]["quick"] is True
    assert doc["meta"]["env"]["jax"]
    assert [c["map"] for c in doc["configs"]] == ["paper-20"]
    rows = doc["results"][0]["rows"]
    assert set(rows) == {"tgaco", "tgaco-plus", "aco", "aco-step", "astar", "optimal"}
    assert rows["tgaco"]["seeds"] == [0, 1]
    assert rows["tgaco"]["config"]["n_ants"] == 8 and rows["tgaco"]["config"]["n_iters"] == 5
    assert rows["aco-step"]["config"]["heuristic"] == "step"
    assert rows["aco"]["config"]["heuristic"] == "goal"
    assert rows["tgaco"]["params"]["max_turn_deg"] == 90.0
    assert len(rows["tgaco"]["runs"][0]["history"]["best_objective"]) == 5
    assert rows["optimal"]["runs"][0]["success"]

    for name in ("paths", "convergence", "success"):
        png = out / "figures" / f"compare_{name}_20.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name

    # --render-only rebuilds the text and figures from compare.json without planning
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--render-only", "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    md2 = (out / "compare.md").read_text()
    assert "re-rendered from that `compare.json`" in md2
    assert md2.split("## Setup")[1] == md.split("## Setup")[1]
    _check_table_against_runs(md, doc)


def _check_table_against_runs(md: str, doc: dict) -> None:
    """Every "(ours)" row of the main table holds the mean ± sample std of its successful
    runs and the gap of its mean f to the exact optimum, recomputed here from compare.json."""
    import statistics

    rows = doc["results"][0]["rows"]
    f_opt = rows["optimal"]["runs"][0]["objective"]
    main = md.split("| Algorithm | Total Distance")[1].split("\n\n")[0]  # the main table
    lines = {ln.split("|")[1].strip(): ln for ln in main.splitlines() if "(ours" in ln}
    for key, row in rows.items():
        line = next(v for k, v in lines.items() if k.startswith(row["label"] + " (ours"))
        cells = [c.strip() for c in line.split("|")[2:-1]]
        ok = [r for r in row["runs"] if r["success"]]
        assert cells[-2].startswith(f"{len(ok)}/{len(row['runs'])} runs")
        if not ok:
            continue
        for cell, field, nd in zip(
            cells[:4], ("distance", "angle", "turns", "objective"), (2, 1, 1, 2), strict=True
        ):
            vals = [r[field] for r in ok]
            mean = statistics.fmean(vals)
            sd = statistics.stdev(vals) if len(vals) > 1 else 0.0
            want = f"{mean:.{nd}f}" + (f" ± {sd:.{nd}f}" if sd > 0 else "")
            assert cell == want, (key, field, cell, want)
        gap = 100 * (statistics.fmean(r["objective"] for r in ok) / f_opt - 1)
        assert cells[-1] == f"{gap:+.1f} %", (key, cells[-1], gap)


def _load_script():
    spec = importlib.util.spec_from_file_location("compare_script", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_improvement_formula_reproduces_the_papers_quoted_figures():
    """(X − TGACO) / X applied to the paper's Tables 3–4 gives the percentages its text quotes."""
    compare = _load_script()
    for name in ("compare_20", "compare_30"):
        exp = compare.load_experiment(ROOT / "configs" / f"{name}.toml")
        table = compare.paper_improvements(exp["paper"]["rows"])
        for base, quoted in exp["paper"]["improvements"].items():
            for key, value in quoted.items():
                assert abs(table[base][key] - value) < 0.06, (name, base, key)
    assert compare.improvement(10.0, 7.5) == 25.0
    assert compare.improvement(None, 1.0) is None
